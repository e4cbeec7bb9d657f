// curvature: mean curvature of analytic surfaces (sphere 1/r, cylinder 1/(2r), plane 0), its sign,
// its encoding, and finite values on broken meshes.
#include <gtest/gtest.h>

#include <cmath>

#include "bake_fixtures.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "kiln/param/projection.h"
#include "test_support.h"

namespace kiln {
namespace {

Model sphere_with_uvs(int rings, int segments, double r) {
  Model m = test::uv_sphere(rings, segments, r);
  project(m, ProjectionOptions{});
  return m;
}

// An open cylinder about z of radius r and height h, UVs (theta / 2pi, z / h); the seam column
// of positions is duplicated (as glTF files split it), which the curvature must weld.
Model cylinder(double r, double h, int around, int along) {
  Object o;
  o.name = "cylinder";
  CornerAttribute<Vec2> uv;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i <= around; ++i) {
      double th = i == around ? 0.0 : 2 * M_PI * i / around;  // the seam copy: bit-identical
      o.positions.push_back({r * std::cos(th), r * std::sin(th), h * j / along});
      o.normals.values.push_back({std::cos(th), std::sin(th), 0});
      uv.values.push_back({double(i) / around, double(j) / along});
    }
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      uint32_t a = j * (around + 1) + i, b = a + 1, c = a + around + 2, d = a + around + 1;
      o.triangles.push_back({a, b, c});
      o.triangles.push_back({a, c, d});
    }
  for (auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v), o.normals.index.push_back(v);
  o.uvs.push_back(uv);
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

// Texels fully covered by the low: interior texels of the charts.
bool fully_covered(const GBuffer& g, int x, int y) {
  for (int s = 0; s < g.samples_per_texel; ++s)
    if (!g.sample(x, y, s).covered()) return false;
  return true;
}

double decode(const BakeResult& r, int x, int y) {
  double s = 0.5 / r.stats[0].range->second;
  return (r.maps[0].image.at(x, y)[0] - 0.5) / s;
}

BakeResult bake_curvature_map(const Model& low, int size, double scale, const Model* high = nullptr) {
  BakeSettings s;
  s.maps = {MapKind::Curvature};
  s.width = s.height = size;
  s.curvature_scale = scale;
  s.high = high;
  return bake(low, s);
}

TEST(Curvature, SphereVerticesHaveInverseRadius) {
  const double r = 2.0;
  Model m = test::uv_sphere(48, 96, r);
  auto H = vertex_mean_curvature(m);
  ASSERT_EQ(H[0].size(), m.objects[0].positions.size());
  for (size_t v = 0; v < H[0].size(); ++v) EXPECT_NEAR(H[0][v], 1 / r, 0.02 / r) << v;
}

TEST(Curvature, SphereMapIsInverseRadiusAtInteriorTexels) {
  const double r = 2.0;
  Model m = sphere_with_uvs(48, 96, r);
  BakeResult res = bake_curvature_map(m, 128, 0.25);  // 0.5 + 0.5 * 0.25: well inside [0,1]
  ASSERT_TRUE(res.stats[0].range);
  EXPECT_DOUBLE_EQ(res.stats[0].range->second, 2.0);  // 0.5 / scale
  GBuffer g = test::gbuffer(m, 128);
  size_t checked = 0;
  for (int y = 0; y < 128; ++y) {
    double lat = (0.5 - (y + 0.5) / 128) * M_PI;
    if (std::abs(lat) > M_PI / 3) continue;  // the pole fans: thin triangles, checked per vertex above
    for (int x = 0; x < 128; ++x) {
      if (!fully_covered(g, x, y)) continue;
      ASSERT_NEAR(decode(res, x, y), 1 / r, 0.02 / r) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 128u * 128 / 2);
}

TEST(Curvature, SphereFromHighMeshAtHitPoints) {
  // A coarse low inside a fine high of the same radius: the map reads the high's curvature.
  const double r = 1.5;
  Model low = sphere_with_uvs(16, 32, r), high = test::uv_sphere(48, 96, r);
  BakeResult res = bake_curvature_map(low, 96, 0.2, &high);
  EXPECT_EQ(res.stats[0].misses, 0u);
  GBuffer g = test::gbuffer(low, 96);
  size_t checked = 0;
  for (int y = 0; y < 96; ++y) {
    double lat = (0.5 - (y + 0.5) / 96) * M_PI;
    if (std::abs(lat) > M_PI / 3) continue;
    for (int x = 0; x < 96; ++x) {
      if (!fully_covered(g, x, y)) continue;
      ASSERT_NEAR(decode(res, x, y), 1 / r, 0.02 / r) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 96u * 96 / 2);
}

TEST(Curvature, InsideOutSphereIsNegative) {
  Model m = sphere_with_uvs(32, 64, 1.0);
  for (auto& t : m.objects[0].triangles) std::swap(t[1], t[2]);
  auto H = vertex_mean_curvature(m);
  for (double h : H[0]) EXPECT_NEAR(h, -1.0, 0.02);
}

TEST(Curvature, CylinderIsHalfInverseRadius) {
  const double r = 0.5, h = 2.0;
  Model m = cylinder(r, h, 64, 64);
  BakeResult res = bake_curvature_map(m, 128, 0.5);
  GBuffer g = test::gbuffer(m, 128);
  size_t checked = 0;
  for (int y = 0; y < 128; ++y) {
    double v = 1 - (y + 0.5) / 128;
    if (v < 0.1 || v > 0.9) continue;  // the open rims
    for (int x = 0; x < 128; ++x) {
      ASSERT_TRUE(fully_covered(g, x, y));
      ASSERT_NEAR(decode(res, x, y), 1 / (2 * r), 0.02 / (2 * r)) << x << "," << y;  // seam columns included
      ++checked;
    }
  }
  EXPECT_GT(checked, 128u * 100);
  // The rims are boundaries: their vertices take the interior's value, not a one-sided estimate.
  auto H = vertex_mean_curvature(m);
  for (double k : H[0]) EXPECT_NEAR(k, 1 / (2 * r), 0.02 / (2 * r));
}

TEST(Curvature, PlaneIsExactlyFlatEverywhere) {
  // Random triangulation of a tilted, translated plane: rounding must not leak into the map,
  // whatever the automatic scale.
  Model m = test::unit_square(9, 5);
  for (Vec3& p : m.objects[0].positions) p = Vec3{3 * p.x + 0.2 * p.y + 100, p.y - p.x, 0.4 * p.x + 2 * p.y - 7};
  for (int ss : {1, 4}) {
    BakeSettings s;
    s.maps = {MapKind::Curvature};
    s.width = s.height = 64;
    s.supersample = ss;
    BakeResult res = bake(m, s);
    for (float v : res.maps[0].image.pixels) ASSERT_EQ(v, 0.5f);
  }
}

TEST(Curvature, AutomaticScaleMapsThe99thPercentileToTheRange) {
  const double r = 2.0;
  Model m = sphere_with_uvs(48, 96, r);
  BakeResult res = bake_curvature_map(m, 64, 0);
  ASSERT_TRUE(res.stats[0].range);
  // Every texel has |H| ~ 1/r, so the 99th percentile is 1/r within the discretisation's 2%.
  EXPECT_NEAR(res.stats[0].range->second, 1 / r, 0.02 / r);
  EXPECT_DOUBLE_EQ(res.stats[0].range->first, -res.stats[0].range->second);
  EXPECT_EQ(res.maps[0].type, PixelType::UInt16);
  EXPECT_EQ(res.maps[0].extension, ".png");
}

TEST(Curvature, BrokenMeshesGiveFiniteValues) {
  Object o;
  o.name = "broken";
  o.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0},   // 0-3: 0,1,3 collinear (zero area)
                 {0, 0, 1}, {0, 0, -1}, {0.5, 0.5, 1},         // 4-6: three triangles on edge 0-1 with 2
                 {5, 5, 5}, {1e-9, 0, 0}, {0, 1e-9, 0}};       // 7 isolated; 8, 9: a sliver at vertex 0
  o.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}, {1, 0, 5}, {0, 1, 6}, {2, 2, 1},
                 {0, 8, 9}, {0, 8, 2}, {1, 2, 6}, {1, 1, 1}};
  Model m;
  m.objects.push_back(o);
  auto H = vertex_mean_curvature(m);
  ASSERT_EQ(H[0].size(), o.positions.size());
  for (double h : H[0]) EXPECT_TRUE(std::isfinite(h));
  EXPECT_EQ(H[0][7], 0.0);  // no triangle: no neighbours
}

TEST(Curvature, CurvatureAndIdThroughTheBakeCli) {
  auto dir = test::temp_dir("curvature_cli");
  Model m = sphere_with_uvs(24, 48, 1.0);
  save_mesh(m, dir / "sphere.obj");
  auto run = test::run_kiln("bake --low " + test::shell_quote(dir / "sphere.obj") +
                            " --maps curvature,id --size 32 --out " + test::shell_quote(dir / "out"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  Image img = read_image(dir / "out" / "curvature.png");
  ASSERT_EQ(img.width, 32);
  ASSERT_EQ(img.channels, 1);
  Image id = read_image(dir / "out" / "id.png");
  ASSERT_EQ(id.channels, 3);
}

}  // namespace
}  // namespace kiln
