// Light below the flat triangle's plane on a coarse smooth receiver (LightBakeSettings: the
// receiver point with vertex normals, Hanika 2021): where the shading normal faces a light that
// the flat face turns away from, the texel takes the light as Cycles does, E = I (n.L), instead
// of black. Unshadowed, the value is exact; with shadow rays (another caster in the scene) the
// rays leave from the point lifted to the smooth surface and most of the band stays lit.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/lighting.h"
#include "kiln/param/projection.h"
#include "kiln/raster/rasterize.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

constexpr int kSize = 128;

Model coarse_sphere() {
  Model m = test::uv_sphere(6, 10);  // 6 rings: faces up to 30 degrees from the smooth normal
  ProjectionOptions p;
  p.kind = ProjectionKind::Spherical;
  p.axis = {0, 0, 1};
  project(m, p);
  return m;
}

struct Band {
  size_t texels = 0, lit = 0;
  double ratio_sum = 0, worst_exact = 0;
};

// Compares the bake with I (n.L) at every texel center of the sphere where n.L > 0.05: in the
// band where the flat face looks away (ng.L < 0), and elsewhere.
Band compare(const Model& sphere, const Image& e, Vec3 to_light, double intensity) {
  RasterOptions ro;
  ro.width = ro.height = kSize;
  GBuffer g = rasterize(sphere, ro);
  const Object& o = sphere.objects[0];
  Band band;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered() || s.object != 0) continue;
      const auto& t = o.triangles[s.triangle];
      const Vec3 n = normalize(o.normals.at(s.triangle, 0) * double(s.b0()) + o.normals.at(s.triangle, 1) * double(s.b1) +
                               o.normals.at(s.triangle, 2) * double(s.b2));
      const Vec3 ng = normalize(cross(o.positions[t[1]] - o.positions[t[0]], o.positions[t[2]] - o.positions[t[0]]));
      const double expect = intensity * dot(n, to_light);
      if (dot(n, to_light) < 0.05) continue;
      const double got = e.at(x, y)[0];
      if (dot(ng, to_light) < 0) {
        ++band.texels;
        band.ratio_sum += got / expect;
        band.lit += got > 0.5 * expect;
      } else {
        band.worst_exact = std::max(band.worst_exact, std::fabs(got / expect - 1));
      }
    }
  return band;
}

LightBakeSettings settings() {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance};
  s.width = s.height = kSize;
  s.bounces = 0;
  s.padding = 0;
  s.uv_set = 0;
  return s;
}

Light sun(Vec3 to_light) {
  Light l;
  l.type = LightType::Directional;
  l.intensity = 1000;
  l.direction = -to_light;
  return l;
}

TEST(LightTerminator, TheBandBehindTheFlatFacesTakesTheLightOfTheSmoothNormal) {
  const Vec3 to_light = normalize(Vec3{1, 0.3, 0.2});
  Model sphere = coarse_sphere();
  Scene scene = scene_from_model(sphere);
  scene.lights.push_back(sun(to_light));
  LightBakeResult r = bake_lighting(scene, settings());
  ASSERT_EQ(r.plan.sources[0].reach[0], Reach::Unshadowed);  // convex, alone: no shadow rays
  Band b = compare(sphere, test::map_named(r, "irradiance").image, to_light, 1000);
  ASSERT_GT(b.texels, 100u);
  EXPECT_NEAR(b.ratio_sum / double(b.texels), 1.0, 1e-5);  // exactly I (n.L): it was 0
  EXPECT_LT(b.worst_exact, 1e-5);
}

TEST(LightTerminator, ShadowRaysFromTheLiftedPointKeepTheBandLit) {
  const Vec3 to_light = normalize(Vec3{1, 0.3, 0.2});
  Model sphere = coarse_sphere();
  Model both = sphere;
  // A box toward the light but off every ray to it: another caster the plan cannot rule out, so
  // the sphere's light is traced with shadow rays.
  // 1.6 units off the sphere's light axis (its rays stay within 1 of it), inside the column of
  // its bounding box (1.73), which is what the plan looks at.
  const Vec3 side = normalize(cross(to_light, Vec3{0, 0, 1}));
  const Vec3 c = to_light * 8.0 + side * 1.6;
  Object box = test::polyhedron(test::box_faces(c - Vec3{0.1, 0.1, 0.1}, c + Vec3{0.1, 0.1, 0.1}), "box", 3);
  both.objects.push_back(box);
  Scene scene = scene_from_model(both);
  scene.lights.push_back(sun(to_light));
  LightBakeSettings s = settings();
  s.per_object = true;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.plan.sources[0].reach[0], Reach::Shadowed);
  Band b = compare(sphere, test::map_named(r, r.plan.images[0] + "_irradiance").image, to_light, 1000);
  ASSERT_GT(b.texels, 100u);
  // Measured: 204 of 204 band texels lit (mean 1.0000 of I n.L); from the flat triangle, 2.
  EXPECT_GT(double(b.lit) / double(b.texels), 0.8);
  EXPECT_LT(b.worst_exact, 1e-5);  // above the plane nothing changes: the triangle is open there
}

}  // namespace
}  // namespace kiln
