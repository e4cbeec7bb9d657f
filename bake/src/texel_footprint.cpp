// A texel's footprint on the surface (texel_footprint.h).
#include "texel_footprint.h"

#include <algorithm>
#include <cmath>

#include "sampling.h"

namespace kiln::detail {

namespace {

// x reflected into [0, m] (mirror repeat, period 2m).
double mirror(double x, double m) {
  if (!(m > 0) || !std::isfinite(x)) return std::clamp(std::isfinite(x) ? x : 0.0, 0.0, std::max(m, 0.0));
  double t = x / m;
  const double f = std::floor(t);
  t -= f;
  return (std::fmod(f, 2.0) != 0 ? 1 - t : t) * m;  // fmod: exact for any whole f, however large
}

// dp carried along ray direction d onto the plane with unit normal n. A ray nearly in the plane
// stretches dp without bound; the factor is capped, the mirror repeat then spreads the points
// over the whole triangle.
Vec3 transfer(Vec3 dp, Vec3 d, Vec3 n) {
  const double dn = dot(d, n);
  const double k = std::abs(dn) > 1e-4 ? 1 / dn : (dn < 0 ? -1e4 : 1e4);
  return dp - d * (dot(dp, n) * k);
}

}  // namespace

bool texel_steps(const Object& o, int uv_set, uint32_t t, int width, int height, Vec3& dx, Vec3& dy) {
  if (!o.has_uvs(uv_set) || t >= o.triangles.size()) return false;
  const CornerAttribute<Vec2>& uv = o.uvs[uv_set];
  Vec3 p[3];
  for (int k = 0; k < 3; ++k) {
    p[k] = o.corner_position(t, k);
    if (!o.transform.is_identity()) p[k] = transform_point(o.transform, p[k]);
  }
  const Vec2 d1 = uv.at(t, 1) - uv.at(t, 0), d2 = uv.at(t, 2) - uv.at(t, 0);
  const double det = cross(d1, d2);
  if (!(std::abs(det) > 1e-300)) return false;
  const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
  // P(uv) = p0 + [e1 e2] M^-1 (uv - uv0), M = [d1 d2].
  const Vec3 dp_du = (e1 * d2.y - e2 * d1.y) * (1 / det), dp_dv = (e2 * d1.x - e1 * d2.x) * (1 / det);
  dx = dp_du * (1.0 / width), dy = dp_dv * (1.0 / height);
  return std::isfinite(length(dx)) && std::isfinite(length(dy));
}

bool footprint_barycentrics(const std::array<Vec3, 3>& v, double b1, double b2, Vec3 dx, Vec3 dy, const Vec3* ray,
                            double width, int grid, GridOrder order, std::vector<std::array<float, 2>>& out,
                            uint32_t lo, uint32_t hi) {
  const Vec3 e1 = v[1] - v[0], e2 = v[2] - v[0];
  const double a = dot(e1, e1), b = dot(e1, e2), c = dot(e2, e2), det = a * c - b * b;
  if (!(det > 1e-12 * a * c) || !std::isfinite(det)) return false;
  if (ray) {
    const Vec3 ng = normalize(cross(e1, e2));
    dx = transfer(dx, *ray, ng), dy = transfer(dy, *ray, ng);
  }
  const double b0 = 1 - b1 - b2;
  hi = std::min(hi, uint32_t(grid * grid));
  out.resize(hi);
  int bits = 0;
  while ((1 << bits) < grid) ++bits;
  for (uint32_t k = lo; k < hi; ++k) {
    int i = int(k) % grid, j = int(k) / grid;
    if (order == GridOrder::Prefixes) {  // cell k at the bit-reversed Morton code of k
      const uint32_t code = bits ? reverse_bits(k) >> (32 - 2 * bits) : 0;
      i = j = 0;
      for (int bit = 0; bit < bits; ++bit)
        i |= int((code >> (2 * bit)) & 1U) << bit, j |= int((code >> (2 * bit + 1)) & 1U) << bit;
    }
    const Vec3 d = dx * (((i + 0.5) / grid - 0.5) * width) + dy * (((j + 0.5) / grid - 0.5) * width);
    const double r1 = dot(e1, d), r2 = dot(e2, d);
    const double d1 = (c * r1 - b * r2) / det, d2 = (a * r2 - b * r1) / det;
    // Folded in Cycles' order: corner 0's weight into [0, 1], then corner 1's into what is left.
    const double w0 = mirror(b0 - d1 - d2, 1.0), w1 = mirror(b1 + d1, 1.0 - w0);
    out[k] = {float(w1), float(std::max(0.0, 1.0 - w0 - w1))};
  }
  return true;
}

int footprint_grid(int max_rays) {
  int grid = 2;
  while (grid < 8 && grid * grid * 8 < max_rays) grid *= 2;
  return grid;
}

}  // namespace kiln::detail
