// TriangleSurface (bake/src/primary_rays.h), which AO's footprint points use, is surface_at with
// its smooth point, its triangle read once: bit for bit the same surface and lifted point, on
// the golden bunny's high (vertex normals) and on an object under a non-uniform transform
// (normals turned by the inverse transpose).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "../../bake/src/embree_scene.h"
#include "../../bake/src/primary_rays.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln::detail {
namespace {

void expect_same_as_surface_at(const Model& model) {
  const EmbreeScene scene(model, "test");
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int checked = 0;
  for (uint32_t o = 0; o < model.objects.size(); ++o)
    for (uint32_t t = 0, n = uint32_t(model.objects[o].triangles.size()); t < n; t += std::max(1u, n / 64)) {
      const TriangleSurface tri(model, scene, o, t);
      for (int k = 0; k < 4; ++k) {
        float b1 = u(rng), b2 = u(rng);
        if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
        Vec3 lifted_a, lifted_b;
        const Surface a = surface_at(model, scene, HitPoint{o, t, b1, b2}, lifted_a);
        const Surface b = tri.at(b1, b2, lifted_b);
        ASSERT_TRUE(a.p == b.p && a.n == b.n && a.ng == b.ng && lifted_a == lifted_b) << o << " " << t << " " << k;
        ++checked;
      }
    }
  EXPECT_GT(checked, 100);
}

TEST(TriangleSurface, IsSurfaceAtBitForBit) {
  expect_same_as_surface_at(load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj"));
}

TEST(TriangleSurface, IsSurfaceAtBitForBitUnderATransform) {
  Model m = test::uv_sphere(24, 48, 2.0);
  Object& o = m.objects[0];
  if (o.normals.empty()) {
    o.normals.index.assign(o.triangles.size() * 3, 0);
    for (size_t t = 0; t < o.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) {
        o.normals.index[3 * t + c] = uint32_t(o.normals.values.size());
        o.normals.values.push_back(normalize(o.positions[o.triangles[t][c]]));
      }
  }
  o.transform(0, 0) = 2.0, o.transform(1, 1) = 0.5, o.transform(0, 1) = 0.3, o.transform(2, 3) = 5.0;
  expect_same_as_surface_at(m);
}

}  // namespace
}  // namespace kiln::detail
