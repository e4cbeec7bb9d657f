#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/bake.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/projection.h"
#include "test_support.h"

namespace kiln {
namespace {

GBuffer raster(const Model& m, int w, int h, int supersample = 1) {
  RasterOptions o;
  o.width = w;
  o.height = h;
  o.supersample = supersample;
  return rasterize(m, o);
}

// An affine map from UV to a tilted plane, so position is an exact linear function of UV.
Vec3 plane_point(Vec2 uv) { return {2 * uv.x + 0.3 * uv.y + 1, -uv.x + uv.y, 0.5 * uv.x - 0.2 * uv.y + 3}; }

TEST(GeometryMaps, PlanarPositionEqualsAnalyticAtTexelCenters) {
  Model m = test::unit_square(7, 3);
  for (Vec3& p : m.objects[0].positions) p = plane_point({p.x, p.y});
  for (auto [w, h] : {std::pair{64, 64}, std::pair{100, 37}}) {
    GBuffer g = raster(m, w, h);
    BakedMap map = bake_position(m, g);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        ASSERT_TRUE(g.sample(x, y, 0).covered());
        Vec3 expected = plane_point({(x + 0.5) / w, 1.0 - (y + 0.5) / h});
        const float* got = map.image.at(x, y);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[c], expected[c], 1e-6) << x << "," << y;
      }
  }
}

TEST(GeometryMaps, CoverageIsBinaryAtOneSampleAndAreaWithSupersampling) {
  // One generic triangle (edges at no special angle to the texel grid).
  Model m;
  Object o;
  o.positions = {{0.1, 0.13, 0}, {0.83, 0.27, 0}, {0.35, 0.91, 0}};
  o.triangles = {{0, 1, 2}};
  o.uvs.resize(1);
  for (const Vec3& p : o.positions) o.uvs[0].values.push_back({p.x, p.y});
  o.uvs[0].index = {0, 1, 2};
  m.objects.push_back(o);
  double area = 0.5 * cross(Vec2{0.73, 0.14}, Vec2{0.25, 0.78});
  const int size = 50;
  double perimeter_texels = size * (length(Vec2{0.73, 0.14}) + length(Vec2{0.48, -0.64}) + length(Vec2{0.25, 0.78}));
  BakedMap c1 = bake_coverage(raster(m, size, size));
  for (float v : c1.image.pixels) ASSERT_TRUE(v == 0.0f || v == 1.0f);
  for (int n : {4, 16, 64}) {
    BakedMap c = bake_coverage(raster(m, size, size, n));
    double sum = 0;
    for (float v : c.image.pixels) sum += v;
    // Only texels the edges cross are partial; each is resolved to about 1/n, and their
    // errors partly cancel: the total stays within (edge texels)/n.
    EXPECT_NEAR(sum, area * size * size, perimeter_texels / n) << n << " samples";
  }
}

// For every covered texel, the spherical coordinates of the baked position are the texel
// center's (s, t) to within a texel, and the position lies on the owning triangle's plane.
void check_spherical_position_map(Model m, int size, double pole_margin) {
  project(m, {});
  Vec3 center = m.bounds().center();
  double radius = 0;
  for (const Vec3& p : m.objects[0].positions) radius = std::max(radius, length(p - center));
  GBuffer g = raster(m, size, size);
  BakedMap map = bake_position(m, g);
  size_t checked = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const TexelSample& ts = g.sample(x, y, 0);
      if (!ts.covered()) continue;
      const float* v = map.image.at(x, y);
      Vec3 p{v[0], v[1], v[2]};
      const Object& o = m.objects[ts.object];
      Vec3 a = o.corner_position(ts.triangle, 0), b = o.corner_position(ts.triangle, 1),
           c = o.corner_position(ts.triangle, 2);
      Vec3 n = normalize(cross(b - a, c - a));
      ASSERT_LT(std::fabs(dot(p - a, n)), 1e-6 * radius) << "texel " << x << "," << y;
      Vec2 st = spherical_st(p, center, {0, 0, 1});
      Vec2 uv = g.sample_uv(x, y, 0);
      if (uv.y < pole_margin || uv.y > 1 - pole_margin) continue;
      double ds = std::remainder(st.x - uv.x, 1.0);  // periodic in s
      ASSERT_LE(std::fabs(ds), 1.0 / size) << "texel " << x << "," << y;
      ASSERT_LE(std::fabs(st.y - uv.y), 1.0 / size) << "texel " << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, size_t(size) * size / 20);
}

TEST(GeometryMaps, SphericalPositionMapOfSphereInvertsProjection) {
  check_spherical_position_map(test::uv_sphere(64, 96), 512, 0.1);
}

TEST(GeometryMaps, SphericalPositionMapOfBunnyInvertsProjection) {
  check_spherical_position_map(load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj"), 512, 0.1);
}

TEST(GeometryMaps, ObjectNormalsOfSphereAreUnitRadial) {
  Model m = test::uv_sphere(32, 48);
  project(m, {});
  GBuffer g = raster(m, 128, 128);
  BakedMap map = bake_normal_object(m, g);
  BakedMap pos = bake_position(m, g);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      const float* e = map.image.at(x, y);
      Vec3 n{e[0] * 2.0 - 1, e[1] * 2.0 - 1, e[2] * 2.0 - 1};
      ASSERT_NEAR(length(n), 1.0, 1e-6);
      const float* p = pos.image.at(x, y);
      // Interpolated vertex normals of a 48-segment sphere stay within ~4 degrees of radial.
      ASSERT_GT(dot(n, normalize(Vec3{p[0], p[1], p[2]})), std::cos(4.0 * M_PI / 180));
    }
}

TEST(GeometryMaps, PaddingGrowsValuesAndLeavesTheRestZero) {
  Model m = test::unit_square(2, 1);
  for (Vec3& p : m.objects[0].positions) p = {p.x * 0.25 + 0.5, p.y * 0.25 + 0.5, 1.0};
  for (auto& uv : m.objects[0].uvs[0].values) uv = {uv.x * 0.25 + 0.5, uv.y * 0.25 + 0.5};
  BakeSettings s;
  s.maps = {MapKind::Position, MapKind::Coverage};
  s.width = s.height = 64;
  s.padding = 3;
  BakeResult r = bake(m, s);
  const Image& pos = r.maps[0].image;
  const Image& cov = r.maps[1].image;
  // The chart covers texels [32, 48) in x; padding reaches 3 texels beyond, then zero.
  int row = 64 - 1 - 40;  // v = 40.5/64: through the chart
  for (int x = 0; x < 64; ++x) {
    bool inside = x >= 32 && x < 48;
    bool padded = (x >= 29 && x < 32) || (x >= 48 && x < 51);
    EXPECT_EQ(cov.at(x, row)[0], inside ? 1.0f : 0.0f) << x;
    EXPECT_EQ(pos.at(x, row)[2], inside || padded ? 1.0f : 0.0f) << x;
  }
}

TEST(GeometryMaps, UnknownMapAndMissingUvsAreRefused) {
  Model m = test::uv_sphere(4, 6);
  BakeSettings s;
  s.maps = {MapKind::Position};
  s.width = s.height = 16;
  EXPECT_THROW(bake(m, s), Error);  // no UVs
  project(m, {});
  s.maps = {MapKind::Irradiance};  // a lighting map: bake_lighting's, not bake's
  EXPECT_THROW(bake(m, s), Error);
  try {
    parse_map("no-such-map");
    ADD_FAILURE() << "parse_map accepted an unknown name";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown map 'no-such-map' (known: position, normal-object"), std::string::npos)
        << e.what();
  }
}

TEST(MapKinds, NamesRoundTripAndTraitsMatchTheBakedFiles) {
  for (const MapTraits& t : map_table()) {
    EXPECT_EQ(traits(t.kind).name, std::string(t.name));
    EXPECT_EQ(parse_map(t.name), t.kind);
  }
  EXPECT_EQ(parse_maps("ao,,normal"), (std::vector<MapKind>{MapKind::Ao, MapKind::Normal}));
  EXPECT_EQ(map_table().size(), size_t(MapKind::Lightmap) + 1);
  // Every geometry map that needs no high bakes with the extension and type the table gives.
  Model m = test::uv_sphere(8, 12);
  project(m, {});
  BakeSettings s;
  s.width = s.height = 16;
  s.occlusion.samples = 4;
  for (const MapTraits& t : map_table())
    if (!t.lighting && !t.needs_high) s.maps.push_back(t.kind);
  BakeResult r = bake(m, s);
  ASSERT_EQ(r.maps.size(), s.maps.size());
  for (size_t i = 0; i < s.maps.size(); ++i) {
    const MapTraits& t = traits(s.maps[i]);
    EXPECT_EQ(r.maps[i].name, t.name);
    EXPECT_EQ(r.maps[i].extension, t.extension) << t.name;
    EXPECT_EQ(int(r.maps[i].type), int(t.type)) << t.name;
    EXPECT_EQ(r.maps[i].pad, t.padded) << t.name;
  }
}

}  // namespace
}  // namespace kiln
