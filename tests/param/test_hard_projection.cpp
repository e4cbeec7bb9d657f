// Hard cases for the analytic projections (issue 7, "Projections"): a mesh whose projection
// centre lies on its surface (a vertex exactly at the centre, where r = 0), and randomly rotated
// inputs projected about the rotated axis.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kiln/param/projection.h"
#include "test_support.h"

namespace kiln {
namespace {

// An n x n grid (n even) over [-1, 1]^2 in the plane z = 0, with a vertex exactly at the origin.
Model flat_grid(int n) {
  Object o;
  o.name = "grid";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) o.positions.push_back({-1 + 2.0 * i / n, -1 + 2.0 * j / n, 0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      o.triangles.push_back({a, b, c});
      o.triangles.push_back({a, c, d});
    }
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

void expect_finite_uvs(const Model& m) {
  for (const Object& o : m.objects) {
    ASSERT_TRUE(o.has_uvs(0));
    for (size_t t = 0; t < o.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) ASSERT_TRUE(isfinite(o.uvs[0].at(t, c))) << "triangle " << t << " corner " << c;
  }
}

TEST(HardProjection, CenterOnTheSurfaceGivesFiniteUvs) {
  // The bounding-box centre is the grid's middle vertex: r = 0 there, so phi = asin(z / r) is
  // 0 / 0. It is on the axis, so it is a pole corner (mean s of the others); its t must be
  // finite and, as every other point of the plane z = 0 lies at phi = 0, t = 1/2.
  for (ProjectionKind kind : {ProjectionKind::Spherical, ProjectionKind::Cylindrical}) {
    Model m = flat_grid(8);
    ProjectionOptions opt;
    opt.kind = kind;
    ProjectionStats st = project(m, opt);
    expect_finite_uvs(m);
    const Object& o = m.objects[0];
    if (kind == ProjectionKind::Spherical) {
      EXPECT_EQ(st.pole_corners, 6u);  // the corners of the six triangles at the centre vertex
      for (size_t t = 0; t < o.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) ASSERT_DOUBLE_EQ(o.uvs[0].at(t, c).y, 0.5) << t << "," << c;
    }
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      double lo = INFINITY, hi = -INFINITY;
      for (int c = 0; c < 3; ++c) lo = std::min(lo, o.uvs[0].at(t, c).x), hi = std::max(hi, o.uvs[0].at(t, c).x);
      EXPECT_GE(lo, 0.0);
      EXPECT_LT(lo, 1.0);
      EXPECT_LE(hi - lo, 0.25) << "triangle " << t;
    }
  }
}

TEST(HardProjection, ExplicitCenterOnAVertexOfASphereGivesFiniteUvs) {
  // Centre at a vertex on the sphere's equator (not on a pole): that vertex has r = 0.
  Model m = test::uv_sphere(8, 12);
  ProjectionOptions opt;
  opt.center = m.objects[0].positions[1 + 3 * 12];  // ring 4 is the equator, phi = 0
  ASSERT_NEAR(opt.center->z, 0.0, 1e-15);
  project(m, opt);
  expect_finite_uvs(m);
}

// A rotation matrix from a random unit quaternion.
struct Rotation {
  double m[3][3];
  Vec3 operator()(Vec3 p) const {
    return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z, m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z,
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z};
  }
};
Rotation random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  double w = g(rng), x = g(rng), y = g(rng), z = g(rng), n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
           {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
           {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}}};
}

TEST(HardProjection, RandomRotationOfMeshAndAxisLeavesUvsUnchanged) {
  // Rotating the mesh and the axis together changes only the frame's e1 about the axis: t is
  // unchanged, and s changes by one constant (mod 1) with the same differences inside each
  // triangle. Checked for spherical and cylindrical, with a mesh centre off the origin.
  std::mt19937 rng(11);
  for (ProjectionKind kind : {ProjectionKind::Spherical, ProjectionKind::Cylindrical})
    for (int trial = 0; trial < 5; ++trial) {
      Model a = test::uv_sphere(12, 20);
      for (Vec3& p : a.objects[0].positions) p.x *= 1.3;  // not rotationally symmetric about x, y
      Model b = a;
      Rotation r = random_rotation(rng);
      const Vec3 shift{3, -1, 2};
      for (Vec3& p : b.objects[0].positions) p = r(p) + shift;
      ProjectionOptions oa, ob;
      oa.kind = ob.kind = kind;
      ob.axis = r(Vec3{0, 0, 1});
      ProjectionStats sa = project(a, oa), sb = project(b, ob);
      EXPECT_EQ(sa.pole_corners, sb.pole_corners);
      EXPECT_EQ(sa.axis_triangles, sb.axis_triangles);
      const Object &A = a.objects[0], &B = b.objects[0];
      double offset = NAN;
      for (size_t t = 0; t < A.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) {
          Vec2 ua = A.uvs[0].at(t, c), ub = B.uvs[0].at(t, c);
          ASSERT_TRUE(isfinite(ub));
          ASSERT_NEAR(ua.y, ub.y, 1e-9) << "trial " << trial << " triangle " << t;
          double ds_a = ua.x - A.uvs[0].at(t, 0).x, ds_b = ub.x - B.uvs[0].at(t, 0).x;
          ASSERT_NEAR(ds_a, ds_b, 1e-9) << "trial " << trial << " triangle " << t << " corner " << c;
          if (std::isnan(offset)) offset = ub.x - ua.x;
          double d = ub.x - ua.x - offset;
          ASSERT_NEAR(d - std::round(d), 0.0, 1e-9) << "trial " << trial << " triangle " << t;
        }
    }
}

}  // namespace
}  // namespace kiln
