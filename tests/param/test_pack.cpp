// The packer (param/src/pack.h), the LSCM solver (param/src/lscm.h) and the segmentation's
// boundary smoothing (param/src/segment.h), all private to kiln_param, on inputs whose answers
// are known: footprints from the boundary equal footprints from the triangles, a chart nests in
// another's hole, turns stay within the rotation mode, effort never loses density, a planar
// patch flattens isometrically, and a solve from a guess reaches the direct solution.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "../../param/src/atlas_mesh.h"
#include "../../param/src/boundary_paths.h"
#include "../../param/src/lscm.h"
#include "../../param/src/pack.h"
#include "../../param/src/segment.h"
#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "test_support.h"

namespace kiln {
namespace {

using detail::PackChart;
using detail::PackOptions;
using detail::PackResult;
using detail::PackRotation;

// A chart as the packer sees it, owning its arrays.
struct OwnedChart {
  std::vector<Vec2> uv;
  std::vector<std::array<uint32_t, 3>> tris;
  std::vector<std::array<uint32_t, 2>> boundary;
  PackChart view(bool with_boundary) const {
    PackChart c;
    c.uv = &uv, c.tris = &tris;
    if (with_boundary) c.boundary = boundary;
    return c;
  }
};

// An annulus (or, with inner = 0, a disk as a fan) of `segments` wedges, counter-clockwise,
// its vertices jittered so that edges meet texel rows at arbitrary heights.
OwnedChart ring(double inner, double outer, int segments, Vec2 center, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  OwnedChart c;
  for (int i = 0; i < segments; ++i) {
    double a = 2 * M_PI * (i + jitter(rng)) / segments;
    c.uv.push_back(center + Vec2{std::cos(a), std::sin(a)} * (outer + jitter(rng)));
  }
  if (inner > 0) {
    for (int i = 0; i < segments; ++i) {
      double a = 2 * M_PI * (i + 0.5 + jitter(rng)) / segments;
      c.uv.push_back(center + Vec2{std::cos(a), std::sin(a)} * (inner + jitter(rng)));
    }
    auto o = [&](int i) { return uint32_t(i % segments); };
    auto n = [&](int i) { return uint32_t(segments + i % segments); };
    for (int i = 0; i < segments; ++i) {
      c.tris.push_back({o(i), o(i + 1), n(i)});
      c.tris.push_back({n(i), o(i + 1), n(i + 1)});
      c.boundary.push_back({o(i), o(i + 1)});
      c.boundary.push_back({n(i + 1), n(i)});
    }
  } else {
    c.uv.push_back(center);
    for (int i = 0; i < segments; ++i) {
      c.tris.push_back({uint32_t(i), uint32_t((i + 1) % segments), uint32_t(segments)});
      c.boundary.push_back({uint32_t(i), uint32_t((i + 1) % segments)});
    }
  }
  return c;
}

OwnedChart square(double side, Vec2 center) {
  OwnedChart c;
  double h = side / 2;
  c.uv = {center + Vec2{-h, -h}, center + Vec2{h, -h}, center + Vec2{h, h}, center + Vec2{-h, h}};
  c.tris = {{0, 1, 2}, {0, 2, 3}};
  c.boundary = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  return c;
}

std::vector<PackChart> views(const std::vector<OwnedChart>& charts, bool with_boundary) {
  std::vector<PackChart> out;
  for (const OwnedChart& c : charts) out.push_back(c.view(with_boundary));
  return out;
}

std::vector<OwnedChart> assorted_charts() {
  std::vector<OwnedChart> charts;
  for (int i = 0; i < 12; ++i)
    charts.push_back(i % 3 == 0 ? ring(3 + i, 9 + 2 * i, 17 + i, {0.37 * i, -1.3 * i}, unsigned(i))
                                : ring(0, 4 + 1.7 * i, 11 + i, {2.0 * i, 0.5}, unsigned(100 + i)));
  return charts;
}

TEST(Pack, FootprintFromTheBoundaryIsTheTrianglesFootprint) {
  // The packer rasterizes a chart from its boundary (even-odd fill plus every texel an edge
  // touches); the layout must be exactly the one from rasterizing every triangle.
  std::vector<OwnedChart> charts = assorted_charts();
  for (int padding : {0, 3}) {
    PackOptions o;
    o.width = o.height = 256;
    o.padding = padding;
    PackResult a = detail::pack_charts(views(charts, true), o);
    PackResult b = detail::pack_charts(views(charts, false), o);
    ASSERT_TRUE(a.ok && b.ok);
    EXPECT_EQ(a.scale, b.scale) << padding;
    EXPECT_EQ(a.angle, b.angle) << padding;
    for (size_t i = 0; i < charts.size(); ++i) {
      EXPECT_EQ(a.offset[i].x, b.offset[i].x) << padding << " chart " << i;
      EXPECT_EQ(a.offset[i].y, b.offset[i].y) << padding << " chart " << i;
    }
  }
}

TEST(Pack, ASmallChartNestsInTheHoleOfARing) {
  // At a fixed density the packer picks the smallest atlas: the square fits only inside the
  // ring's hole (radius 30 texels) when the atlas is not wide enough to hold it beside the ring.
  std::vector<OwnedChart> charts = {ring(30, 50, 64, {0, 0}, 7), square(20, {200, 200})};
  PackOptions o;
  o.texels_per_unit = 1;
  o.padding = 2;
  o.rotation = PackRotation::None;
  PackResult r = detail::pack_charts(views(charts, true), o);
  ASSERT_TRUE(r.ok);
  // Chart coordinates map to texels by p * scale + offset (angle 0).
  Vec2 ring_center = r.offset[0];
  Vec2 square_center = Vec2{200, 200} + r.offset[1];
  EXPECT_LT(length(square_center - ring_center), 30 - 10 * std::sqrt(2.0) + 1e-9);  // measured: 15 texels off the center, atlas 111 x 101
  EXPECT_LE(double(r.width) * r.height, 110.0 * 110.0);
}

TEST(Pack, TurnsStayWithinTheRotationMode) {
  std::vector<OwnedChart> charts = assorted_charts();
  for (PackRotation mode : {PackRotation::None, PackRotation::Quarter, PackRotation::Free}) {
    PackOptions o;
    o.width = o.height = 256;
    o.rotation = mode;
    PackResult r = detail::pack_charts(views(charts, true), o);
    ASSERT_TRUE(r.ok);
    double step = mode == PackRotation::Free ? M_PI / 32 : M_PI / 2;
    for (size_t i = 0; i < charts.size(); ++i) {
      if (mode == PackRotation::None) {
        EXPECT_EQ(r.angle[i], 0.0) << i;
        continue;
      }
      double turns = (r.angle[i] - detail::best_orientation(charts[i].uv)) / step;
      EXPECT_NEAR(turns, std::round(turns), 1e-9) << i;
    }
  }
}

TEST(Pack, MoreEffortNeverLosesDensity) {
  std::vector<OwnedChart> charts = assorted_charts();
  PackOptions o;
  o.width = o.height = 256;
  o.effort = 6;
  PackResult many = detail::pack_charts(views(charts, true), o);
  ASSERT_EQ(many.fill_by_effort.size(), 6u);
  for (size_t k = 1; k < many.fill_by_effort.size(); ++k)
    EXPECT_GE(many.fill_by_effort[k], many.fill_by_effort[k - 1]);
  o.effort = 1;
  PackResult one = detail::pack_charts(views(charts, true), o);
  ASSERT_EQ(one.fill_by_effort.size(), 1u);
  // The same first order, then 5 promotions: never below the first order alone.
  EXPECT_GE(one.fill_by_effort[0], many.fill_by_effort[0]);
}

// Pairs of texels, one of each of two charts, closer than `padding` empty texels (Chebyshev), in
// a fixed-size layout, or -1 if a chart leaves the atlas. Footprints are every texel a triangle
// touches, found here by clipping each triangle to each texel row, independently of pack.cpp's
// masks.
long padding_violations(const std::vector<OwnedChart>& charts, const PackResult& r, int padding) {
  std::vector<int> owner(size_t(r.width) * r.height, -1);
  std::vector<std::vector<std::pair<int, int>>> texels(charts.size());
  for (size_t i = 0; i < charts.size(); ++i) {
    const double c = std::cos(r.angle[i]), s = std::sin(r.angle[i]);
    std::vector<Vec2> q;
    for (Vec2 p : charts[i].uv) q.push_back(Vec2{c * p.x - s * p.y, s * p.x + c * p.y} * r.scale + r.offset[i]);
    std::set<std::pair<int, int>> mine;
    for (const auto& t : charts[i].tris) {
      const Vec2 v[3] = {q[t[0]], q[t[1]], q[t[2]]};
      const double y0 = std::min({v[0].y, v[1].y, v[2].y}), y1 = std::max({v[0].y, v[1].y, v[2].y});
      for (int row = int(std::floor(y0)); row <= int(std::floor(y1)); ++row) {
        // The triangle clipped to the slab row <= y <= row + 1 (Sutherland-Hodgman, two planes).
        std::vector<Vec2> poly(v, v + 3);
        for (int side = 0; side < 2; ++side) {
          std::vector<Vec2> next;
          auto inside = [&](Vec2 p) { return side == 0 ? p.y >= row : p.y <= row + 1; };
          const double edge = side == 0 ? row : row + 1;
          for (size_t k = 0; k < poly.size(); ++k) {
            Vec2 a = poly[k], b = poly[(k + 1) % poly.size()];
            if (inside(a)) next.push_back(a);
            if (inside(a) != inside(b)) next.push_back(a + (b - a) * ((edge - a.y) / (b.y - a.y)));
          }
          poly = next;
        }
        if (poly.empty()) continue;
        double xa = INFINITY, xb = -INFINITY;
        for (Vec2 p : poly) xa = std::min(xa, p.x), xb = std::max(xb, p.x);
        for (int x = int(std::floor(xa)); x <= int(std::floor(xb)); ++x) mine.insert({x, row});
      }
    }
    for (auto [x, y] : mine) {
      if (x < 0 || y < 0 || x >= r.width || y >= r.height) return -1;
      texels[i].push_back({x, y});
    }
  }
  long bad = 0;
  for (size_t i = 0; i < charts.size(); ++i)
    for (auto [x, y] : texels[i]) owner[size_t(y) * r.width + x] = int(i);
  for (size_t i = 0; i < charts.size(); ++i)
    for (auto [x, y] : texels[i])
      for (int dy = -padding; dy <= padding; ++dy)
        for (int dx = -padding; dx <= padding; ++dx) {
          int u = x + dx, w = y + dy;
          if (u < 0 || w < 0 || u >= r.width || w >= r.height) continue;
          int o = owner[size_t(w) * r.width + u];
          bad += o >= 0 && o != int(i);
        }
  return bad;
}

// The assorted charts packed into 128 x 128 (padding 2) plainly, then with `tune` applied to
// the options, twice.
struct PlainAndTuned {
  std::vector<OwnedChart> charts = assorted_charts();
  PackOptions options;
  PackResult plain, tuned, again;
  template <class Tune>
  explicit PlainAndTuned(Tune&& tune) {
    options.width = options.height = 128;
    options.padding = 2;
    plain = detail::pack_charts(views(charts, true), options);
    tune(options);
    tuned = detail::pack_charts(views(charts, true), options);
    again = detail::pack_charts(views(charts, true), options);
  }
};

TEST(Pack, RefinementNeverLosesDensityAndKeepsThePadding) {
  PlainAndTuned run([](PackOptions& o) { o.refine_steps = 300; });
  const auto& charts = run.charts;
  const PackOptions& o = run.options;
  const PackResult &plain = run.plain, &refined = run.tuned, &again = run.again;
  ASSERT_TRUE(plain.ok && refined.ok);
  EXPECT_GT(refined.scale, plain.scale);  // measured: 1.0174 -> 1.0462
  EXPECT_EQ(padding_violations(charts, plain, o.padding), 0);
  EXPECT_EQ(padding_violations(charts, refined, o.padding), 0);
  // The checker sees a chart moved onto another one.
  auto centroid = [&](const PackResult& r, size_t i) {
    Vec2 sum{0, 0};
    const double c = std::cos(r.angle[i]), s = std::sin(r.angle[i]);
    for (Vec2 p : charts[i].uv) sum = sum + Vec2{c * p.x - s * p.y, s * p.x + c * p.y} * r.scale + r.offset[i];
    return sum * (1.0 / double(charts[i].uv.size()));
  };
  PackResult moved = refined;
  moved.offset[1] = moved.offset[1] + (centroid(refined, 0) - centroid(refined, 1));
  EXPECT_GT(padding_violations(charts, moved, o.padding), 0);
  // Deterministic.
  EXPECT_EQ(refined.scale, again.scale);
  EXPECT_EQ(refined.angle, again.angle);
  for (size_t i = 0; i < charts.size(); ++i) EXPECT_EQ(refined.offset[i].x, again.offset[i].x) << i;
}

TEST(Pack, LookaheadRulesNeverLoseDensityAndKeepThePadding) {
  PlainAndTuned run([](PackOptions& o) { o.lookahead_runs = 3; });
  const PackResult &plain = run.plain, &ruled = run.tuned, &again = run.again;
  ASSERT_TRUE(plain.ok && ruled.ok);
  // The plain order runs first, so the rules can only add (here a look-ahead layout wins:
  // measured 1.0174 -> 1.0433, so the padding below is checked on one); one entry per rule.
  EXPECT_GT(ruled.scale, plain.scale);
  ASSERT_EQ(ruled.fill_by_effort.size(), plain.fill_by_effort.size() + 2);
  EXPECT_EQ(ruled.fill_by_effort[plain.fill_by_effort.size() - 1], plain.fill_by_effort.back());
  EXPECT_TRUE(std::is_sorted(ruled.fill_by_effort.begin(), ruled.fill_by_effort.end()));
  EXPECT_EQ(padding_violations(run.charts, ruled, run.options.padding), 0);
  EXPECT_EQ(ruled.scale, again.scale);
  for (size_t i = 0; i < run.charts.size(); ++i) EXPECT_EQ(ruled.offset[i].y, again.offset[i].y) << i;
}

TEST(Pack, AtlasReportsTheEffortAndRefusesBadEffort) {
  Model m = load_mesh(test::data_dir() / "meshes" / "suzanne.obj");
  for (Object& o : m.objects) o.uvs.clear();
  AtlasOptions o;
  o.width = o.height = 512;
  o.pack_effort = 3;
  AtlasReport r = build_atlas(m, o);
  ASSERT_EQ(r.utilization_by_effort.size(), 3u);
  // The reported fill is the charts' UV area over the square at the kept scale: what the
  // metrics measure on the written UVs.
  EXPECT_NEAR(r.utilization_by_effort.back(), r.metrics.utilization, 1e-9);
  // Without free rotation, effort 8 also tries the two look-ahead rules: two more entries.
  o.pack_effort = 8;
  o.pack_rotate = PackRotate::None;
  o.reparam = true;
  r = build_atlas(m, o);
  ASSERT_EQ(r.utilization_by_effort.size(), 10u);
  EXPECT_NEAR(r.utilization_by_effort.back(), r.metrics.utilization, 1e-9);
  EXPECT_TRUE(std::is_sorted(r.utilization_by_effort.begin(), r.utilization_by_effort.end()));
  EXPECT_EQ(r.metrics.overlaps, 0u);
  o.pack_rotate = PackRotate::Free;
  o.pack_effort = 0;
  EXPECT_THROW(build_atlas(m, o), Error);
  o.pack_effort = 65;
  EXPECT_THROW(build_atlas(m, o), Error);
}

// Conformal stretch of a flattening: the mean of sigma_max / sigma_min over its triangles.
double worst_anisotropy(const std::vector<Vec3>& p, const std::vector<std::array<uint32_t, 3>>& tris,
                        const std::vector<Vec2>& uv) {
  double worst = 1;
  for (const auto& t : tris) {
    Vec3 q[3] = {p[t[0]], p[t[1]], p[t[2]]};
    Vec2 u[3] = {uv[t[0]], uv[t[1]], uv[t[2]]};
    TriangleStretch s = triangle_stretch(q, u);
    worst = std::max(worst, s.sigma_max / s.sigma_min);
  }
  return worst;
}

// A randomly triangulated unit square, tilted into 3D.
void planar_patch(std::vector<Vec3>& p, std::vector<std::array<uint32_t, 3>>& tris, bool curved) {
  Model m = test::unit_square(20, 3);
  const Object& o = m.objects[0];
  tris = o.triangles;
  p.clear();
  for (Vec3 q : o.positions) {
    double z = curved ? 0.4 * std::sin(2.5 * q.x) * std::cos(1.5 * q.y) : 0;
    p.push_back(Vec3{0.6 * q.x + 5, 0.8 * q.x - 2, q.y + 1} + Vec3{0.8, -0.6, 0} * z);
  }
}

TEST(Lscm, APlanarPatchFlattensIsometricallyUpToScale) {
  std::vector<Vec3> p;
  std::vector<std::array<uint32_t, 3>> tris;
  planar_patch(p, tris, false);
  std::vector<Vec2> uv;
  std::string why;
  ASSERT_TRUE(detail::lscm(p, tris, uv, why)) << why;
  EXPECT_LT(worst_anisotropy(p, tris, uv), 1 + 1e-7);
  // Pinned at their 3D distance: the map is an isometry, so every edge keeps its length.
  for (const auto& t : tris) EXPECT_NEAR(length(uv[t[1]] - uv[t[0]]), length(p[t[1]] - p[t[0]]), 1e-7);
}

TEST(Lscm, ASolveFromAGuessReachesTheDirectSolution) {
  std::vector<Vec3> p;
  std::vector<std::array<uint32_t, 3>> tris;
  planar_patch(p, tris, true);
  std::vector<Vec2> direct, guess, solved;
  std::string why;
  ASSERT_TRUE(detail::lscm(p, tris, direct, why)) << why;
  // A guess off by a smooth bend and noise, but with the two pinned vertices (the extremes of
  // the longest bounding-box axis, here y) where the direct solve put them.
  guess = direct;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.01);
  double lo = INFINITY, hi = -INFINITY;
  for (const Vec3& q : p) lo = std::min(lo, q.y), hi = std::max(hi, q.y);
  for (size_t i = 0; i < p.size(); ++i)
    if (p[i].y != lo && p[i].y != hi) guess[i] = guess[i] + Vec2{0.05 * std::sin(3 * direct[i].y) + noise(rng), noise(rng)};
  ASSERT_TRUE(detail::lscm(p, tris, solved, why, &guess, 2000)) << why;
  double worst = 0;
  for (size_t i = 0; i < p.size(); ++i) worst = std::max(worst, length(solved[i] - direct[i]));
  EXPECT_LT(worst, 1e-5);
}

TEST(Lscm, ADegenerateChartIsRefused) {
  std::vector<Vec3> p(3, Vec3{1, 2, 3});
  std::vector<std::array<uint32_t, 3>> tris = {{0, 1, 2}};
  std::vector<Vec2> uv;
  std::string why;
  EXPECT_FALSE(detail::lscm(p, tris, uv, why));
  EXPECT_FALSE(why.empty());
}

TEST(Atlas, ALargePlanarPatchIsHalvedAndMergedBackIntoOneChart) {
  // 80k triangles: above the direct solve's limit, so it is halved before flattening and the
  // merge rounds join the halves from their solutions (conjugate gradients).
  Model m = test::unit_square(200, 11);
  for (Object& o : m.objects) o.uvs.clear(), o.normals = {};
  AtlasOptions o;
  o.width = o.height = 512;
  AtlasReport r = build_atlas(m, o);
  EXPECT_EQ(r.charts, 1u);
  EXPECT_GE(r.merged_charts, 1u);
  EXPECT_LT(r.metrics.stretch_l2, 1 + 1e-6);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

// The summed length of chart boundaries (edges between two faces of different charts).
double boundary_length(const detail::AtlasMesh& mesh, const std::vector<std::vector<uint32_t>>& charts) {
  std::vector<uint32_t> owner(mesh.face_count(), detail::kNone);
  for (uint32_t c = 0; c < charts.size(); ++c)
    for (uint32_t f : charts[c]) owner[f] = c;
  double sum = 0;
  for (uint32_t f = 0; f < mesh.face_count(); ++f)
    for (int e = 0; e < 3; ++e) {
      uint32_t g = mesh.neighbor[f][e];
      if (g != detail::kNone && owner[g] != owner[f]) sum += mesh.edge_length(f, e);
    }
  return sum / 2;
}

// V - E + F of the faces on the welded surface: 1 for a disk, less for each hole.
long euler(const detail::AtlasMesh& mesh, const std::vector<uint32_t>& faces) {
  std::set<uint32_t> vertices;
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t f : faces)
    for (int c = 0; c < 3; ++c) {
      uint32_t p = mesh.welded[mesh.triangles[f][c]], q = mesh.welded[mesh.triangles[f][(c + 1) % 3]];
      vertices.insert(p);
      edges.insert({std::min(p, q), std::max(p, q)});
    }
  return long(vertices.size()) - long(edges.size()) + long(faces.size());
}

bool connected(const detail::AtlasMesh& mesh, const std::vector<uint32_t>& faces) {
  std::vector<uint8_t> in(mesh.face_count(), 0), seen(mesh.face_count(), 0);
  for (uint32_t f : faces) in[f] = 1;
  std::vector<uint32_t> stack = {faces[0]};
  seen[faces[0]] = 1;
  size_t count = 0;
  while (!stack.empty()) {
    uint32_t f = stack.back();
    stack.pop_back();
    ++count;
    for (uint32_t g : mesh.neighbor[f])
      if (g != detail::kNone && in[g] && !seen[g]) seen[g] = 1, stack.push_back(g);
  }
  return count == faces.size();
}

TEST(Segment, SmoothingShortensTheSeamsAndKeepsChartsConnected) {
  Model m = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  detail::AtlasMesh mesh = detail::build_atlas_mesh(m, {0});
  detail::SegmentOptions rough, smooth;
  rough.smooth_boundaries = rough.straighten_boundaries = false;
  rough.boundary_rings = 0;
  auto a = detail::segment(mesh, rough), b = detail::segment(mesh, smooth);
  double la = boundary_length(mesh, a), lb = boundary_length(mesh, b);
  EXPECT_LT(lb, 0.9 * la) << la << " -> " << lb;  // measured: 0.87 of the length
  size_t faces = 0;
  for (const auto& c : b) {
    EXPECT_TRUE(connected(mesh, c));
    faces += c.size();
  }
  size_t faces_before = 0;
  for (const auto& c : a) faces_before += c.size();
  EXPECT_EQ(faces, faces_before);
}

TEST(Segment, StraighteningShortensTheSeamsFurtherAndKeepsEveryChartADisk) {
  // The vertex-ring majority filter erodes teeth several faces deep, which the two-sides rule
  // alone leaves; both keep every chart one piece of the same topology.
  Model m = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  detail::AtlasMesh mesh = detail::build_atlas_mesh(m, {0});
  detail::SegmentOptions rough, teeth_only, both;
  rough.smooth_boundaries = rough.straighten_boundaries = false;
  rough.boundary_rings = 0;
  teeth_only.straighten_boundaries = false;
  teeth_only.boundary_rings = both.boundary_rings = 0;
  auto a = detail::segment(mesh, rough), b = detail::segment(mesh, teeth_only), c = detail::segment(mesh, both);
  double la = boundary_length(mesh, a), lb = boundary_length(mesh, b), lc = boundary_length(mesh, c);
  EXPECT_LT(lc, 0.985 * lb) <<  // measured: 8.67 -> 7.51 -> 7.31
      la << " -> " << lb << " -> " << lc;
  EXPECT_LE(c.size(), a.size());
  size_t faces = 0;
  size_t disks_before = 0, disks = 0;
  for (const auto& chart : b) disks_before += euler(mesh, chart) == 1;
  for (const auto& chart : c) {
    EXPECT_TRUE(connected(mesh, chart));
    disks += euler(mesh, chart) == 1;
    faces += chart.size();
  }
  EXPECT_EQ(c.size() - disks, b.size() - disks_before);  // no chart closed around a hole
  size_t faces_before = 0;
  for (const auto& chart : a) faces_before += chart.size();
  EXPECT_EQ(faces, faces_before);
}

// A flat n x n grid of unit squares, each split along the same diagonal, cut into two charts by
// a saw-tooth boundary that runs between rows `high` and `high - 2` every 4 columns and ends on
// row `high` at both sides of the mesh: the shortest edge path between its ends is the straight
// row `high`, of length n, and it is unique (the diagonals all lean one way).
TEST(Segment, GeodesicBoundaryReplacesSawTeethByTheStraightPath) {
  const uint32_t n = 20, high = 12;
  Model m;
  Object o;
  for (uint32_t j = 0; j <= n; ++j)
    for (uint32_t i = 0; i <= n; ++i) o.positions.push_back({double(i), double(j), 0});
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      o.triangles.push_back({a, b, c});
      o.triangles.push_back({a, c, d});
    }
  m.objects.push_back(std::move(o));
  detail::AtlasMesh mesh = detail::build_atlas_mesh(m, {0});
  std::vector<uint32_t> label(mesh.face_count());
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    const Vec3 c = mesh.centroid[f];
    const double edge = (int(c.x) / 4) % 2 == 0 ? high : high - 2;
    label[f] = c.y > edge ? 1 : 0;
  }
  auto length_of = [&] {
    std::vector<std::vector<uint32_t>> charts(2);
    for (uint32_t f = 0; f < mesh.face_count(); ++f) charts[label[f]].push_back(f);
    return boundary_length(mesh, charts);
  };
  EXPECT_DOUBLE_EQ(length_of(), n + 4 * 2.0);  // 20 along rows, 4 risers of 2
  detail::geodesic_boundaries(mesh, label, 2, M_PI / 4, 6);
  EXPECT_NEAR(length_of(), double(n), 1e-9);
  for (uint32_t f = 0; f < mesh.face_count(); ++f) EXPECT_EQ(label[f], mesh.centroid[f].y > high ? 1u : 0u) << f;
  // A boundary already shortest stays as it is.
  const std::vector<uint32_t> straight = label;
  detail::geodesic_boundaries(mesh, label, 2, M_PI / 4, 6);
  EXPECT_EQ(label, straight);
}

TEST(Segment, GeodesicBoundariesShortenTheSeamsAndKeepEveryChartADisk) {
  Model m = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  detail::AtlasMesh mesh = detail::build_atlas_mesh(m, {0});
  detail::SegmentOptions filtered, cut;
  filtered.boundary_rings = 0;
  auto a = detail::segment(mesh, filtered), b = detail::segment(mesh, cut);
  double la = boundary_length(mesh, a), lb = boundary_length(mesh, b);
  EXPECT_LT(lb, 0.99 * la) << la << " -> " << lb;  // measured: 7.31 -> 7.17
  size_t faces = 0, disks_before = 0, disks = 0;
  for (const auto& chart : a) disks_before += euler(mesh, chart) == 1;
  for (const auto& chart : b) {
    EXPECT_TRUE(connected(mesh, chart));
    disks += euler(mesh, chart) == 1;
    faces += chart.size();
  }
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(b.size() - disks, a.size() - disks_before);  // no chart closed around a hole
  size_t faces_before = 0;
  for (const auto& chart : a) faces_before += chart.size();
  EXPECT_EQ(faces, faces_before);
}

}  // namespace
}  // namespace kiln
