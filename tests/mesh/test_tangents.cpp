// MikkTSpace tangents: analytic planar cases (expected values worked out from the definition:
// T = normalize(dP/du projected orthogonal to N), w = sign of the UV area, B = w * cross(N, T)
// points along dP/dv), grouping and seams, degenerate input, and Blender's tangents of the bunny.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/tangents.h"
#include "test_support.h"

namespace kiln {
namespace {

// One object from explicit triangles; every corner gets its own position, normal and UV value
// (so vertex identity comes only from equal values, as MikkTSpace requires).
struct Builder {
  Object o;
  Builder() { o.uvs.resize(1); }
  void triangle(std::array<Vec3, 3> p, std::array<Vec2, 3> uv, Vec3 n = {0, 0, 1}) {
    std::array<uint32_t, 3> t{};
    for (int c = 0; c < 3; ++c) {
      t[c] = uint32_t(o.positions.size());
      o.positions.push_back(p[c]);
      o.normals.index.push_back(uint32_t(o.normals.values.size()));
      o.normals.values.push_back(n);
      o.uvs[0].index.push_back(uint32_t(o.uvs[0].values.size()));
      o.uvs[0].values.push_back(uv[c]);
    }
    o.triangles.push_back(t);
  }
};

void expect_near(Vec3 a, Vec3 b, double tol, const std::string& what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

// Every corner: finite, unit, orthogonal to its normal, w = +-1.
void expect_valid_frames(const Object& o) {
  ASSERT_EQ(o.tangents.index.size(), 3 * o.triangle_count());
  for (size_t t = 0; t < o.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec4 tg = o.tangents.at(t, c);
      ASSERT_TRUE(isfinite(tg)) << "triangle " << t << " corner " << c;
      EXPECT_NEAR(length(tg.xyz()), 1.0, 1e-12) << "triangle " << t << " corner " << c;
      EXPECT_NEAR(dot(tg.xyz(), normalize(o.normals.at(t, c))), 0.0, 1e-12) << "triangle " << t << " corner " << c;
      EXPECT_TRUE(tg.w == 1.0 || tg.w == -1.0) << "triangle " << t << " corner " << c;
    }
}

// A jittered, randomly triangulated unit square in z = 0 with UV = f(x, y).
template <class F>
Object square_with_uv(F uv_of) {
  Object o = test::unit_square(6, 11).objects[0];
  for (Vec2& uv : o.uvs[0].values) uv = uv_of(uv);
  return o;
}

TEST(Tangents, PlanarGridWithUvEqualXyHasTangentXAndPositiveSign) {
  Object o = square_with_uv([](Vec2 p) { return p; });
  compute_tangents(o);
  expect_valid_frames(o);
  for (size_t t = 0; t < o.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      expect_near(o.tangents.at(t, c).xyz(), {1, 0, 0}, 1e-12, "tangent");
      EXPECT_EQ(o.tangents.at(t, c).w, 1.0);
    }
}

TEST(Tangents, MirroredUFlipsTangentAndSignKeepingBitangentAlongV) {
  // u = -x: dP/du = -x, the UV map reverses orientation so w = -1, and then
  // B = w * cross(N, T) = -cross(z, -x) = +y = dP/dv.
  Object o = square_with_uv([](Vec2 p) { return Vec2{-p.x, p.y}; });
  compute_tangents(o);
  expect_valid_frames(o);
  for (size_t t = 0; t < o.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec4 tg = o.tangents.at(t, c);
      expect_near(tg.xyz(), {-1, 0, 0}, 1e-12, "tangent");
      EXPECT_EQ(tg.w, -1.0);
      expect_near(cross(Vec3{0, 0, 1}, tg.xyz()) * tg.w, {0, 1, 0}, 1e-12, "bitangent");
    }
}

TEST(Tangents, AffineUvMapGivesNormalizedDpDuAndUvAreaSign) {
  // uv = A (x, y) + b. dP/du is the first column of A^-1 (in the xy plane), w = sign(det A), and
  // the bitangent w * cross(N, T) has a positive component along dP/dv (second column of A^-1).
  const double maps[][4] = {{2, 0.5, -0.3, 1.5}, {0, 1, 1, 0}, {-0.7, 0.2, 0.4, 3}, {1, -2, 0.5, 0.25}};
  for (const auto& a : maps) {
    Object o = square_with_uv([&](Vec2 p) { return Vec2{a[0] * p.x + a[1] * p.y + 0.3, a[2] * p.x + a[3] * p.y - 2}; });
    double det = a[0] * a[3] - a[1] * a[2];
    Vec3 dpdu = normalize(Vec3{a[3], -a[2], 0} / det), dpdv = Vec3{-a[1], a[0], 0} / det;
    compute_tangents(o);
    expect_valid_frames(o);
    for (size_t t = 0; t < o.triangle_count(); ++t)
      for (int c = 0; c < 3; ++c) {
        Vec4 tg = o.tangents.at(t, c);
        expect_near(tg.xyz(), dpdu, 1e-12, "tangent");
        EXPECT_EQ(tg.w, det > 0 ? 1.0 : -1.0);
        EXPECT_GT(dot(cross(Vec3{0, 0, 1}, tg.xyz()) * tg.w, dpdv), 0.0);
      }
  }
}

TEST(Tangents, TangentIsProjectedOrthogonalToTheVertexNormal) {
  // Flat triangle with UV = (x, y) but tilted corner normals: T = normalize(x - N (N . x)).
  const Vec3 n = normalize(Vec3{1, 0, 1});
  Builder b;
  b.triangle({{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{0, 0}, {1, 0}, {0, 1}}}, n);
  compute_tangents(b.o);
  expect_valid_frames(b.o);
  for (int c = 0; c < 3; ++c) {
    expect_near(b.o.tangents.at(0, c).xyz(), normalize(Vec3{1, 0, -1}), 1e-12, "tangent");
    EXPECT_EQ(b.o.tangents.at(0, c).w, 1.0);
  }
}

// Two triangles sharing the edge (0,0)-(1,1): A (angle 45 degrees at the origin) has UV = (x, y),
// tangent +x; B (angle 90 degrees at the origin, area 6 times A's) has a UV map continuous along
// the shared edge with tangent normalize(3, -1, 0). `offset` moves B's UV island.
Object hinge(Vec2 offset) {
  Builder b;
  b.triangle({{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}, {{{0, 0}, {1, 0}, {1, 1}}});
  b.triangle({{{0, 0, 0}, {1, 1, 0}, {-3, 3, 0}}}, {{Vec2{0, 0} + offset, Vec2{1, 1} + offset, Vec2{-3, 1.5} + offset}});
  return b.o;
}

double angle_between(Vec3 a, Vec3 b) { return std::acos(dot(normalize(a), normalize(b))); }

TEST(Tangents, SharedVertexAveragesProjectedFaceTangentsByCornerAngle) {
  Object o = hinge({0, 0});
  compute_tangents(o);
  expect_valid_frames(o);
  const Vec3 ta{1, 0, 0}, tb = normalize(Vec3{3, -1, 0});
  // Origin: angles 45 and 90 degrees (area weighting would be 1:6, uniform 1:1).
  Vec3 at_origin = normalize(ta * (std::numbers::pi / 4) + tb * (std::numbers::pi / 2));
  // (1, 1): the angles of A and B there.
  double wa = angle_between(Vec3{0, -1, 0}, Vec3{-1, -1, 0}), wb = angle_between(Vec3{-1, -1, 0}, Vec3{-4, 2, 0});
  Vec3 at_11 = normalize(ta * wa + tb * wb);
  expect_near(o.tangents.at(0, 0).xyz(), at_origin, 1e-12, "A at origin");
  expect_near(o.tangents.at(1, 0).xyz(), at_origin, 1e-12, "B at origin");
  expect_near(o.tangents.at(0, 2).xyz(), at_11, 1e-12, "A at (1,1)");
  expect_near(o.tangents.at(1, 1).xyz(), at_11, 1e-12, "B at (1,1)");
  expect_near(o.tangents.at(0, 1).xyz(), ta, 1e-12, "A alone");
  expect_near(o.tangents.at(1, 2).xyz(), tb, 1e-12, "B alone");
  // Corners of one vertex share one stored value.
  EXPECT_EQ(o.tangents.index[0], o.tangents.index[3]);
  EXPECT_EQ(o.tangents.index[2], o.tangents.index[4]);
}

TEST(Tangents, UvSeamKeepsSeparateTangentsAtSamePosition) {
  Object o = hinge({5, 0});  // same positions and normals, B's UVs elsewhere: a seam along the edge
  compute_tangents(o);
  expect_valid_frames(o);
  const Vec3 ta{1, 0, 0}, tb = normalize(Vec3{3, -1, 0});
  for (int c = 0; c < 3; ++c) {
    expect_near(o.tangents.at(0, c).xyz(), ta, 1e-12, "A");
    expect_near(o.tangents.at(1, c).xyz(), tb, 1e-12, "B");
  }
  EXPECT_NE(o.tangents.index[0], o.tangents.index[3]);
  EXPECT_NE(o.tangents.index[2], o.tangents.index[4]);
}

TEST(Tangents, VerticesAreIdentifiedByValueNotByIndex) {
  // The same hinge with shared position/normal/UV indices must give the same tangents as with one
  // value per corner; and two coincident but separately indexed copies still average.
  Object split = hinge({0, 0});
  Object shared = split;
  shared.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-3, 3, 0}};
  shared.triangles = {{0, 1, 2}, {0, 2, 3}};
  shared.normals.values = {{0, 0, 1}};
  shared.normals.index.assign(6, 0);
  shared.uvs[0].values = {{0, 0}, {1, 0}, {1, 1}, {-3, 1.5}};
  shared.uvs[0].index = {0, 1, 2, 0, 2, 3};
  compute_tangents(split);
  compute_tangents(shared);
  for (size_t t = 0; t < 2; ++t)
    for (int c = 0; c < 3; ++c) {
      expect_near(split.tangents.at(t, c).xyz(), shared.tangents.at(t, c).xyz(), 1e-15, "tangent");
      EXPECT_EQ(split.tangents.at(t, c).w, shared.tangents.at(t, c).w);
    }
}

TEST(Tangents, OppositeUvOrientationsAreNeverAveraged) {
  // Two triangles sharing the edge x = 0 with UV = (|x|, y): continuous across the edge (same
  // welded vertices) but mirrored. Their corner angles differ (90 and 63 degrees at the origin),
  // so averaging would not cancel but give the larger side's tangent to both.
  Builder b;
  b.triangle({{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{0, 0}, {1, 0}, {0, 1}}});
  b.triangle({{{0, 0, 0}, {0, 1, 0}, {-1, 0.5, 0}}}, {{{0, 0}, {0, 1}, {1, 0.5}}});
  compute_tangents(b.o);
  expect_valid_frames(b.o);
  for (int c = 0; c < 3; ++c) {
    expect_near(b.o.tangents.at(0, c).xyz(), {1, 0, 0}, 1e-12, "right");
    EXPECT_EQ(b.o.tangents.at(0, c).w, 1.0);
    expect_near(b.o.tangents.at(1, c).xyz(), {-1, 0, 0}, 1e-12, "left (mirrored)");
    EXPECT_EQ(b.o.tangents.at(1, c).w, -1.0);
  }
}

TEST(Tangents, ZeroUvAreaTriangleTakesItsNeighboursTangent) {
  // B's UVs are collinear (zero UV area); its corners get A's tangent and sign.
  Builder b;
  b.triangle({{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}}, {{{0, 0}, {1, 0}, {1, 1}}});
  b.triangle({{{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}}, {{{0, 0}, {1, 1}, {0.5, 0.5}}});
  compute_tangents(b.o);
  expect_valid_frames(b.o);
  for (size_t t = 0; t < 2; ++t)
    for (int c = 0; c < 3; ++c) {
      expect_near(b.o.tangents.at(t, c).xyz(), {1, 0, 0}, 1e-12, "tangent");
      EXPECT_EQ(b.o.tangents.at(t, c).w, 1.0);
    }
}

TEST(Tangents, IsolatedDegenerateTrianglesGetFiniteOrthogonalUnitTangents) {
  const Vec3 n = normalize(Vec3{1, 2, 3});
  Builder b;
  // Zero UV area (all UVs equal).
  b.triangle({{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{0.5, 0.5}, {0.5, 0.5}, {0.5, 0.5}}}, n);
  // Zero position area (all positions equal), distinct UVs.
  b.triangle({{{5, 5, 5}, {5, 5, 5}, {5, 5, 5}}}, {{{0, 0}, {1, 0}, {0, 1}}}, n);
  // Two identical corners (index-degenerate after welding).
  b.triangle({{{9, 0, 0}, {9, 0, 0}, {9, 1, 0}}}, {{{0, 0}, {0, 0}, {0, 1}}}, n);
  // Face tangent parallel to the normal: its projection vanishes.
  b.triangle({{{0, 0, 20}, {0, 0, 21}, {1, 0, 20}}}, {{{0, 0}, {1, 0}, {0, 1}}}, {0, 0, 1});
  compute_tangents(b.o);
  expect_valid_frames(b.o);
}

TEST(Tangents, HugeTranslationDoesNotChangeTangents) {
  Object near = hinge({0, 0}), far = near;
  for (Vec3& p : far.positions) p += Vec3{1e6, -1e6, 1e6};
  compute_tangents(near);
  compute_tangents(far);
  for (size_t t = 0; t < 2; ++t)
    for (int c = 0; c < 3; ++c)
      expect_near(far.tangents.at(t, c).xyz(), near.tangents.at(t, c).xyz(), 1e-9, "tangent");
}

TEST(Tangents, MissingNormalsOrUvSetThrow) {
  Object o = test::unit_square(2, 1).objects[0];
  EXPECT_THROW(compute_tangents(o, 1), Error);
  EXPECT_THROW(compute_tangents(o, -1), Error);
  Object no_normals = o;
  no_normals.normals = {};
  EXPECT_THROW(compute_tangents(no_normals), Error);
  Object bad_index = o;
  bad_index.uvs[0].index[4] = 1000;
  EXPECT_THROW(compute_tangents(bad_index), Error);
  Object nan_uv = o;
  nan_uv.uvs[0].values[0].x = NAN;
  EXPECT_THROW(compute_tangents(nan_uv), Error);
}

// Blender 3.4's MikkTSpace tangents stored in the glb (computed from the same normals and UVs).
TEST(Tangents, MatchBlenderTangentsOfBunny) {
  Model m = load_mesh(test::data_dir() / "golden" / "bunny_low.glb");
  ASSERT_EQ(m.objects.size(), 1u);
  Object& o = m.objects[0];
  ASSERT_FALSE(o.tangents.empty());
  const CornerAttribute<Vec4> stored = o.tangents;
  o.tangents = {};
  compute_tangents(o);
  expect_valid_frames(o);

  const size_t corners = 3 * o.triangle_count();
  size_t sign_equal = 0, unset = 0;
  std::vector<double> degrees;
  for (size_t t = 0; t < o.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec4 ours = o.tangents.at(t, c), theirs = stored.at(t, c);
      if (ours.w == theirs.w) ++sign_equal;
      // Blender leaves a zero tangent where a vertex's only corner angle rounds to 0 in float.
      if (length(theirs.xyz()) < 0.5) {
        ++unset;
        continue;
      }
      double cosine = std::clamp(dot(ours.xyz(), normalize(theirs.xyz())), -1.0, 1.0);
      degrees.push_back(std::acos(cosine) * 180 / std::numbers::pi);
    }
  ASSERT_FALSE(degrees.empty());
  std::sort(degrees.begin(), degrees.end());
  double mean = 0;
  for (double d : degrees) mean += d;
  mean /= double(degrees.size());
  double p99 = degrees[degrees.size() * 99 / 100];
  // Measured: 5997 corners, all signs equal, 1 unset in Blender, mean 0.00005, p99 0.0004,
  // max 0.0013 degrees (float vs double arithmetic).
  EXPECT_GE(double(sign_equal), 0.999 * double(corners));
  EXPECT_LE(unset, corners / 1000);
  EXPECT_LT(mean, 0.05);
  EXPECT_LT(p99, 0.5);
  EXPECT_LT(degrees.back(), 0.01);
}

}  // namespace
}  // namespace kiln
