// Hard cases for the primary rays (issue 7, "Rays"): rays exactly through shared edges and
// vertices of a watertight high, grazing rays along faces parallel to them, rays that start on
// the high's edges and vertices, back-face hits, and a high that lies partly beyond the max
// distance. Every coordinate that a ray is meant to hit exactly is dyadic (a multiple of 1/64 or
// 1/128), so the low points, the Embree scene's float coordinates and its offset are all exact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "bake_fixtures.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/validate.h"

namespace kiln {
namespace {

using test::angle_deg;
using test::decode;

// A height field on an arbitrary grid: vertex (i, j) at (xs[i], ys[j], zs[i]) (z depends on the
// column only, so repeated xs with different z make vertical walls). UVs = (x, y); no normals.
// closed = true adds a bottom at z = bottom and four side walls, making the mesh watertight.
Model column_field(const std::vector<double>& xs, const std::vector<double>& zs, const std::vector<double>& ys,
                   bool closed = false, double bottom = -1) {
  Object o;
  o.name = "field";
  const uint32_t nx = uint32_t(xs.size()), ny = uint32_t(ys.size());
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) o.positions.push_back({xs[i], ys[j], zs[i]});
  auto top = [&](uint32_t i, uint32_t j) { return j * nx + i; };
  for (uint32_t j = 0; j + 1 < ny; ++j)
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      uint32_t a = top(i, j), b = top(i + 1, j), c = top(i + 1, j + 1), d = top(i, j + 1);
      o.triangles.push_back({a, b, c});
      o.triangles.push_back({a, c, d});
    }
  if (closed) {
    const uint32_t base = uint32_t(o.positions.size());
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i) o.positions.push_back({xs[i], ys[j], bottom});
    auto bot = [&](uint32_t i, uint32_t j) { return base + j * nx + i; };
    for (uint32_t j = 0; j + 1 < ny; ++j)
      for (uint32_t i = 0; i + 1 < nx; ++i) {
        uint32_t a = bot(i, j), b = bot(i + 1, j), c = bot(i + 1, j + 1), d = bot(i, j + 1);
        o.triangles.push_back({a, c, b});  // facing down
        o.triangles.push_back({a, d, c});
      }
    // Walls: the boundary loop of the top (counter-clockwise seen from above) joined to the bottom.
    std::vector<std::pair<uint32_t, uint32_t>> loop;  // (i, j) around the border
    for (uint32_t i = 0; i + 1 < nx; ++i) loop.push_back({i, 0});
    for (uint32_t j = 0; j + 1 < ny; ++j) loop.push_back({nx - 1, j});
    for (uint32_t i = nx - 1; i > 0; --i) loop.push_back({i, ny - 1});
    for (uint32_t j = ny - 1; j > 0; --j) loop.push_back({0, j});
    for (size_t k = 0; k < loop.size(); ++k) {
      auto [i0, j0] = loop[k];
      auto [i1, j1] = loop[(k + 1) % loop.size()];
      uint32_t t0 = top(i0, j0), t1 = top(i1, j1), b0 = bot(i0, j0), b1 = bot(i1, j1);
      o.triangles.push_back({b0, b1, t1});
      o.triangles.push_back({b0, t1, t0});
    }
  }
  test::set_planar_uvs(o);
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

// The unit square as two triangles in z = 0, UV = (x, y), normal +z: texel-centre low points
// are exact (their barycentrics are dyadic).
Model unit_quad() { return test::unit_square(1, 1); }

constexpr int kSize = 32;
double center(int i) { return (i + 0.5) / kSize; }  // texel centre u of column i (and v of row 31 - i)

std::vector<double> texel_centres(double shift = 0) {
  std::vector<double> v;
  for (int i = 0; i < kSize; ++i) v.push_back(center(i) + shift);
  return v;
}

BakeSettings extrusion(const Model& high, double e, double d) {
  BakeSettings s;
  s.maps = {MapKind::Height, MapKind::Normal, MapKind::Miss};
  s.width = s.height = kSize;
  s.padding = 0;
  s.high = &high;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = e;
  s.rays.max_distance = d;
  return s;
}

// Height of texel (x, y) in world units, from a map baked with height_range (lo, hi).
double height_at(const BakeResult& r, int x, int y, double lo, double hi) {
  return lo + r.maps[0].image.at(x, y)[0] * (hi - lo);
}

TEST(HardRays, RaysThroughSharedEdgesAndVerticesOfAWatertightHighNeverMiss) {
  // A closed zigzag solid: ridges (z = 1) under the texel centres of even columns, valleys (z = 0)
  // under odd ones, faces at 88 degrees from the horizontal, so every ray from a texel centre
  // runs almost along two faces and meets exactly their shared edge. Rows of vertices sit under
  // the texel centres (ray through a vertex shared by six triangles) or a quarter texel off
  // (ray through the interior of a ridge or valley edge).
  for (double dy : {0.0, 0.25 / kSize}) {
    std::vector<double> xs{0}, zs{0.5};
    for (int i = 0; i < kSize; ++i) xs.push_back(center(i)), zs.push_back(i % 2 == 0 ? 1.0 : 0.0);
    xs.push_back(1), zs.push_back(0.5);
    std::vector<double> ys{0};
    for (double y : texel_centres(dy)) ys.push_back(y);
    ys.push_back(1);
    Model high = column_field(xs, zs, ys, true, -1);
    MeshProblems p = inspect(high);
    ASSERT_EQ(p.boundary_edges, 0u);
    ASSERT_EQ(p.nonmanifold_edges, 0u);
    Model low = unit_quad();
    BakeSettings s = extrusion(high, 1.25, 1.5);
    s.height_range = std::pair{-0.25, 1.25};
    BakeResult r = bake(low, s);
    EXPECT_EQ(r.missed_samples, 0u) << "dy " << dy;
    EXPECT_EQ(r.missed_texels, 0u) << "dy " << dy;
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        ASSERT_NEAR(height_at(r, x, y, -0.25, 1.25), x % 2 == 0 ? 1.0 : 0.0, 1e-4) << x << "," << y << " dy " << dy;
        ASSERT_EQ(r.maps[2].image.at(x, y)[0], 0.0f);
        for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(r.maps[1].image.at(x, y)[c]));
      }
  }
}

TEST(HardRays, GrazingRaysAlongVerticalWallsStopOnTheWall) {
  // Battlements: flat treads alternating between z = 0.05 and z = 0, joined by vertical walls
  // exactly under the texel centres of even columns. A ray down such a wall lies in the wall's
  // plane (parallel to it: no hit on the wall itself); it must stop on the wall's contact
  // segment, not slip through the crack at its top or bottom edge to the bottom of the solid.
  // Odd columns see their tread.
  std::vector<double> xs{0}, zs{0.0};
  for (int k = 0; k < kSize / 2; ++k) {
    double wall = center(2 * k), before = (k % 2 == 0) ? 0.05 : 0.0;  // step k-1's level (step -1: 0.05)
    double after = (k % 2 == 0) ? 0.0 : 0.05;
    if (k == 0) zs[0] = before;
    xs.push_back(wall), zs.push_back(before);
    xs.push_back(wall), zs.push_back(after);
  }
  xs.push_back(1), zs.push_back(zs.back());
  std::vector<double> ys{0};
  for (double y : texel_centres()) ys.push_back(y);
  ys.push_back(1);
  Model high = column_field(xs, zs, ys, true, -1);
  ASSERT_EQ(inspect(high).boundary_edges, 0u);
  Model low = unit_quad();
  BakeSettings s = extrusion(high, 0.25, 0.5);
  s.height_range = std::pair{-0.25, 0.25};
  BakeResult r = bake(low, s);
  EXPECT_EQ(r.missed_texels, 0u);
  size_t on_top = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      // Texel 2k+1 lies on step k (0 for even k, 0.05 for odd k): exact.
      double h = height_at(r, x, y, -0.25, 0.25);
      if (x % 2 == 1) {
        ASSERT_NEAR(h, (x / 2) % 2 == 0 ? 0.0 : 0.05, 1e-5) << x << "," << y;
        continue;
      }
      // Texel 2k lies on wall k: the ray touches the wall along its whole height, so either end
      // is on the surface: the top edge (0.05), or the lower tread (0) when double rounding of
      // the low point (1e-17) puts the ray a hair to the low side. Nothing in between, no miss.
      ASSERT_TRUE(std::abs(h - 0.05) < 1e-5 || std::abs(h) < 1e-5) << x << "," << y << ": " << h;
      on_top += std::abs(h - 0.05) < 1e-5;
    }
  EXPECT_GT(on_top, 0u);
}

TEST(HardRays, RaysStartingOnHighEdgesAndVerticesFindTheSurfaceAtHeightZero) {
  // The low has the high's positions and triangles, a zigzag whose vertices (dy = 0) or ridge
  // and valley edges (dy = a quarter texel) lie exactly under the texel centres, so every ray
  // starts on a vertex or an edge of the high (moved off it by the scene epsilon). The low's
  // normals are +z, so each ray crosses the surface there (from the front side to the back)
  // and both modes must find it at height 0.
  //
  // (With the low's own angle-weighted normals, vertical only to 1e-15, extrusion rays miss at
  // some valley edges: the next test, skipped as a known bug.)
  for (double dy : {0.0, 0.25 / kSize}) {
    std::vector<double> xs{0}, zs{0.05};
    for (int i = 0; i < kSize; ++i) xs.push_back(center(i)), zs.push_back(i % 2 == 0 ? 0.1 : 0.0);
    xs.push_back(1), zs.push_back(0.05);
    std::vector<double> ys{0};
    for (double y : texel_centres(dy)) ys.push_back(y);
    ys.push_back(1);
    Model high = column_field(xs, zs, ys);
    compute_vertex_normals(high.objects[0]);
    Model low = column_field(xs, zs, ys);
    low.objects[0].normals.values = {{0, 0, 1}};
    low.objects[0].normals.index.assign(3 * low.objects[0].triangles.size(), 0);
    for (RayMode mode : {RayMode::FrontBack, RayMode::Extrusion}) {
      BakeSettings s = extrusion(high, 0, 0);
      s.rays.mode = mode;
      s.height_range = std::pair{-0.01, 0.01};
      BakeResult r = bake(low, s);
      std::string missed;
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
          if (r.maps[2].image.at(x, y)[0] != 0) missed += " (" + std::to_string(x) + "," + std::to_string(y) + ")";
      EXPECT_EQ(r.missed_texels, 0u) << "dy " << dy << " mode " << int(mode) << ": missed" << missed;
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          ASSERT_NEAR(height_at(r, x, y, -0.01, 0.01), 0.0, 1e-5) << x << "," << y << " dy " << dy;
          for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(r.maps[1].image.at(x, y)[c]));
        }
    }
  }
}

TEST(HardRays, ExtrusionRaysAlongComputedNormalsThroughValleyEdgesNeverMiss) {
  // As above but the low keeps the angle-weighted vertex normals of compute_vertex_normals: they
  // are vertical to 1e-15 (by symmetry), so every ray still crosses the surface transversally,
  // through the interior of a valley edge when dy is a quarter texel. Such directions once made
  // 14 valley texels of the border row miss (Embree's huge reciprocal of the 1e-15 component);
  // embree_scene.cpp now drops components below float resolution.
  const double dy = 0.25 / kSize;
  std::vector<double> xs{0}, zs{0.05};
  for (int i = 0; i < kSize; ++i) xs.push_back(center(i)), zs.push_back(i % 2 == 0 ? 0.1 : 0.0);
  xs.push_back(1), zs.push_back(0.05);
  std::vector<double> ys{0};
  for (double y : texel_centres(dy)) ys.push_back(y);
  ys.push_back(1);
  Model m = column_field(xs, zs, ys);
  compute_vertex_normals(m.objects[0]);
  BakeSettings s = extrusion(m, 0, 0);
  s.height_range = std::pair{-0.01, 0.01};
  BakeResult r = bake(m, s);
  std::string missed;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      if (r.maps[2].image.at(x, y)[0] != 0) missed += " (" + std::to_string(x) + "," + std::to_string(y) + ")";
  EXPECT_EQ(r.missed_texels, 0u) << "missed" << missed;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) ASSERT_NEAR(height_at(r, x, y, -0.01, 0.01), 0.0, 1e-5) << x << "," << y;
}

// A plane z = 0.05 + 0.1 x over [-1/8, 9/8]^2 with its analytic normal; reversed = clockwise.
Model tilted_plane(bool reversed, bool with_normals) {
  std::vector<double> xs, zs;
  for (int i = 0; i <= 9; ++i) xs.push_back(-0.125 + 0.125 * i), zs.push_back(0.05 + 0.1 * xs.back());
  Model m = column_field(xs, zs, xs);
  Object& o = m.objects[0];
  if (reversed)
    for (auto& t : o.triangles) std::swap(t[1], t[2]);
  o.uvs.clear();
  if (with_normals) {
    o.normals.values = {normalize(Vec3{-0.1, 0, 1})};
    o.normals.index.assign(3 * o.triangles.size(), 0);
  }
  return m;
}

TEST(HardRays, BackFacesAreHitAndTheirStoredNormalIsBaked) {
  // Documented behaviour: rays hit back faces like front faces (Embree without culling), and the
  // normal baked is the high's own: its stored normals, else its geometric normal by winding.
  // So a high with reversed winding but correct normals bakes exactly like the correct one, and
  // one with reversed winding and no normals bakes normals pointing into the low (tangent z < 0).
  Model low = unit_quad();
  Model front = tilted_plane(false, true), back = tilted_plane(true, true), bare = tilted_plane(true, false);
  auto run = [&](const Model& high) {
    BakeSettings s = extrusion(high, 0.25, 0.5);
    s.maps = {MapKind::Height, MapKind::Normal, MapKind::NormalObject};
    s.height_range = std::pair{-0.25, 0.25};
    return bake(low, s);
  };
  BakeResult rf = run(front), rb = run(back), rn = run(bare);
  EXPECT_EQ(rf.missed_texels, 0u);
  EXPECT_EQ(rb.missed_texels, 0u);
  EXPECT_EQ(rn.missed_texels, 0u);
  const Vec3 n = normalize(Vec3{-0.1, 0, 1});
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      double u = center(x);
      ASSERT_NEAR(height_at(rf, x, y, -0.25, 0.25), 0.05 + 0.1 * u, 1e-5);
      for (int m = 0; m < 3; ++m)
        for (int c = 0; c < rf.maps[m].image.channels; ++c) {
          ASSERT_NEAR(rb.maps[m].image.at(x, y)[c], rf.maps[m].image.at(x, y)[c], 1e-6) << rf.maps[m].name;
          ASSERT_TRUE(std::isfinite(rn.maps[m].image.at(x, y)[c]));
        }
      ASSERT_NEAR(rn.maps[0].image.at(x, y)[0], rf.maps[0].image.at(x, y)[0], 1e-6);  // height does not care
      ASSERT_LT(angle_deg(decode(rf.maps[1].image.at(x, y)), n), 0.01);
      ASSERT_LT(angle_deg(decode(rn.maps[1].image.at(x, y)), -n), 0.01);
      ASSERT_LT(angle_deg(decode(rn.maps[2].image.at(x, y)), -n), 0.01);
    }
}

TEST(HardRays, HighPartlyBeyondMaxDistanceCountsMissesExactly) {
  // The high z = 0.4 x - 0.3 is within reach of a ray from z = +0.1 down to z = -0.1 only for
  // x >= 0.5: texel columns 0..15 miss (counted, 0 in every map, 1 in the miss map), columns
  // 16..31 hit at the analytic height. Both bounded modes.
  std::vector<double> xs, zs;
  for (int i = 0; i <= 10; ++i) xs.push_back(-0.125 + 0.125 * i), zs.push_back(0.4 * xs.back() - 0.3);
  Model high = column_field(xs, zs, xs);
  Model low = unit_quad();
  for (RayMode mode : {RayMode::Extrusion, RayMode::FrontBack}) {
    BakeSettings s = extrusion(high, 0.1, 0.2);
    s.maps = {MapKind::Height, MapKind::Normal, MapKind::Miss, MapKind::Position, MapKind::NormalObject};
    s.rays.mode = mode;
    s.rays.front = s.rays.back = 0.1;
    s.rays.relative = false;
    s.height_range = std::pair{-0.1, 0.1};
    BakeResult r = bake(low, s);
    const size_t misses = size_t(kSize / 2) * kSize;
    EXPECT_EQ(r.missed_texels, misses) << int(mode);
    EXPECT_EQ(r.missed_samples, misses) << int(mode);
    for (const MapStats& st : r.stats) EXPECT_EQ(st.misses, misses) << st.name;
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bool hit = x >= kSize / 2;
        ASSERT_EQ(r.maps[2].image.at(x, y)[0], hit ? 0.0f : 1.0f) << x << "," << y;
        if (hit) {
          ASSERT_NEAR(height_at(r, x, y, -0.1, 0.1), 0.4 * center(x) - 0.3, 1e-5) << x << "," << y;
          ASSERT_NEAR(r.maps[3].image.at(x, y)[2], 0.4 * center(x) - 0.3, 1e-6);
        } else {
          for (int m : {0, 1, 3, 4})
            for (int c = 0; c < r.maps[m].image.channels; ++c)
              ASSERT_EQ(r.maps[m].image.at(x, y)[c], 0.0f) << r.maps[m].name << " " << x << "," << y;
        }
      }
    // With padding the missed texels are filled from the hit ones, never with garbage.
    s.padding = 4;
    BakeResult p = bake(low, s);
    for (const BakedMap& m : p.maps)
      for (float v : m.image.pixels) ASSERT_TRUE(std::isfinite(v)) << m.name;
    for (int y = 0; y < kSize; ++y)
      for (int x = kSize / 2 - 4; x < kSize / 2; ++x)
        ASSERT_NEAR(height_at(p, x, y, -0.1, 0.1), 0.4 * center(kSize / 2) - 0.3, 1e-5) << x << "," << y;
  }
}

// The plane z = 0.05 + 0.2 x + 0.1 y on the texel-corner grid of a 32 x 32 texture, each cell
// split into a sliver of aspect ~1e6 along its diagonal (which runs through the texel centre)
// and three other triangles:
//   a b m, b c m, a m c (the sliver: m is 1e-6 of a cell off the diagonal a-c), a c d.
Model sliver_plane(double delta) {
  Model m;
  m.objects.push_back(test::sliver_plane(kSize, delta, [](double x, double y) { return 0.05 + 0.2 * x + 0.1 * y; }));
  return m;
}

TEST(HardRays, NeedleHighGivesAnalyticNormalWithoutMisses) {
  // Every texel-centre ray meets the long edge of a sliver (aspect 1e6, which Embree's float
  // coordinates flatten onto the diagonal); with 4 samples per texel the others land inside the
  // slivers' neighbours. No sample may miss, and every map is the plane's analytic value.
  Model high = sliver_plane(1e-6), low = unit_quad();
  BakeSettings s = extrusion(high, 0.5, 1.0);
  s.maps = {MapKind::Height, MapKind::Normal, MapKind::Miss, MapKind::NormalObject};
  s.supersample = 4;
  s.height_range = std::pair{0.0, 0.5};
  BakeResult r = bake(low, s);
  EXPECT_EQ(r.missed_samples, 0u);
  const Vec3 n = normalize(Vec3{-0.2, -0.1, 1});
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      double u = center(x), v = 1 - (y + 0.5) / kSize;
      ASSERT_NEAR(height_at(r, x, y, 0.0, 0.5), 0.05 + 0.2 * u + 0.1 * v, 1e-4) << x << "," << y;
      ASSERT_LT(angle_deg(decode(r.maps[1].image.at(x, y)), n), 0.05) << x << "," << y;
      ASSERT_LT(angle_deg(decode(r.maps[3].image.at(x, y)), n), 0.05) << x << "," << y;
    }
}

}  // namespace
}  // namespace kiln
