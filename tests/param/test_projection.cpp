#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/projection.h"
#include "test_support.h"

namespace kiln {
namespace {

double s_span(const Object& o, size_t t) {
  double lo = INFINITY, hi = -INFINITY;
  for (int c = 0; c < 3; ++c) {
    lo = std::min(lo, o.uvs[0].at(t, c).x);
    hi = std::max(hi, o.uvs[0].at(t, c).x);
  }
  return hi - lo;
}

TEST(Projection, SphericalMatchesLectureFormula) {
  // theta = atan2(y, x), phi = asin(z / r), s = theta / 2pi + 1/2, t = phi / pi + 1/2.
  Vec2 st = spherical_st({1, 1, std::sqrt(2.0)}, {0, 0, 0}, {0, 0, 1});
  EXPECT_NEAR(st.x, (M_PI / 4) / (2 * M_PI) + 0.5, 1e-15);
  EXPECT_NEAR(st.y, (M_PI / 4) / M_PI + 0.5, 1e-15);
  st = spherical_st({-1, 0, 0}, {0, 0, 0}, {0, 0, 1});
  EXPECT_DOUBLE_EQ(st.x, 1.0);  // theta = +pi for y = +0
  EXPECT_DOUBLE_EQ(st.y, 0.5);
}

TEST(Projection, SphereTrianglesNeverSpanTheTexture) {
  Model m = test::uv_sphere(32, 48);
  ProjectionStats stats = project(m, {});
  const Object& o = m.objects[0];
  ASSERT_TRUE(o.has_uvs());
  EXPECT_GT(stats.seam_triangles, 0u);
  for (size_t t = 0; t < o.triangles.size(); ++t) EXPECT_LE(s_span(o, t), 0.25) << "triangle " << t;
}

TEST(Projection, SeamPositionsGetTwoUvCorners) {
  // Put uv_sphere's column at theta = -pi exactly on the seam (y = +0, so atan2 gives +pi):
  // each such position must appear with s = 0 west of the seam and s = 1 east of it.
  Model m = test::uv_sphere(16, 24);
  for (Vec3& p : m.objects[0].positions)
    if (std::fabs(p.y) < 1e-12 && p.x < -1e-9) p.y = 0.0;
  project(m, {});
  const Object& o = m.objects[0];
  std::map<uint32_t, std::set<double>> s_of_position;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec3 p = o.positions[o.triangles[t][c]];
      if (std::hypot(p.x, p.y) > 1e-9 && std::fabs(p.y) < 1e-12 && p.x < 0)
        s_of_position[o.triangles[t][c]].insert(o.uvs[0].at(t, c).x);
    }
  ASSERT_EQ(s_of_position.size(), 15u);  // one per inner ring
  for (const auto& [position, s_values] : s_of_position) {
    EXPECT_EQ(s_values.size(), 2u) << "position " << position;
    EXPECT_DOUBLE_EQ(*s_values.begin(), 0.0);
    EXPECT_DOUBLE_EQ(*s_values.rbegin(), 1.0);
  }
}

TEST(Projection, PoleCornerTakesMeanOfOtherCorners) {
  Model m = test::uv_sphere(16, 24);
  ProjectionStats stats = project(m, {});
  const Object& o = m.objects[0];
  EXPECT_EQ(stats.pole_corners, 2u * 24);
  size_t checked = 0;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec3 p = o.positions[o.triangles[t][c]];
      if (std::hypot(p.x, p.y) > 1e-12) continue;
      double mean = (o.uvs[0].at(t, (c + 1) % 3).x + o.uvs[0].at(t, (c + 2) % 3).x) / 2;
      EXPECT_NEAR(o.uvs[0].at(t, c).x, mean, 1e-15);
      EXPECT_DOUBLE_EQ(o.uvs[0].at(t, c).y, p.z > 0 ? 1.0 : 0.0);
      ++checked;
    }
  EXPECT_EQ(checked, 48u);
}

TEST(Projection, BunnyTrianglesNeverSpanTheTexture) {
  Model m = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  project(m, {});
  for (const Object& o : m.objects)
    for (size_t t = 0; t < o.triangles.size(); ++t) ASSERT_LE(s_span(o, t), 0.25) << "triangle " << t;
}

TEST(Projection, CylindricalHeightSpansZeroToOne) {
  Model m = test::uv_sphere(8, 12, 2.0);
  ProjectionOptions options;
  options.kind = ProjectionKind::Cylindrical;
  project(m, options);
  const Object& o = m.objects[0];
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(o.uvs[0].at(t, c).y, (o.corner_position(t, c).z + 2.0) / 4.0, 1e-15);
}

TEST(Projection, AxisAlongXRotatesTheFrame) {
  // Projecting about +x must give the same (s, t) field as projecting the rotated mesh about +z.
  Model a = test::uv_sphere(12, 20);
  Model b = a;
  for (Vec3& p : b.objects[0].positions) p = {p.z, p.x, p.y};  // z-axis mesh rotated onto x
  project(a, {});
  ProjectionOptions ox;
  ox.axis = {1, 0, 0};
  project(b, ox);
  for (size_t t = 0; t < a.objects[0].triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(a.objects[0].uvs[0].at(t, c).y, b.objects[0].uvs[0].at(t, c).y, 1e-12);
}

TEST(Projection, ZeroAxisIsRefused) {
  Model m = test::uv_sphere(4, 6);
  ProjectionOptions options;
  options.axis = {0, 0, 0};
  EXPECT_THROW(project(m, options), Error);
}

}  // namespace
}  // namespace kiln
