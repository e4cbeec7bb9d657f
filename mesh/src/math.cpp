#include "kiln/mesh/math.h"

#include <cmath>

#include "kiln/mesh/trs.h"

namespace kiln {

Mat4 operator*(const Mat4& a, const Mat4& b) {
  Mat4 r;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a(row, k) * b(k, col);
      r(row, col) = s;
    }
  return r;
}

Vec3 transform_point(const Mat4& t, Vec3 p) {
  return {t(0, 0) * p.x + t(0, 1) * p.y + t(0, 2) * p.z + t(0, 3),
          t(1, 0) * p.x + t(1, 1) * p.y + t(1, 2) * p.z + t(1, 3),
          t(2, 0) * p.x + t(2, 1) * p.y + t(2, 2) * p.z + t(2, 3)};
}

Vec3 transform_vector(const Mat4& t, Vec3 v) {
  return {t(0, 0) * v.x + t(0, 1) * v.y + t(0, 2) * v.z,
          t(1, 0) * v.x + t(1, 1) * v.y + t(1, 2) * v.z,
          t(2, 0) * v.x + t(2, 1) * v.y + t(2, 2) * v.z};
}

Vec3 transform_normal(const Mat4& t, Vec3 n) {
  // Inverse transpose of the 3x3 part, up to the determinant's scale: its cofactor matrix.
  Vec3 c0{t(0, 0), t(1, 0), t(2, 0)}, c1{t(0, 1), t(1, 1), t(2, 1)}, c2{t(0, 2), t(1, 2), t(2, 2)};
  Vec3 r0 = cross(c1, c2), r1 = cross(c2, c0), r2 = cross(c0, c1);
  double det = dot(c0, r0);
  Vec3 out = r0 * n.x + r1 * n.y + r2 * n.z;
  return det < 0 ? -out : out;
}

bool trs_matrix(const double t[3], const double r[4], const double s[3], Mat4& m) {
  const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  if (!(len > 0)) return false;
  const double x = r[0] / len, y = r[1] / len, z = r[2] / len, w = r[3] / len;
  const double R[3][3] = {
      {1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
      {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
      {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)},
  };
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m(row, col) = R[row][col] * s[col];
    m(row, 3) = t[row];
  }
  return true;
}

}  // namespace kiln
