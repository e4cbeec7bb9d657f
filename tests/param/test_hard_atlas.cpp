// Topologically hard inputs for the automatic atlas (issue 7, "Parametrization"): charts that are
// single triangles, two fans joined by one vertex, a non-manifold vertex, disconnected pieces of
// very different sizes, and genus 1. Each must give an atlas with no flipped and no overlapping
// triangles, finite UVs inside [0,1]^2, and charts that are topological disks.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "chart_topology.h"

namespace kiln {
namespace {

Model model_of(Object o) {
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

// A fan of `n` triangles around `centre` with rim radius r in the plane spanned by e1, e2;
// returns the vertex index of rim point 0. `shared` (if not ~0u) replaces rim point 0.
uint32_t add_fan(Object& o, Vec3 centre, Vec3 e1, Vec3 e2, double r, int n, uint32_t shared_rim = ~0u,
                 uint32_t shared_centre = ~0u) {
  uint32_t c = shared_centre;
  if (c == ~0u) c = uint32_t(o.positions.size()), o.positions.push_back(centre);
  std::vector<uint32_t> rim;
  for (int k = 0; k < n; ++k) {
    if (k == 0 && shared_rim != ~0u) {
      rim.push_back(shared_rim);
      continue;
    }
    double a = 2 * M_PI * k / n;
    rim.push_back(uint32_t(o.positions.size()));
    o.positions.push_back(centre + e1 * (r * std::cos(a)) + e2 * (r * std::sin(a)));
  }
  for (int k = 0; k < n; ++k) o.triangles.push_back({c, rim[k], rim[(k + 1) % n]});
  return rim[0];
}

// Every chart (triangles sharing a chart id) is a disk in UV: V - E + F = 1, one boundary loop,
// and no UV vertex with two outgoing boundary edges (which a one-vertex bridge would leave).
void expect_disk_charts(const Object& o, const std::vector<int>& chart_of) {
  for (const auto& [chart, top] : test::chart_topology(o, chart_of)) {
    EXPECT_EQ(top.repeated_edges, 0) << "chart " << chart << ": a directed UV edge used twice";
    EXPECT_EQ(top.euler, 1) << "chart " << chart;
    EXPECT_EQ(top.pinched, 0) << "chart " << chart << ": a UV vertex pinches the boundary";
    EXPECT_EQ(top.loops, 1) << "chart " << chart;
  }
}

// The common verdict: no flips, no overlaps (by the report and by an independent count), finite
// UVs in [0,1], every non-degenerate triangle charted, disk charts.
void expect_valid_atlas(Model& m, const AtlasReport& r) {
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  EXPECT_EQ(count_overlapping_texels(m, 0, 1024, 1024), 0u);
  for (size_t oi = 0; oi < m.objects.size(); ++oi) {
    const Object& o = m.objects[oi];
    ASSERT_TRUE(o.has_uvs(0));
    ASSERT_EQ(o.uvs[0].index.size(), 3 * o.triangles.size());
    for (const Vec2& uv : o.uvs[0].values) {
      ASSERT_TRUE(isfinite(uv));
      EXPECT_GE(uv.x, 0.0);
      EXPECT_LE(uv.x, 1.0);
      EXPECT_GE(uv.y, 0.0);
      EXPECT_LE(uv.y, 1.0);
    }
    ASSERT_EQ(r.chart_of_triangle.at(oi).size(), o.triangles.size());
    expect_disk_charts(o, r.chart_of_triangle[oi]);
  }
}

TEST(HardAtlas, TriangleSoupGivesOneChartPerTriangle) {
  // 40 separate triangles of random shape and orientation: each is necessarily its own chart.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Object o;
  for (uint32_t t = 0; t < 40; ++t) {
    Vec3 base{4.0 * (t % 8), 4.0 * (t / 8), 0};
    for (int c = 0; c < 3; ++c) o.positions.push_back(base + Vec3{u(rng), u(rng), u(rng)});
    o.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  Model m = model_of(o);
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.charts, 40u);
  EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-6);  // a single triangle flattens isometrically
  expect_valid_atlas(m, r);
}

TEST(HardAtlas, TetrahedronFacesAreValidCharts) {
  // Face normals 109 degrees apart: no two faces fit the 40-degree segmentation cone together.
  Object o;
  o.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  o.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  for (AtlasMethod method : {AtlasMethod::LSCM, AtlasMethod::ARAP, AtlasMethod::Box}) {
    Model m = model_of(o);
    AtlasOptions opt;
    opt.method = method;
    AtlasReport r = build_atlas(m, opt);
    EXPECT_GE(r.charts, 2u) << int(method);  // a closed surface is cut
    // Flat faces unfold exactly; box projection maps each face onto a cube side (not isometric).
    if (method != AtlasMethod::Box) {
      EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-6) << int(method);
    }
    expect_valid_atlas(m, r);
  }
}

TEST(HardAtlas, TwoFansJoinedByOneVertexAreSeparateDisks) {
  // A bow tie: two hexagonal fans, in planes at 60 degrees to each other, sharing one rim vertex.
  Object o;
  uint32_t shared = add_fan(o, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1.0, 6);
  add_fan(o, {2, 0, 0}, {-1, 0, 0}, normalize(Vec3{0, 0.5, std::sqrt(0.75)}), 1.0, 6, shared);
  ASSERT_EQ(o.positions.size(), 13u);
  Model m = model_of(o);
  AtlasReport r = build_atlas(m, {});
  expect_valid_atlas(m, r);
  // The bridge vertex has a UV corner in each chart: the charts do not share it.
  std::set<uint32_t> uv_of_shared;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      if (o.triangles[t][c] == shared) uv_of_shared.insert(m.objects[0].uvs[0].index[3 * t + c]);
  EXPECT_GE(uv_of_shared.size(), 2u);
}

TEST(HardAtlas, NonManifoldVertexOfADoubleConeIsSplit) {
  // Two cones whose apexes are the same vertex: its triangles form two separate umbrellas.
  Object o;
  uint32_t apex = 0;
  o.positions.push_back({0, 0, 0});
  for (double z : {1.0, -1.0}) {
    std::vector<uint32_t> rim;
    for (int k = 0; k < 8; ++k) {
      double a = 2 * M_PI * k / 8;
      rim.push_back(uint32_t(o.positions.size()));
      o.positions.push_back({std::cos(a), std::sin(a), z});
    }
    for (int k = 0; k < 8; ++k)
      if (z > 0)
        o.triangles.push_back({apex, rim[k], rim[(k + 1) % 8]});
      else
        o.triangles.push_back({apex, rim[(k + 1) % 8], rim[k]});
  }
  Model m = model_of(o);
  AtlasReport r = build_atlas(m, {});
  EXPECT_GE(r.charts, 2u);
  expect_valid_atlas(m, r);
}

TEST(HardAtlas, DisconnectedPiecesOfVeryDifferentSizesShareOneAtlas) {
  // A unit fan, one 1000 times larger and one 1000 times smaller, in one object.
  Object o;
  add_fan(o, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1.0, 6);
  add_fan(o, {5000, 0, 0}, {0, 1, 0}, {0, 0, 1}, 1000.0, 6);
  add_fan(o, {-5, 0, 0}, {1, 0, 0}, {0, 0, 1}, 1e-3, 6);
  Model m = model_of(o);
  AtlasReport r = build_atlas(m, {});
  EXPECT_GE(r.charts, 3u);
  expect_valid_atlas(m, r);
}

// A torus of major radius 1 and minor radius 0.35, n x k quads split into triangles.
Object torus(int n, int k) {
  Object o;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      double a = 2 * M_PI * i / n, b = 2 * M_PI * j / k, rr = 1 + 0.35 * std::cos(b);
      o.positions.push_back({rr * std::cos(a), rr * std::sin(a), 0.35 * std::sin(b)});
    }
  auto v = [&](int i, int j) { return uint32_t((i % n) * k + (j % k)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      o.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      o.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  return o;
}

TEST(HardAtlas, TorusIsCutIntoDisks) {
  for (AtlasMethod method : {AtlasMethod::LSCM, AtlasMethod::ARAP, AtlasMethod::MeanValue}) {
    Model m = model_of(torus(32, 16));
    AtlasOptions opt;
    opt.method = method;
    AtlasReport r = build_atlas(m, opt);
    // Mean value coordinates fix each chart's boundary on a circle, so they stretch more.
    EXPECT_LT(r.metrics.stretch_l2, method == AtlasMethod::MeanValue ? 2.0 : 1.1) << int(method);
    EXPECT_GE(r.charts, 2u) << int(method);  // genus 1: no single cut-free disk
    expect_valid_atlas(m, r);
  }
}

}  // namespace
}  // namespace kiln
