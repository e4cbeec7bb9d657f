// Needles and slivers (issue 7, "Triangles"): triangles of aspect ratio 1e6 are not degenerate,
// so they must get exact normals and tangents and must not be counted as zero-area.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "kiln/mesh/validate.h"
#include "test_support.h"

namespace kiln {
namespace {

double z_of(double x, double y) { return 0.05 + 0.2 * x + 0.1 * y; }

// The plane z_of in slivers (test::sliver_plane).
Object sliver_plane(int n, double delta) { return test::sliver_plane(n, delta, z_of); }

double angle_deg(Vec3 a, Vec3 b) {
  return std::acos(std::fmin(1.0, dot(normalize(a), normalize(b)))) * 180.0 / M_PI;
}

// The aspect ratio (longest edge^2 / (2 area), ~ length / width) of triangle t.
double aspect(const Object& o, size_t t) {
  Vec3 p[3] = {o.corner_position(t, 0), o.corner_position(t, 1), o.corner_position(t, 2)};
  double longest = 0;
  for (int e = 0; e < 3; ++e) longest = std::max(longest, length(p[(e + 1) % 3] - p[e]));
  return longest * longest / length(cross(p[1] - p[0], p[2] - p[0]));
}

TEST(HardNeedles, SliversOfAspectAMillionAreNotZeroArea) {
  Object o = sliver_plane(8, 1e-6);
  EXPECT_GT(aspect(o, 2), 0.4e6);  // triangle 2 is the first sliver
  EXPECT_LT(aspect(o, 2), 2e6);
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.zero_area_triangles, 0u);
  EXPECT_EQ(p.zero_area_uv_triangles, 0u);
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  EXPECT_EQ(p.boundary_edges, 4u * 8);
}

TEST(HardNeedles, SliverMeshGetsThePlaneNormalAndTangentEverywhere) {
  for (double delta : {1e-3, 1e-6, 1e-9}) {
    Object o = sliver_plane(8, delta);
    compute_vertex_normals(o);
    compute_tangents(o);
    const Vec3 n = normalize(Vec3{-0.2, -0.1, 1});
    // dP/du = (1, 0, 0.2), made orthogonal to n.
    Vec3 dpdu{1, 0, 0.2};
    const Vec3 t = normalize(dpdu - n * dot(dpdu, n));
    // Double rounding of a sliver's corners (1e-16 relative) tilts its face normal by up to
    // ~1e-16 x aspect radians, and the sliver dominates the normal at m (its corner angle there
    // is ~180 degrees): 4.5e-6 degrees measured at aspect 1e9.
    const double tol_deg = 1e-6 + 1e-13 / delta;
    for (size_t tri = 0; tri < o.triangles.size(); ++tri)
      for (int c = 0; c < 3; ++c) {
        Vec3 vn = o.normals.at(tri, c);
        Vec4 vt = o.tangents.at(tri, c);
        ASSERT_TRUE(isfinite(vn) && std::isfinite(vt.x) && std::isfinite(vt.y) && std::isfinite(vt.z)) << delta;
        ASSERT_NEAR(length(vn), 1.0, 1e-12);
        ASSERT_LT(angle_deg(vn, n), tol_deg) << "delta " << delta << " triangle " << tri;
        ASSERT_LT(angle_deg(vt.xyz(), t), 1e-3) << "delta " << delta << " triangle " << tri << " corner " << c;
        ASSERT_EQ(vt.w, 1.0);
      }
  }
}

TEST(HardNeedles, IsolatedNeedleGetsItsOwnExactNormal) {
  // One needle 1 long and 1e-6 wide, tilted about the x axis: its normal is exact, not +z.
  Object o;
  const double w = 1e-6, s = std::sin(0.3), c = std::cos(0.3);
  o.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, w * c, w * s}};
  o.triangles = {{0, 1, 2}};
  compute_vertex_normals(o);
  for (int k = 0; k < 3; ++k) EXPECT_LT(angle_deg(o.normals.at(0, k), {0, -s, c}), 1e-6);
  EXPECT_EQ(inspect(o).zero_area_triangles, 0u);
}

}  // namespace
}  // namespace kiln
