#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "chart_topology.h"
#include "test_support.h"

namespace kiln {
namespace {

Model without_uvs(Model m) {
  for (Object& o : m.objects) o.uvs.clear(), o.normals = {};
  return m;
}

Model load_reference(const std::string& name) {
  return without_uvs(load_mesh(test::data_dir() / "meshes" / (name + ".obj")));
}

using test::chart_topology;

TEST(Atlas, PlanarPatchMapsIsometrically) {
  Model m = without_uvs(test::unit_square(12, 7));
  // Tilted and far from the origin: the flattening must not care.
  for (Vec3& p : m.objects[0].positions) p = Vec3{1000 + 0.6 * p.x, -2000 + 0.8 * p.x, 500 + p.y};
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.charts, 1u);
  EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-6);
  EXPECT_NEAR(r.metrics.stretch_linf, 1.0, 1e-6);
  EXPECT_NEAR(r.metrics.angle_distortion, 0.0, 1e-6);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

class ReferenceMesh : public testing::TestWithParam<const char*> {};

TEST_P(ReferenceMesh, ChartsAreValidDisks) {
  Model m = load_reference(GetParam());
  AtlasReport r = build_atlas(m, {});
  EXPECT_GT(r.charts, 0u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  EXPECT_EQ(r.metrics.degenerate_uv, 0u);
  EXPECT_LT(r.metrics.stretch_l2, 1.01);
  EXPECT_GT(r.metrics.utilization, 0.4);
  for (size_t oi = 0; oi < m.objects.size(); ++oi) {
    const Object& o = m.objects[oi];
    ASSERT_TRUE(o.has_uvs(0));
    for (const Vec2& uv : o.uvs[0].values) {
      EXPECT_GE(uv.x, 0.0);
      EXPECT_LE(uv.x, 1.0);
      EXPECT_GE(uv.y, 0.0);
      EXPECT_LE(uv.y, 1.0);
    }
    for (const auto& [chart, top] : chart_topology(o, r.chart_of_triangle[oi])) {
      EXPECT_EQ(top.euler, 1) << GetParam() << " chart " << chart;
      EXPECT_EQ(top.loops, 1) << GetParam() << " chart " << chart;
    }
  }
  // The report's overlap count agrees with an independent count on the model.
  EXPECT_EQ(count_overlapping_texels(m, 0, 1024, 1024), 0u);
}

// The bunny is a scan (69k triangles, irregular): the boundary smoothing and free turns on real data.
INSTANTIATE_TEST_SUITE_P(Meshes, ReferenceMesh, testing::Values("spot", "teapot", "rocker-arm", "fandisk", "stanford-bunny"));

// Chart of the triangle covering each texel center of a width x height atlas (-1: none).
std::vector<int> chart_per_texel(const Object& o, const std::vector<int>& chart_of, int width, int height) {
  std::vector<int> out(size_t(width) * height, -1);
  for (size_t t = 0; t < o.triangles.size(); ++t) {
    if (chart_of[t] < 0) continue;
    Vec2 p[3];
    for (int c = 0; c < 3; ++c) p[c] = {o.uvs[0].at(t, c).x * width, o.uvs[0].at(t, c).y * height};
    double area = cross(p[1] - p[0], p[2] - p[0]);
    if (!(area > 0)) continue;
    int x0 = std::max(0, int(std::floor(std::min({p[0].x, p[1].x, p[2].x}))));
    int x1 = std::min(width - 1, int(std::floor(std::max({p[0].x, p[1].x, p[2].x}))));
    int y0 = std::max(0, int(std::floor(std::min({p[0].y, p[1].y, p[2].y}))));
    int y1 = std::min(height - 1, int(std::floor(std::max({p[0].y, p[1].y, p[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        Vec2 q{x + 0.5, y + 0.5};
        bool inside = true;
        for (int e = 0; e < 3; ++e) inside = inside && cross(p[(e + 1) % 3] - p[e], q - p[e]) >= 0;
        if (inside) out[size_t(y) * width + x] = chart_of[t];
      }
  }
  return out;
}

TEST(Atlas, ChartsKeepThePaddingBetweenThem) {
  // Texels of different charts are more than `padding` texels apart (Chebyshev distance):
  // the packer's footprints are conservative and dilated by the padding.
  Model m = load_reference("suzanne");
  AtlasOptions o;
  o.width = o.height = 256;
  o.padding = 3;
  AtlasReport r = build_atlas(m, o);
  ASSERT_GT(r.charts, 10u);
  std::vector<int> chart = chart_per_texel(m.objects[0], r.chart_of_triangle[0], 256, 256);
  size_t close = 0, covered = 0;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      int c = chart[size_t(y) * 256 + x];
      if (c < 0) continue;
      ++covered;
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= 256 || v >= 256) continue;
          int d = chart[size_t(v) * 256 + u];
          if (d >= 0 && d != c) ++close;
        }
    }
  EXPECT_GT(covered, 256u * 256u / 3);
  EXPECT_EQ(close, 0u);
}

TEST(Atlas, MergesDoNotCreateStretchedTriangles) {
  // Merging charts is refused when the union's worst triangle would stretch beyond 2x (or its
  // parts' own worst); on cheburashka unrestricted merging reached an L-inf stretch of 3.87.
  Model m = load_reference("cheburashka");
  AtlasReport r = build_atlas(m, {});
  EXPECT_LE(r.metrics.stretch_linf, 2.0);
  EXPECT_LT(r.metrics.stretch_l2, 1.005);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

Model one_triangle() {
  Object o;
  o.positions = {{0, 0, 0}, {2, 0, 0}, {0.5, 1, 0.3}};
  o.triangles = {{0, 1, 2}};
  Model m;
  m.objects.push_back(o);
  return m;
}

TEST(Atlas, SingleTriangle) {
  Model m = one_triangle();
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.charts, 1u);
  EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-9);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_GT(r.metrics.utilization, 0.2);  // a triangle fills at most half of its rectangle
}

TEST(Atlas, DisconnectedComponentsGetSeparateCharts) {
  Model a = without_uvs(test::unit_square(4, 1));
  Object b = a.objects[0];
  for (Vec3& p : b.positions) p = p + Vec3{5, 0, 0};
  // Second component in the same object.
  uint32_t base = uint32_t(a.objects[0].positions.size());
  for (const Vec3& p : b.positions) a.objects[0].positions.push_back(p);
  for (auto t : b.triangles) a.objects[0].triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  AtlasReport r = build_atlas(a, {});
  EXPECT_GE(r.charts, 2u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-6);
}

TEST(Atlas, ZeroAreaAndDuplicateFacesDoNotBreakIt) {
  Model m = without_uvs(test::unit_square(6, 3));
  Object& o = m.objects[0];
  size_t n = o.triangles.size();
  o.triangles.push_back(o.triangles[5]);                        // duplicate
  o.triangles.push_back({o.triangles[9][2], o.triangles[9][1], o.triangles[9][0]});  // duplicate, reversed
  o.triangles.push_back({0, 0, 1});                             // repeated vertex
  o.positions.push_back({0.5, 0.0, 0.0});                       // collinear with 0 and 1
  o.triangles.push_back({0, 1, uint32_t(o.positions.size() - 1)});
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.degenerate_triangles, 2u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  ASSERT_EQ(o.uvs[0].index.size(), 3 * (n + 4));
  for (const Vec2& uv : o.uvs[0].values) EXPECT_TRUE(isfinite(uv));
}

TEST(Atlas, NonManifoldEdgeIsCut) {
  Object o;
  o.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  o.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};  // three triangles on edge 0-1
  Model m;
  m.objects.push_back(o);
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

TEST(Atlas, ClosedSurfaceIsCutIntoDisks) {
  Model m = test::uv_sphere(16, 24);
  AtlasReport r = build_atlas(m, {});
  EXPECT_GE(r.charts, 2u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  for (const auto& [chart, top] : chart_topology(m.objects[0], r.chart_of_triangle[0])) {
    EXPECT_EQ(top.euler, 1);
    EXPECT_EQ(top.loops, 1);
  }
}

TEST(Atlas, ExistingUvsKeptUnlessReparam) {
  Model m = test::unit_square(4, 2);
  std::vector<Vec2> before = m.objects[0].uvs[0].values;
  AtlasReport r = build_atlas(m, {});
  EXPECT_EQ(r.objects_kept, 1u);
  EXPECT_EQ(r.charts, 0u);
  EXPECT_EQ(m.objects[0].uvs[0].values.size(), before.size());
  AtlasOptions o;
  o.reparam = true;
  r = build_atlas(m, o);
  EXPECT_EQ(r.objects_parametrized, 1u);
  EXPECT_EQ(r.charts, 1u);
}

TEST(Atlas, TexelsPerUnitSetsTheDensity) {
  Model m = without_uvs(test::unit_square(4, 5));
  AtlasOptions o;
  o.texels_per_unit = 100;
  o.padding = 2;
  AtlasReport r = build_atlas(m, o);
  // The unit square is 100 x 100 texels; the atlas is chosen just around it.
  EXPECT_GE(r.width, 100);
  EXPECT_GE(r.height, 100);
  EXPECT_LE(r.width * r.height, 130 * 130);
  double area_texels = r.metrics.utilization * r.width * r.height;
  EXPECT_NEAR(area_texels, 100.0 * 100.0, 1.0);
}

TEST(Atlas, SameOutputForAnyThreadCount) {
  auto run = [](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    Model m = load_reference("spot");
    build_atlas(m, {});
    return m.objects[0].uvs[0];
  };
  CornerAttribute<Vec2> a = run(1), b = run(2);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(a.index, b.index);
  for (size_t i = 0; i < a.values.size(); ++i) ASSERT_TRUE(a.values[i] == b.values[i]) << i;
}

class Method : public testing::TestWithParam<AtlasMethod> {};

TEST_P(Method, HemisphereWithoutFlipsOrOverlaps) {
  Model m = test::uv_sphere(12, 16);
  // Keep the upper half: a disk.
  Object& o = m.objects[0];
  std::vector<std::array<uint32_t, 3>> upper;
  for (const auto& t : o.triangles)
    if (o.positions[t[0]].z + o.positions[t[1]].z + o.positions[t[2]].z > 0) upper.push_back(t);
  o.triangles = upper;
  AtlasOptions opt;
  opt.method = GetParam();
  AtlasReport r = build_atlas(m, opt);
  EXPECT_GE(r.charts, 1u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
  EXPECT_LT(r.metrics.stretch_l2, 1.5);
}

INSTANTIATE_TEST_SUITE_P(All, Method,
                         testing::Values(AtlasMethod::LSCM, AtlasMethod::ARAP, AtlasMethod::Conformal,
                                         AtlasMethod::Authalic, AtlasMethod::MeanValue,
                                         AtlasMethod::Box));

TEST(Atlas, BoxProjectionOfACubeHasSixIsometricCharts) {
  Object o;
  for (int i = 0; i < 8; ++i) o.positions.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  // Counter-clockwise seen from outside.
  o.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  Model m;
  m.objects.push_back(o);
  AtlasOptions opt;
  opt.method = AtlasMethod::Box;
  AtlasReport r = build_atlas(m, opt);
  EXPECT_EQ(r.charts, 6u);
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_NEAR(r.metrics.stretch_l2, 1.0, 1e-9);
}

TEST(Atlas, BadOptionsThrow) {
  Model m = one_triangle();
  AtlasOptions o;
  o.width = 0;
  EXPECT_THROW(build_atlas(m, o), Error);
  o = {};
  o.padding = -1;
  EXPECT_THROW(build_atlas(m, o), Error);
  o = {};
  o.max_stretch = 0.5;
  EXPECT_THROW(build_atlas(m, o), Error);
}

}  // namespace
}  // namespace kiln
