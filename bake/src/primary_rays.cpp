// Primary rays from the low to the high mesh; the three distance modes are described in
// primary_rays.h.
#include "primary_rays.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

#include "kiln/mesh/memory.h"
#include "kiln/mesh/timer.h"

namespace kiln::detail {

namespace {

template <class T>
T lerp3(const T& a, const T& b, const T& c, double b0, double b1, double b2) {
  return a * b0 + b * b1 + c * b2;
}

Vec3 object_point(const Object& o, uint32_t t, double b0, double b1, double b2) {
  Vec3 p = lerp3(o.corner_position(t, 0), o.corner_position(t, 1), o.corner_position(t, 2), b0, b1, b2);
  return o.transform.is_identity() ? p : transform_point(o.transform, p);
}

Vec3 face_normal(const Object& o, uint32_t t) {
  Vec3 a = o.corner_position(t, 0), b = o.corner_position(t, 1), c = o.corner_position(t, 2);
  Vec3 n = cross(b - a, c - a);
  return o.transform.is_identity() ? n : transform_normal(o.transform, n);
}

}  // namespace

LowPoint low_point(const Model& low, const TexelSample& s) {
  const Object& o = low.objects[s.object];
  double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
  LowPoint lp;
  lp.p = object_point(o, s.triangle, b0, b1, b2);
  Vec3 n;
  if (!o.normals.empty()) {
    n = lerp3(o.normals.at(s.triangle, 0), o.normals.at(s.triangle, 1), o.normals.at(s.triangle, 2), b0, b1, b2);
    if (!o.transform.is_identity()) n = transform_normal(o.transform, n);
  }
  lp.n = normalize(n);
  if (lp.n == Vec3{}) lp.n = normalize(face_normal(o, s.triangle));
  if (lp.n == Vec3{}) lp.n = {0, 0, 1};
  return lp;
}

Vec3 world_to_object_normal(const Object& object, Vec3 n) {
  if (object.transform.is_identity()) return normalize(n);
  const Mat4& m = object.transform;
  // M^T n over the upper 3x3.
  Vec3 r{m(0, 0) * n.x + m(1, 0) * n.y + m(2, 0) * n.z, m(0, 1) * n.x + m(1, 1) * n.y + m(2, 1) * n.z,
         m(0, 2) * n.x + m(1, 2) * n.y + m(2, 2) * n.z};
  return normalize(r);
}

namespace {

// A hit's triangle as the surface functions read it: world corners, the vertex normals as
// stored, and the barycentrics.
HitTriangle hit_triangle(const Model& model, const EmbreeScene& scene, const HitPoint& h, bool corners) {
  HitTriangle t;
  t.object = &model.objects[h.object];
  t.moved = !t.object->transform.is_identity();
  for (int k = 0; k < 3; ++k) {
    if (corners) t.v[k] = scene.corner(h.object, h.triangle, k);
    t.n[k] = t.object->normals.empty() ? Vec3{} : t.object->normals.at(h.triangle, k);
  }
  t.w[0] = h.b0(), t.w[1] = double(h.b1), t.w[2] = double(h.b2);
  return t;
}

Vec3 face_normal(const HitTriangle& t) { return normalize(cross(t.v[1] - t.v[0], t.v[2] - t.v[0])); }

// The interpolated vertex normal, unit; zero where the model has none or they cancel.
__attribute__((always_inline)) inline Vec3 interpolated_normal(const HitTriangle& t) {
  if (t.object->normals.empty()) return {};
  Vec3 n = t.n[0] * t.w[0] + t.n[1] * t.w[1] + t.n[2] * t.w[2];
  if (t.moved) n = transform_normal(t.object->transform, n);
  return normalize(n);
}

// The surface at t's barycentrics, its unit face normal ng given (face_normal(t)). This, the
// interpolated normal and the lift are always inlined: TriangleSurface::at calls them for every
// footprint point, and as calls they cost the AO bake 2.5 % (golden bunny, 96 denoised rays).
__attribute__((always_inline)) inline Surface surface_from(const HitTriangle& t, Vec3 ng) {
  Surface s;
  s.p = t.v[0] * t.w[0] + t.v[1] * t.w[1] + t.v[2] * t.w[2];  // as EmbreeScene::point
  s.ng = ng;
  s.n = interpolated_normal(t);
  if (s.n == Vec3{}) s.n = s.ng;
  if (s.n == Vec3{}) s.n = {0, 0, 1};
  if (dot(s.ng, s.n) < 0) s.ng = -s.ng;
  if (s.ng == Vec3{}) s.ng = s.n;
  return s;
}

Surface surface_of(const HitTriangle& t) { return surface_from(t, face_normal(t)); }

// t's corner normals in world space, unit (smooth_point_of's tangent planes).
void unit_corner_normals(const HitTriangle& t, Vec3 unit[3]) {
  for (int k = 0; k < 3; ++k) unit[k] = normalize(t.moved ? transform_normal(t.object->transform, t.n[k]) : t.n[k]);
}

// Point p of t lifted to the smooth surface, its unit corner normals given.
__attribute__((always_inline)) inline Vec3 lift_to_smooth(const HitTriangle& t, const Vec3 unit[3], Vec3 p) {
  if (t.object->normals.empty()) return p;
  // Hanika 2021, "Hacking the Shadow Terminator" (Ray Tracing Gems II, ch. 4): project p onto
  // each corner's tangent plane (corner position, unit vertex normal) where that moves it
  // outward, and interpolate the projections with the hit's barycentrics.
  Vec3 q{};
  for (int k = 0; k < 3; ++k) {
    Vec3 d = p - t.v[k];
    double along = std::min(0.0, dot(d, unit[k]));
    q = q + (t.v[k] + d - unit[k] * along) * t.w[k];
  }
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) ? q : p;
}

Vec3 smooth_point_of(const HitTriangle& t, Vec3 p) {
  if (t.object->normals.empty()) return p;
  Vec3 unit[3];
  unit_corner_normals(t, unit);
  return lift_to_smooth(t, unit, p);
}

}  // namespace

Vec3 shading_normal(const Model& model, const EmbreeScene& scene, const HitPoint& h) {
  Vec3 n = interpolated_normal(hit_triangle(model, scene, h, false));
  if (n == Vec3{}) n = face_normal(hit_triangle(model, scene, h, true));
  if (n == Vec3{}) n = {0, 0, 1};
  return n;
}

Surface surface_at(const Model& model, const EmbreeScene& scene, const HitPoint& h) {
  return surface_of(hit_triangle(model, scene, h, true));
}

Surface surface_at(const Model& model, const EmbreeScene& scene, const HitPoint& h, Vec3& p_smooth) {
  const HitTriangle t = hit_triangle(model, scene, h, true);
  Surface s = surface_of(t);
  p_smooth = smooth_point_of(t, s.p);
  return s;
}

TriangleSurface::TriangleSurface(const Model& model, const EmbreeScene& scene, uint32_t object, uint32_t triangle)
    : t_(hit_triangle(model, scene, HitPoint{object, triangle, 0, 0}, true)) {
  wound_ = cross(t_.v[1] - t_.v[0], t_.v[2] - t_.v[0]);
  ng_ = face_normal(t_);
  if (!t_.object->normals.empty()) unit_corner_normals(t_, unit_n_);
}

Surface TriangleSurface::at(float b1, float b2, Vec3& p_smooth) const {
  HitTriangle t = t_;
  t.w[0] = HitPoint{0, 0, b1, b2}.b0(), t.w[1] = double(b1), t.w[2] = double(b2);  // as hit_triangle
  const Surface s = surface_from(t, ng_);
  p_smooth = lift_to_smooth(t, unit_n_, s.p);
  return s;
}

Vec3 smooth_point(const Model& model, const EmbreeScene& scene, const HitPoint& h, Vec3 p) {
  return smooth_point_of(hit_triangle(model, scene, h, true), p);
}

void SampleHits::reset(const GBuffer& g, bool heights) {
  samples_ = g.samples.size();
  const size_t words = (samples_ + 63) / 64;
  before_.assign(words, 0);
  if (g.covered_bits.size() == words) {
    covered_ = g.covered_bits;
  } else {
    covered_.assign(words, 0);
    tbb::parallel_for(size_t(0), words, [&](size_t w) {
      uint64_t bits = 0;
      for (size_t i = w * 64; i < std::min(samples_, w * 64 + 64); ++i) bits |= uint64_t(g.samples[i].covered()) << (i & 63);
      covered_[w] = bits;
    });
  }
  size_t count = 0;
  for (size_t w = 0; w < words; ++w) before_[w] = count, count += bits_set(covered_[w]);
  // Written by the trace, every covered sample once; faulted in beforehand, a madvise per core.
  resize_touched(hits_, count);
  if (heights) resize_touched(heights_, count);
  else UninitializedVector<float>().swap(heights_);
}

std::vector<TexelSample> SampleHits::as_samples() const {
  std::vector<TexelSample> out(samples_);
  tbb::parallel_for(size_t(0), samples_, [&](size_t i) {
    const HitPoint h = (*this)[i];
    if (h.hit()) out[i] = {h.object, h.triangle, h.b1, h.b2};
  });
  return out;
}

PrimaryTrace self_trace(const GBuffer& g) {
  PrimaryTrace tr;
  tr.hits.reset(g, true);
  tbb::parallel_for(size_t(0), g.samples.size(), [&](size_t i) {
    const TexelSample& s = g.samples[i];
    if (s.covered()) tr.hits.set(i, HitPoint{s.object, s.triangle, s.b1, s.b2}, 0.0f);
  });
  tr.covered_samples = tr.hits.covered();
  return tr;
}

namespace {

// A low triangle in the scene's float frame (EmbreeScene::local): its corners and its world-space
// corner normals as stored (all zero without normals), so that a sample's point and normal are
// float interpolations; the ray is float from there on anyway.
struct LowTriangle {
  float p[3][3], n[3][3];
};

std::vector<std::vector<LowTriangle>> low_triangles(const Model& low, const EmbreeScene& scene) {
  std::vector<std::vector<LowTriangle>> out(low.objects.size());
  for (size_t o = 0; o < low.objects.size(); ++o) {
    const Object& obj = low.objects[o];
    out[o].resize(obj.triangles.size());
    tbb::parallel_for(size_t(0), obj.triangles.size(), [&](size_t t) {
      LowTriangle& lt = out[o][t];
      for (int c = 0; c < 3; ++c) {
        Vec3 p = obj.corner_position(t, c), n{};
        if (!obj.transform.is_identity()) p = transform_point(obj.transform, p);
        if (!obj.normals.empty()) {
          n = obj.normals.at(t, c);
          if (!obj.transform.is_identity()) n = transform_normal(obj.transform, n);
        }
        scene.local(p, lt.p[c]);
        lt.n[c][0] = float(n.x), lt.n[c][1] = float(n.y), lt.n[c][2] = float(n.z);
      }
    });
  }
  return out;
}

// low_point in float, in the scene's frame, for up to 16 samples (triangle, b1, b2) at once:
// the interpolated unit normal, else the face normal, else +z. The square roots and divisions
// go through vector registers, which rounds exactly as one at a time would.
struct LowPoints {
  float p[3][16], n[3][16];
};
void low_points_local(const LowTriangle* const* tri, const float* b1, const float* b2, int m, LowPoints& out) {
  for (int k = 0; k < 16; ++k)
    for (int c = 0; c < 3; ++c) out.p[c][k] = 0.0f, out.n[c][k] = c == 2 ? 1.0f : 0.0f;  // unused lanes: +z
  for (int k = 0; k < m; ++k) {
    const LowTriangle& t = *tri[k];
    const float b0 = 1.0f - b1[k] - b2[k];
    for (int c = 0; c < 3; ++c) {
      out.p[c][k] = t.p[0][c] * b0 + t.p[1][c] * b1[k] + t.p[2][c] * b2[k];
      out.n[c][k] = t.n[0][c] * b0 + t.n[1][c] * b1[k] + t.n[2][c] * b2[k];
    }
  }
  float len[16];
  for (int k = 0; k < 16; ++k)
    len[k] = std::sqrt(out.n[0][k] * out.n[0][k] + out.n[1][k] * out.n[1][k] + out.n[2][k] * out.n[2][k]);
  for (int k = 0; k < m; ++k) {
    if (len[k] > 0 && std::isfinite(len[k])) continue;
    const LowTriangle& t = *tri[k];
    float e1[3], e2[3], n[3];
    for (int c = 0; c < 3; ++c) e1[c] = t.p[1][c] - t.p[0][c], e2[c] = t.p[2][c] - t.p[0][c];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    len[k] = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len[k] > 0) || !std::isfinite(len[k])) n[0] = 0, n[1] = 0, n[2] = 1, len[k] = 1;
    for (int c = 0; c < 3; ++c) out.n[c][k] = n[c];
  }
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 16; ++k) out.n[c][k] /= len[k];
}

// Marks row y's covered texels whose samples all missed (out: the row's texels); returns how many.
size_t mark_missed_texels(const GBuffer& g, const SampleHits& hits, int y, uint8_t* out) {
  const int spp = g.samples_per_texel;
  const size_t row = size_t(y) * g.width * spp, row_end = row + size_t(g.width) * spp;
  size_t slot = hits.slot_from(row), count = 0;
  // Covered texels only: the bits skip the rest of the row 64 samples at a time.
  if (spp == 1) {  // no division to find the texel (a 64-bit divide was a third of this)
    for (size_t i = hits.next_covered(row, row_end); i < row_end; i = hits.next_covered(i + 1, row_end))
      if (!hits.hit_at(slot++).hit()) out[i - row] = 1, ++count;
    return count;
  }
  for (size_t i = hits.next_covered(row, row_end); i < row_end;) {
    const size_t x = (i - row) / spp, base = row + x * spp;
    bool hit = false;
    for (int s = 0; s < spp; ++s)
      if (hits.is_covered(base + s)) hit = hits.hit_at(slot++).hit() || hit;
    i = hits.next_covered(base + spp, row_end);
    if (!hit) out[x] = 1, ++count;
  }
  return count;
}

}  // namespace

PrimaryTrace trace_primary(const Model& low, const GBuffer& g, const EmbreeScene& high, const RaySettings& rs,
                           const Model* cage, const std::vector<unsigned>& object_mask, bool keep_heights) {
  Stopwatch timer;
  PrimaryTrace tr;
  tr.object_mask = object_mask;
  tr.hits.reset(g, keep_heights);
  const double eps = high.epsilon();
  const bool two_way = rs.mode == RayMode::FrontBack;
  std::atomic<size_t> rays{0}, missed{0}, missed_texels{0};
  const size_t row = size_t(g.width) * g.samples_per_texel;
  assign_large(tr.missed_texels, size_t(g.width) * g.height, uint8_t(0));
  const std::vector<std::vector<LowTriangle>> triangles =
      rs.mode == RayMode::Cage ? std::vector<std::vector<LowTriangle>>{} : low_triangles(low, high);

  // Rays go out in blocks of 4x4 texels, a packet's worth, rather than along rows: their origins
  // and hits lie closer together, so a packet visits fewer BVH nodes. The golden bunny's 2048²
  // rays: 0.057-0.058 s against 0.067-0.074 s in row order (2x8 blocks 0.063, 8x8 0.059). Each
  // task takes kRows rows.
  constexpr int kRows = 4, kCols = 4;
  tbb::parallel_for(0, (g.height + kRows - 1) / kRows, [&](int group) {
    const int y0 = group * kRows, y1 = std::min(g.height, y0 + kRows);
    // Rays of a block go straight into a packet; a two-way sample's outward and inward rays take
    // two neighbouring lanes.
    RayPacket packet;
    Hit hits[kPacket];
    size_t which[kPacket];   // SampleHits slot of each lane's sample
    double t_low[kPacket];   // ray parameter at which the lane's ray passes the low point
    const int per_sample = two_way ? 2 : 1;
    int lanes = 0;
    size_t n_rays = 0, miss = 0;
    size_t slot = 0;      // of the sample being added
    unsigned mask = ~0u;  // its ray mask
    // A ray from o (scene frame) along d.
    auto add_local = [&](const float* o, const float* d, double tfar, double tl) {
      packet.org_x[lanes] = o[0], packet.org_y[lanes] = o[1], packet.org_z[lanes] = o[2];
      packet.dir_x[lanes] = d[0], packet.dir_y[lanes] = d[1], packet.dir_z[lanes] = d[2];
      packet.tnear[lanes] = 0.0f;
      packet.tfar[lanes] = std::isfinite(tfar) ? float(tfar) : INFINITY;
      packet.mask[lanes] = mask;
      which[lanes] = slot, t_low[lanes] = tl;
      ++lanes;
    };
    auto add = [&](Vec3 origin, Vec3 dir, double tfar, double tl) {
      float o[3], d[3] = {float(dir.x), float(dir.y), float(dir.z)};
      high.local(origin, o);
      add_local(o, d, tfar, tl);
    };
    // A ray from the low point moved `along` its normal, in direction sign * normal.
    auto add_along = [&](const float* p, const float* n, double along, float sign, double tfar, double tl) {
      const float o[3] = {p[0] + n[0] * float(along), p[1] + n[1] * float(along), p[2] + n[2] * float(along)};
      const float d[3] = {sign * n[0], sign * n[1], sign * n[2]};
      add_local(o, d, tfar, tl);
    };
    auto flush = [&] {
      if (lanes == 0) return;
      high.intersect(packet, lanes, hits, true);
      for (int k = 0; k < lanes; k += per_sample) {
        Hit best;
        double best_height = 0;
        for (int j = k; j < k + per_sample; ++j) {
          if (!hits[j].hit()) continue;
          // Signed distance from the low point, outward positive: the outward ray of the
          // two-way search starts below the low point, every other ray above it.
          double height = two_way && j == k ? hits[j].t + t_low[j] : t_low[j] - hits[j].t;
          if (!best.hit() || std::abs(height) < std::abs(best_height)) best = hits[j], best_height = height;
        }
        tr.hits.set_at(which[k], best, best.hit() ? float(best_height) : 0.0f);  // best's t is in the height
        miss += !best.hit();
      }
      n_rays += size_t(lanes);
      lanes = 0;
    };
    if (rs.mode != RayMode::Cage) {
      // Samples are taken 16 at a time for their low points, then become rays in order.
      const LowTriangle* tri[16];
      float b1[16], b2[16];
      size_t slots[16];
      unsigned masks[16];
      int m = 0;
      auto emit = [&] {
        LowPoints lp;
        low_points_local(tri, b1, b2, m, lp);
        for (int k = 0; k < m; ++k) {
          if (lanes + per_sample > kPacket) flush();
          slot = slots[k], mask = masks[k];
          const float p[3] = {lp.p[0][k], lp.p[1][k], lp.p[2][k]}, n[3] = {lp.n[0][k], lp.n[1][k], lp.n[2][k]};
          if (rs.mode == RayMode::Extrusion) {
            double start = rs.extrusion + eps;
            add_along(p, n, start, -1.0f, rs.max_distance > 0 ? rs.max_distance + eps : INFINITY, start);
          } else {
            add_along(p, n, -eps, 1.0f, rs.front + eps, -eps);  // outward: height = t - eps
            add_along(p, n, eps, -1.0f, rs.back + eps, eps);    // inward
          }
        }
        m = 0;
      };
      const size_t block = size_t(kCols) * g.samples_per_texel;
      for (size_t xb = 0; xb < row; xb += block)
        for (int y = y0; y < y1; ++y) {
          const size_t end = std::min(y * row + xb + block, (y + 1) * row);
          for (size_t i = tr.hits.next_covered(y * row + xb, end); i < end; i = tr.hits.next_covered(i + 1, end)) {
            const TexelSample& s = g.samples[i];
            tri[m] = &triangles[s.object][s.triangle], b1[m] = s.b1, b2[m] = s.b2;
            slots[m] = tr.hits.slot_from(i), masks[m] = tr.mask_of(s.object);
            if (++m == 16) emit();
          }
        }
      if (m) emit();
    } else {
      for (int y = y0; y < y1; ++y) {
        const size_t end = (y + 1) * row;
        size_t i = tr.hits.next_covered(y * row, end);
        slot = tr.hits.slot_from(i);  // in order along the row, so the slots count up
        for (; i < end; i = tr.hits.next_covered(i + 1, end), ++slot) {
          const TexelSample& s = g.samples[i];
          mask = tr.mask_of(s.object);
          if (lanes + per_sample > kPacket) flush();
          LowPoint lp = low_point(low, s);
          const Object& co = cage->objects[s.object];
          double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
          Vec3 c = lerp3(co.corner_position(s.triangle, 0), co.corner_position(s.triangle, 1),
                         co.corner_position(s.triangle, 2), b0, b1, b2);
          if (!co.transform.is_identity()) c = transform_point(co.transform, c);
          Vec3 d = lp.p - c;
          double dist = length(d);
          if (dist <= eps || !std::isfinite(dist)) {
            // Cage on the low surface here: fall back to a ray along the low normal.
            add(lp.p + lp.n * eps, -lp.n, rs.max_distance > 0 ? rs.max_distance + eps : INFINITY, eps);
          } else {
            add(c, d / dist, rs.max_distance > 0 ? rs.max_distance : 2 * dist + eps, dist);
          }
        }
      }
    }
    flush();
    rays += n_rays;
    missed += miss;
    for (int y = y0; y < y1; ++y)
      missed_texels += mark_missed_texels(g, tr.hits, y, tr.missed_texels.data() + size_t(y) * g.width);
  });
  tr.missed_texel_count = missed_texels;
  tr.rays = rays;
  tr.covered_samples = tr.hits.covered();
  tr.missed_samples = missed;
  tr.seconds = timer.seconds();
  return tr;
}

}  // namespace kiln::detail
