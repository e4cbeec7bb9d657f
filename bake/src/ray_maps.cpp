// Maps read off the high mesh at the primary rays' hit points: each texel is the mean over its
// samples that hit. The tangent-space decode follows what tests/data/golden/README.md measured
// of Blender 3.4 (n_t = [T B N]^-1 n with unnormalised interpolated T and N).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <type_traits>

#include "high_normal_map.h"
#include "kiln/mesh/memory.h"
#include "kiln/mesh/timer.h"
#include "ray_maps.h"

namespace kiln::detail {

namespace {

template <class T>
T lerp3(const T& a, const T& b, const T& c, double b0, double b1, double b2) {
  return a * b0 + b * b1 + c * b2;
}

// A ray map's figures from its rows' covered texels and misses.
void set_stats(RayMap& rm, const GBuffer& g, const PrimaryTrace& tr, const std::vector<size_t>& row_misses,
               const std::vector<size_t>& row_covered, const Stopwatch& timer) {
  size_t texels = 0;
  for (int y = 0; y < g.height; ++y) rm.stats.misses += row_misses[y], texels += row_covered[y];
  rm.stats.rays = tr.rays;
  rm.stats.samples_mean = texels ? double(tr.rays) / texels : 0;
  rm.stats.samples_max = tr.covered_samples ? g.samples_per_texel * (tr.rays > tr.covered_samples ? 2 : 1) : 0;
  rm.stats.seconds = tr.seconds + timer.seconds();
}

// value(sample index, its hit, out): a hit sample's value. finish(sum): post-processes a
// texel's mean (renormalise, encode). A texel whose covered samples all missed stays 0 and
// unfilled.
template <class Value, class Finish>
RayMap average_hits(const GBuffer& g, const PrimaryTrace& tr, int channels, const Value& value, const Finish& finish) {
  Stopwatch timer;
  RayMap rm;
  rm.map.image = Image(g.width, g.height, channels);
  assign_large(rm.filled, size_t(g.width) * g.height, uint8_t(0));
  std::vector<size_t> row_misses(g.height, 0), row_covered(g.height, 0);
  const int spp = g.samples_per_texel;
  tbb::parallel_for(0, g.height, [&](int y) {
    double sum[4], v[4] = {0, 0, 0, 0};
    const size_t row = size_t(y) * g.width * spp, row_end = row + size_t(g.width) * spp;
    size_t slot = tr.hits.slot_from(row);
    // Covered texels only: the bits skip the rest of the row 64 samples at a time.
    for (size_t i = tr.hits.next_covered(row, row_end); i < row_end;) {
      const int x = int((i - row) / spp);
      const size_t base = row + size_t(x) * spp;
      int n = 0;
      std::fill(sum, sum + channels, 0.0);
      for (int s = 0; s < spp; ++s) {
        if (!tr.hits.is_covered(base + s)) continue;
        const HitPoint& h = tr.hits.hit_at(slot++);
        if (!h.hit()) continue;
        value(base + s, h, v);
        for (int c = 0; c < channels; ++c) sum[c] += v[c];
        ++n;
      }
      i = tr.hits.next_covered(base + spp, row_end);
      ++row_covered[y];
      if (n == 0) {
        ++row_misses[y];
        continue;
      }
      for (int c = 0; c < channels; ++c) sum[c] /= n;
      rm.filled[size_t(y) * g.width + x] = 1;
      if constexpr (std::is_invocable_v<Finish, size_t, double*>)
        finish(size_t(y) * g.width + x, sum);
      else
        finish(sum);
      float* out = rm.map.image.at(x, y);
      for (int c = 0; c < channels; ++c) out[c] = float(sum[c]);
    }
  });
  set_stats(rm, g, tr, row_misses, row_covered, timer);
  return rm;
}

// v / |v| with one division; zero where v is zero or not finite.
Vec3 unit_or_zero(Vec3 v) {
  const double l = std::sqrt(dot(v, v));
  return l > 0 && std::isfinite(l) ? v * (1 / l) : Vec3{};
}

void encode_unit(double* v) {
  Vec3 n = unit_or_zero(Vec3{v[0], v[1], v[2]});
  if (n == Vec3{}) n = {0, 0, 1};  // opposite sample normals cancelled: keep a valid encoding
  v[0] = n.x * 0.5 + 0.5, v[1] = n.y * 0.5 + 0.5, v[2] = n.z * 0.5 + 0.5;
}

void put(double* out, Vec3 v) { out[0] = v.x, out[1] = v.y, out[2] = v.z; }

// The high's shading normal at a hit in the low object's space, as a direction of no particular
// length: both normal maps normalise what they derive from it (the tangent-space solve is
// linear in it), so the per-sample normalisations of shading_normal and world_to_object_normal
// (a square root and three divisions each) would be wasted. Falls back as shading_normal does.
// With `normal_map` (the high's own normal textures), hits on materials with one get the
// normal perturbed by it (high_normal_map.h).
class HighNormals {
 public:
  HighNormals(const Model& low, const Model& high, const EmbreeScene& scene, const HighNormalMap* normal_map)
      : low_(low), high_(high), scene_(scene), normal_map_(normal_map && !normal_map->empty() ? normal_map : nullptr) {
    for (const Object& o : high.objects) high_moved_.push_back(!o.transform.is_identity());
    for (const Object& o : low.objects) low_moved_.push_back(!o.transform.is_identity());
  }
  Vec3 in_low_object(uint32_t low_object, const HitPoint& h) const {
    const Object& o = high_.objects[h.object];
    Vec3 n;
    if (!o.normals.empty())
      n = lerp3(o.normals.at(h.triangle, 0), o.normals.at(h.triangle, 1), o.normals.at(h.triangle, 2), h.b0(),
                double(h.b1), double(h.b2));
    if (normal_map_ && normal_map_->applies(h.object)) {
      n = with_normal_map(o, h, n);
    } else {
      if (high_moved_[h.object]) n = transform_normal(o.transform, n);
      if (!nonzero(n)) n = shading_normal(high_, scene_, h);  // the geometric normal, or +z
    }
    if (low_moved_[low_object]) {
      const Mat4& m = low_.objects[low_object].transform;
      n = {m(0, 0) * n.x + m(1, 0) * n.y + m(2, 0) * n.z, m(0, 1) * n.x + m(1, 1) * n.y + m(2, 1) * n.z,
           m(0, 2) * n.x + m(1, 2) * n.y + m(2, 2) * n.z};  // M^T n, as world_to_object_normal
    }
    return n;
  }

 private:
  static bool nonzero(Vec3 n) {
    const double l2 = dot(n, n);
    return l2 > 0 && std::isfinite(l2);
  }
  // n (the interpolated vertex normal, object space) perturbed by the hit material's normal
  // texture, in world space. Without vertex normals the frame's N is the unit face normal.
  Vec3 with_normal_map(const Object& o, const HitPoint& h, Vec3 n) const {
    bool face = false;
    if (!nonzero(n)) {
      const Vec3 a = o.corner_position(h.triangle, 0);
      n = normalize(cross(o.corner_position(h.triangle, 1) - a, o.corner_position(h.triangle, 2) - a));
      if (n == Vec3{}) return shading_normal(high_, scene_, h);
      face = true;
    }
    const Vec3 p = normal_map_->perturb(h, n);
    if (!high_moved_[h.object]) return p;
    Vec3 w = transform_normal(o.transform, p);
    // The object-space face normal through a mirroring transform points against the world
    // face normal shading_normal falls back on: keep the side the unperturbed bake would give.
    if (face && dot(transform_normal(o.transform, n), shading_normal(high_, scene_, h)) < 0) w = -w;
    return w;
  }
  const Model &low_, &high_;
  const EmbreeScene& scene_;
  const HighNormalMap* normal_map_;
  std::vector<char> high_moved_, low_moved_;
};

// The tangent-space solve for a batch of one-sample texels, component by component so that the
// loop over lanes vectorizes (also compiled for AVX2, chosen at load time). The operations and
// their order are those of bake_tangent_normal's per-sample path followed by encode_unit, so
// the bytes are the same; lanes whose interpolated high normal is zero (`ok` false) are redone
// by that path. On the golden bunny's 2048² map the decode's loop took 0.05 s on both cores
// sample by sample.
struct TangentBatch {
  static constexpr int kSize = 16;
  double b0[kSize], b1[kSize], b2[kSize];      // the low sample's barycentrics
  double h0[kSize], h1[kSize], h2[kSize];      // the hit's
  double t[3][3][kSize], tw[3][kSize];         // the low corners' tangents [corner][axis], signs
  double n[3][3][kSize];                       // the low corners' normals
  double hn[3][3][kSize];                      // the high corners' normals
  double out[3][kSize];                        // 0.5 n_t + 0.5
  double ok[kSize];                            // 1 where solved (a double: one vector type)
};

// 1 or 0: conditions as doubles, so that the loop below has one vector type (bool conditions
// combined with && kept GCC 12 from vectorizing it).
inline double flag(bool c) { return c ? 1.0 : 0.0; }

__attribute__((target_clones("avx2", "default"))) void solve_tangent_batch(TangentBatch& tb, int count,
                                                                          bool y_down) {
  const double y_sign = y_down ? -1.0 : 1.0;
  for (int k = 0; k < count; ++k) {
    const double b0 = tb.b0[k], b1 = tb.b1[k], b2 = tb.b2[k], h0 = tb.h0[k], h1 = tb.h1[k], h2 = tb.h2[k];
    auto lerp = [&](const double (&c)[3][3][TangentBatch::kSize], int a, double w0, double w1, double w2) {
      return c[0][a][k] * w0 + c[1][a][k] * w1 + c[2][a][k] * w2;
    };
    const double nx = lerp(tb.hn, 0, h0, h1, h2), ny = lerp(tb.hn, 1, h0, h1, h2), nz = lerp(tb.hn, 2, h0, h1, h2);
    const double l2 = nx * nx + ny * ny + nz * nz;
    tb.ok[k] = flag(l2 > 0) * flag(l2 <= DBL_MAX);
    const double Tx = lerp(tb.t, 0, b0, b1, b2), Ty = lerp(tb.t, 1, b0, b1, b2), Tz = lerp(tb.t, 2, b0, b1, b2);
    const double Nx = lerp(tb.n, 0, b0, b1, b2), Ny = lerp(tb.n, 1, b0, b1, b2), Nz = lerp(tb.n, 2, b0, b1, b2);
    const double sign = (tb.tw[0][k] * b0 + tb.tw[1][k] * b1 + tb.tw[2][k] * b2) < 0 ? -1.0 : 1.0;
    const double Bx = (Ny * Tz - Nz * Ty) * sign, By = (Nz * Tx - Nx * Tz) * sign, Bz = (Nx * Ty - Ny * Tx) * sign;
    const double cx = By * Nz - Bz * Ny, cy = Bz * Nx - Bx * Nz, cz = Bx * Ny - By * Nx;  // B x N
    const double det = Tx * cx + Ty * cy + Tz * cz, abs_det = std::abs(det);
    const double flip = det < 0 ? -1.0 : 1.0;  // copysign(1, det); -0 fails the test below anyway
    const double ex = ny * Nz - nz * Ny, ey = nz * Nx - nx * Nz, ez = nx * Ny - ny * Nx;  // n x N
    const double fx = By * nz - Bz * ny, fy = Bz * nx - Bx * nz, fz = Bx * ny - By * nx;  // B x n
    double x = (nx * cx + ny * cy + nz * cz) * flip, y = (Tx * ex + Ty * ey + Tz * ez) * flip,
           z = (Tx * fx + Ty * fy + Tz * fz) * flip;
    const double zero = flag(x == 0) * flag(y == 0) * flag(z == 0);
    const double keep = flag(abs_det > 1e-12) * flag(abs_det <= DBL_MAX) * (1 - zero);
    x = keep != 0 ? x : 0, y = (keep != 0 ? y : 0) * y_sign, z = keep != 0 ? z : 1;
    // encode_unit
    const double l = std::sqrt(x * x + y * y + z * z), inv = 1 / l;
    const double unit = flag(l > 0) * flag(l <= DBL_MAX);
    double ux = unit != 0 ? x * inv : 0, uy = unit != 0 ? y * inv : 0, uz = unit != 0 ? z * inv : 1;
    const double none = flag(ux == 0) * flag(uy == 0) * flag(uz == 0);
    ux = none != 0 ? 0 : ux, uy = none != 0 ? 0 : uy, uz = none != 0 ? 1 : uz;
    tb.out[0][k] = ux * 0.5 + 0.5, tb.out[1][k] = uy * 0.5 + 0.5, tb.out[2][k] = uz * 0.5 + 0.5;
  }
}

// Whether bake_tangent_normal can take the batched path: one sample per texel, no normal
// textures, vertex normals on the high, and no object moved (the normal is then the
// interpolated vertex normal itself, in the low's object space).
bool batched_tangent_normals(const Model& low, const GBuffer& g, const Model& high, const HighNormalMap* normal_map) {
  if (g.samples_per_texel != 1 || (normal_map && !normal_map->empty())) return false;
  for (const Object& o : high.objects)
    if (o.normals.empty() || !o.transform.is_identity()) return false;
  for (const Object& o : low.objects)
    if (!o.transform.is_identity()) return false;
  return true;
}

// Fills lane k of the batch from low sample s and its hit h.
void gather_tangent_lane(TangentBatch& tb, int k, const Model& low, const Model& high, const TexelSample& s,
                         const HitPoint& h) {
  const Object& lo = low.objects[s.object];
  const double b1 = s.b1, b2 = s.b2;
  tb.b0[k] = 1 - b1 - b2, tb.b1[k] = b1, tb.b2[k] = b2;
  tb.h0[k] = h.b0(), tb.h1[k] = double(h.b1), tb.h2[k] = double(h.b2);
  const Object& hi = high.objects[h.object];
  for (int c = 0; c < 3; ++c) {
    const Vec4& t = lo.tangents.at(s.triangle, c);
    const Vec3 &n = lo.normals.at(s.triangle, c), &hn = hi.normals.at(h.triangle, c);
    tb.t[c][0][k] = t.x, tb.t[c][1][k] = t.y, tb.t[c][2][k] = t.z, tb.tw[c][k] = t.w;
    tb.n[c][0][k] = n.x, tb.n[c][1][k] = n.y, tb.n[c][2][k] = n.z;
    tb.hn[c][0][k] = hn.x, tb.hn[c][1][k] = hn.y, tb.hn[c][2][k] = hn.z;
  }
}

// average_hits for one sample per texel and the tangent-space decode, in batches of texels
// (TangentBatch); `fallback(i, h, out)` is the per-sample value, for lanes the batch cannot solve.
template <class Fallback>
RayMap batched_tangent_map(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high, bool y_down,
                           const Fallback& fallback) {
  Stopwatch timer;
  RayMap rm;
  rm.map.image = Image(g.width, g.height, 3);
  assign_large(rm.filled, size_t(g.width) * g.height, uint8_t(0));
  std::vector<size_t> row_misses(g.height, 0), row_covered(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    TangentBatch tb;
    size_t texel[TangentBatch::kSize];
    const HitPoint* hit[TangentBatch::kSize];
    int count = 0;
    auto flush = [&] {
      solve_tangent_batch(tb, count, y_down);
      for (int k = 0; k < count; ++k) {
        float* out = rm.map.image.pixels.data() + texel[k] * 3;
        if (tb.ok[k] != 0) {
          out[0] = float(tb.out[0][k]), out[1] = float(tb.out[1][k]), out[2] = float(tb.out[2][k]);
        } else {
          double v[3];
          fallback(texel[k], *hit[k], v);
          encode_unit(v);
          out[0] = float(v[0]), out[1] = float(v[1]), out[2] = float(v[2]);
        }
        rm.filled[texel[k]] = 1;
      }
      count = 0;
    };
    const size_t row = size_t(y) * g.width, row_end = row + size_t(g.width);
    size_t slot = tr.hits.slot_from(row);
    for (size_t i = tr.hits.next_covered(row, row_end); i < row_end; i = tr.hits.next_covered(i + 1, row_end)) {
      ++row_covered[y];
      const HitPoint& h = tr.hits.hit_at(slot++);
      if (!h.hit()) {
        ++row_misses[y];
        continue;
      }
      gather_tangent_lane(tb, count, low, high, g.samples[i], h);
      texel[count] = i, hit[count] = &h;
      if (++count == TangentBatch::kSize) flush();
    }
    if (count) flush();
  });
  set_stats(rm, g, tr, row_misses, row_covered, timer);
  return rm;
}

}  // namespace

RayMap bake_tangent_normal(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                           const EmbreeScene& scene, bool y_down, const HighNormalMap* normal_map) {
  const HighNormals normals(low, high, scene, normal_map);
  // Samples are averaged as unit vectors; a texel's one sample is left for encode_unit to
  // normalise (the same direction, one square root fewer).
  const bool unit_samples = g.samples_per_texel > 1;
  auto value = [&](size_t i, const HitPoint& h, double* out) {
    const TexelSample& s = g.samples[i];
    const Object& o = low.objects[s.object];
    double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
    const Vec3 n = normals.in_low_object(s.object, h);
    const Vec4 &t0 = o.tangents.at(s.triangle, 0), &t1 = o.tangents.at(s.triangle, 1), &t2 = o.tangents.at(s.triangle, 2);
    Vec3 T = lerp3(t0.xyz(), t1.xyz(), t2.xyz(), b0, b1, b2);
    Vec3 N = lerp3(o.normals.at(s.triangle, 0), o.normals.at(s.triangle, 1), o.normals.at(s.triangle, 2), b0, b1, b2);
    double sign = (t0.w * b0 + t1.w * b1 + t2.w * b2) < 0 ? -1.0 : 1.0;
    Vec3 B = cross(N, T) * sign;
    // Solve [T B N] x = n by Cramer's rule; x is normalised, so the determinant enters by its sign.
    const Vec3 BxN = cross(B, N);
    const double det = dot(T, BxN);
    Vec3 x{0, 0, 1};
    if (std::abs(det) > 1e-12 && std::isfinite(det)) {
      x = Vec3{dot(n, BxN), dot(T, cross(n, N)), dot(T, cross(B, n))} * std::copysign(1.0, det);
      if (unit_samples) x = unit_or_zero(x);
      if (x == Vec3{}) x = {0, 0, 1};
    }
    if (y_down) x.y = -x.y;
    put(out, x);
  };
  RayMap rm = batched_tangent_normals(low, g, high, normal_map) ? batched_tangent_map(low, g, tr, high, y_down, value)
                                                                 : average_hits(g, tr, 3, value, encode_unit);
  rm.map.name = "normal";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  return rm;
}

RayMap bake_high_normal_object(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                               const EmbreeScene& scene, const HighNormalMap* normal_map) {
  const HighNormals normals(low, high, scene, normal_map);
  auto value = [&](size_t i, const HitPoint& h, double* out) {
    put(out, unit_or_zero(normals.in_low_object(g.samples[i].object, h)));
  };
  RayMap rm = average_hits(g, tr, 3, value, encode_unit);
  rm.map.name = "normal-object";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  return rm;
}

RayMap bake_height(const GBuffer& g, const PrimaryTrace& tr, std::vector<double>& raw,
                   std::pair<double, double>& sample_range) {
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < tr.hits.size(); ++i)
    if (tr.hits[i].hit()) {
      const double h = tr.hits.height(i);
      lo = std::min(lo, h), hi = std::max(hi, h);
    }
  sample_range = {lo, hi};
  raw.assign(size_t(g.width) * g.height, 0.0);
  auto value = [&](size_t i, const HitPoint&, double* out) { out[0] = tr.hits.height(i); };
  auto keep = [&](size_t texel, const double* v) { raw[texel] = v[0]; };
  RayMap rm = average_hits(g, tr, 1, value, keep);
  rm.map.name = "height";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  return rm;
}

std::pair<double, double> height_range(std::pair<double, double> sample_range) {
  auto [lo, hi] = sample_range;
  if (!(lo <= hi)) lo = hi = 0;
  // A flat result still needs a non-empty range; keep 0 at mid-grey then.
  if (hi - lo < 1e-12) lo -= 1e-6, hi += 1e-6;
  return {lo, hi};
}

void encode_height(BakedMap& map, const std::vector<double>& raw, const std::vector<uint8_t>& filled,
                   std::pair<double, double> range) {
  const double lo = range.first, scale = 1.0 / (range.second - range.first);
  for (size_t t = 0; t < raw.size(); ++t)
    if (filled[t]) map.image.pixels[t] = float(std::clamp((raw[t] - lo) * scale, 0.0, 1.0));
}

RayMap bake_high_position(const GBuffer& g, const PrimaryTrace& tr, const EmbreeScene& scene) {
  auto value = [&](size_t, const HitPoint& h, double* out) { put(out, scene.point(h)); };
  RayMap rm = average_hits(g, tr, 3, value, [](double*) {});
  rm.map.name = "position";
  rm.map.type = PixelType::Float;
  rm.map.extension = ".exr";
  return rm;
}

RayMap bake_high_color(const GBuffer& g, const PrimaryTrace& tr, const Model& high) {
  auto value = [&](size_t, const HitPoint& h, double* out) {
    const Object& o = high.objects[h.object];
    Vec4 c{1, 1, 1, 1};
    if (!o.colors.empty()) {
      double b0 = h.b0();
      const Vec4 &c0 = o.colors.at(h.triangle, 0), &c1 = o.colors.at(h.triangle, 1), &c2 = o.colors.at(h.triangle, 2);
      c = {c0.x * b0 + c1.x * h.b1 + c2.x * h.b2, c0.y * b0 + c1.y * h.b1 + c2.y * h.b2,
           c0.z * b0 + c1.z * h.b1 + c2.z * h.b2, c0.w * b0 + c1.w * h.b1 + c2.w * h.b2};
    }
    out[0] = c.x, out[1] = c.y, out[2] = c.z, out[3] = c.w;
  };
  RayMap rm = average_hits(g, tr, 4, value, [](double*) {});
  rm.map.name = "color";
  rm.map.type = PixelType::UInt8;
  rm.map.extension = ".png";
  rm.map.image.color_space = ColorSpace::sRGB;
  bool any = false;
  for (const Object& o : high.objects) any = any || !o.colors.empty();
  if (!any) rm.map.warnings.push_back("the high mesh has no vertex colors: baked as white");
  return rm;
}

BakedMap bake_miss(const GBuffer& g, const PrimaryTrace& tr) {
  BakedMap map{"miss", Image(g.width, g.height, 1), PixelType::Float, ".exr", false, {}};
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
      int covered = 0, missed = 0;
      for (int s = 0; s < g.samples_per_texel; ++s) {
        if (!g.samples[base + s].covered()) continue;
        ++covered;
        if (!tr.hits[base + s].hit()) ++missed;
      }
      *map.image.at(x, y) = covered ? float(missed) / covered : 0.0f;
    }
  });
  return map;
}

}  // namespace kiln::detail
