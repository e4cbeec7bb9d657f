// Hemisphere-sampled maps: ambient occlusion, bent normals, thickness.
//
// AO at a surface point x with unit normal n is A(x) = (1/pi) Integral V(x, w) (n.w) dw over the
// hemisphere, V = 1 when the ray from x along w travels `distance` without hitting the occluder.
// Cosine-weighted directions make the estimator the plain fraction of unoccluded rays. A texel
// averages over its surface points (one per covered, hit G-buffer sample): ray j goes to point
// j mod m with Sobol index j div m, so every point gets a stratified prefix of its own sequence
// (seeded by hash(texel, point), sampling.h). Rays are traced in packets of 8 (embree_scene.h).
//
// Footprint: at one G-buffer sample per texel, the texel's point is spread into a grid over the
// texel's footprint (OcclusionSettings::footprint texels wide; up to 8x8 points, 8 rays per
// point, the texel's rays still one stratified sequence of directions). The footprint's sides on
// the low (the surface's derivatives along the texel's x and y) are carried onto the plane of the
// triangle the primary ray hit along the ray, as ray differentials are transferred (Igehy 1999,
// "Tracing Ray Differentials"), and the grid is folded back into that triangle at its edges
// (mirror repeat of the barycentrics). Cycles bakes this way: its samples after the first move
// the bake point across the texel by these differentials. It matters where the primary ray
// meets a high triangle at a grazing angle: the footprint then spans the triangle, and on
// folded triangles of a sculpt (vertex normals 45-80 degrees from the face) the AO over the
// triangle is up to 0.3 darker than at the texel centre's point. Of the widths tried (0.35, 0.5,
// 0.65, 1 texel), 0.5 agreed best with Cycles on both golden pairs (bench/results/
// 2026-12-22-golden-character.md).
//
// Adaptive sampling. target_error, in two passes: every texel first gets min_samples rays; then
// each texel's count n (up to max_samples) is the smallest power of two with sqrt(s^2 / n) below
// the target, s^2 the largest pilot variance in its 3x3 neighbourhood (see adaptive_counts). s^2
// is the sample variance of the visibilities, floored by a smoothed binomial variance (see
// standard_error). For stratified points s^2/n over-estimates the true error, so the rule errs
// on the safe side. target_rmse is judged by two halves of the rays instead (bake_to_target;
// with denoise, bake_denoised). The error map and the report give sqrt(s^2 / n) of the texel's
// own rays.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "kiln/mesh/timer.h"
#include "kiln/raster/denoise.h"
#include "row_progress.h"
#include "ray_maps.h"
#include "sample_allocation.h"
#include "sampling.h"
#include "texel_footprint.h"

namespace kiln::detail {

namespace {

Vec3 to_world(Vec3 local, Vec3 n) {
  Vec3 t, b;
  orthonormal_basis(n, t, b);
  return t * local.x + b * local.y + n * local.z;
}

// A point rays leave from: the surface, and the point lifted to the smooth surface.
struct SurfacePoint : Surface {
  Vec3 p_smooth;
  bool turned = false;  // n and ng turned around (ao_point: seen from the back)
};

// The surface at hit h as AO's rays leave it: with its smooth-surface point, and seen from the
// back where the triangle is wound against its interpolated normal (a fold in a sculpt): both
// normals turned around and no lift, as Cycles shades such a triangle (its bake ray arrives
// along the interpolated normal and meets the face from behind). On the character golden pair
// two border texels hit such triangles; Cycles' AO there is 0.04-0.06, the normal side's 0.3-0.6.
SurfacePoint ao_point(const Model& surface, const EmbreeScene& scene, const HitPoint& h) {
  SurfacePoint sp;
  static_cast<Surface&>(sp) = surface_at(surface, scene, h, sp.p_smooth);
  const Vec3 v0 = scene.corner(h.object, h.triangle, 0);
  const Vec3 wound = cross(scene.corner(h.object, h.triangle, 1) - v0, scene.corner(h.object, h.triangle, 2) - v0);
  if (dot(wound, sp.n) < 0) sp.n = -sp.n, sp.ng = -sp.ng, sp.p_smooth = sp.p, sp.turned = true;
  return sp;
}

// The surface points of texel (x, y): surfaces of its covered samples that hit. `lift`: also
// their smooth-surface points (only AO's rays leave from there).
void texel_surfaces(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr, int x,
                    int y, std::vector<SurfacePoint>& out, int& first_covered, bool lift = false) {
  out.clear();
  first_covered = -1;
  const size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
  size_t slot = tr.hits.slot_from(base);
  for (int s = 0; s < g.samples_per_texel; ++s) {
    if (!tr.hits.is_covered(base + s)) continue;
    if (first_covered < 0) first_covered = s;
    const HitPoint& h = tr.hits.hit_at(slot++);
    if (!h.hit()) continue;
    SurfacePoint sp;
    if (lift) {
      sp = ao_point(surface, scene, h);
    } else {
      static_cast<Surface&>(sp) = surface_at(surface, scene, h);
      sp.p_smooth = sp.p;
    }
    out.push_back(sp);
  }
}

// Texel t's entry of a denoise guide from its surface points (texel_surfaces, in any mode):
// their mean position, and their normals as the surface has them (not turned around).
void fill_guide(const std::vector<SurfacePoint>& pts, int32_t object, size_t t, DenoiseGuide& guide) {
  Vec3 p{}, n{};
  for (const SurfacePoint& q : pts) p += q.p / double(pts.size()), n += q.turned ? -q.n : q.n;
  guide.position[t] = p;
  guide.normal[t] = length(n) > 0 ? normalize(n) : pts[0].turned ? -pts[0].n : pts[0].n;
  guide.object[t] = object;
}

// Footprint points [lo, hi) of hit h (texel_footprint.h) into out[lo, hi) (out has hi points,
// those below lo left unset): dx, dy the low's steps per texel, ray the primary ray's direction.
// False (and `out` left as it is) where the triangle is degenerate.
bool footprint_points(const Model& surface, const EmbreeScene& scene, const HitPoint& h, Vec3 dx, Vec3 dy, Vec3 ray,
                      double width, int grid, GridOrder order, size_t lo, size_t hi, std::vector<SurfacePoint>& out) {
  thread_local std::vector<std::array<float, 2>> bary;
  const std::array<Vec3, 3> v{scene.corner(h.object, h.triangle, 0), scene.corner(h.object, h.triangle, 1),
                              scene.corner(h.object, h.triangle, 2)};
  if (!footprint_barycentrics(v, h.b1, h.b2, dx, dy, &ray, width, grid, order, bary, uint32_t(lo), uint32_t(hi)))
    return false;
  out.assign(hi, SurfacePoint{});
  // All points lie on h's triangle: read once (ao_point's surface, turned around the same way).
  const TriangleSurface tri(surface, scene, h.object, h.triangle);
  for (size_t k = lo; k < hi; ++k) {
    SurfacePoint& sp = out[k];
    static_cast<Surface&>(sp) = tri.at(bary[k][0], bary[k][1], sp.p_smooth);
    if (dot(tri.wound(), sp.n) < 0) sp.n = -sp.n, sp.ng = -sp.ng, sp.p_smooth = sp.p, sp.turned = true;
  }
  return true;
}

// Standard error of the mean of n visibilities in [0, 1]. The sample variance is floored by the
// binomial variance of a smoothed estimate p' = (sum + 1/2) / (n + 1): a texel whose first rays
// all agree (all open, all blocked) has a zero sample variance but is not known exactly, and
// stopping it there would bias AO toward 0 and 1.
double sq(double x) { return x * x; }

double standard_error(double sum, double sum2, int n) {
  double mean = sum / n;
  double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
  double p = (sum + 0.5) / (n + 1);
  var = std::max(var, p * (1 - p) / (n + 1));
  return std::sqrt(var / n);
}

// A surface point prepared for its AO rays, in the scene's float frame (EmbreeScene::local): the
// origin on the triangle moved off it by eps along ng, the way to the smooth surface
// (p_smooth - p), the geometric normal and the tangent frame (t, b, n) about the shading normal.
// The same for both halves of a texel: their seeds differ, not their points.
struct RayOrigin {
  float p[3], lift[3], ng[3], t[3], b[3], n[3];
};

RayOrigin ray_origin(const EmbreeScene& scene, const SurfacePoint& s, double eps) {
  RayOrigin o{};
  scene.local(s.p + s.ng * eps, o.p);
  Vec3 t, b;
  orthonormal_basis(s.n, t, b);
  const Vec3 lift = s.p_smooth - s.p;
  for (int c = 0; c < 3; ++c) {
    o.lift[c] = float((&lift.x)[c]), o.ng[c] = float((&s.ng.x)[c]);
    o.t[c] = float((&t.x)[c]), o.b[c] = float((&b.x)[c]), o.n[c] = float((&s.n.x)[c]);
  }
  return o;
}

// Lane k of an AO packet from point o: the cosine-weighted direction about its shading normal
// for the Sobol point (ux, uy), and where the ray leaves the surface. Directions about the
// interpolated normal can dip below the triangle's own plane (the "shadow terminator"); traced
// from the flat triangle they hit it or its neighbours, and the texel comes out dark in a band
// where the smooth surface is open (on the golden bunny up to 0.3 darker than Blender). Such rays
// start from the point lifted to the smooth surface instead (Hanika 2021): fully below the plane
// and near the shading horizon, fading out as the ray rises 0.1 in cosine above the plane; other
// rays start on the triangle. This is the offset Cycles applies with its default terminator
// setting, so AO matches Blender's (mean difference on the golden bunny -0.0012 before, -0.0001
// after). Branch-free, so that a loop over lanes vectorizes.
// The point's vectors are read with stride S between components: 1 in a RayOrigin, kPacket in
// the lanes of a LaneOrigins.
template <int S>
inline void ao_lane_strided(const float* p, const float* lift, const float* ng, const float* t, const float* b,
                            const float* n, uint32_t ux, uint32_t uy, RayPacket& r, int k) {
  constexpr float kCutoff = 0.1f, kInvCutoff = 10.0f;
  float lx, ly, lz;
  cosine_hemisphere(ux, uy, lx, ly, lz);
  const float dx = t[0] * lx + b[0] * ly + n[0] * lz;
  const float dy = t[S] * lx + b[S] * ly + n[S] * lz;
  const float dz = t[2 * S] * lx + b[2 * S] * ly + n[2 * S] * lz;
  const float ngl = dx * ng[0] + dy * ng[S] + dz * ng[2 * S], nl = lz;
  float amount = nl < kCutoff ? 2 - (ngl + nl) * kInvCutoff : 1 - ngl * kInvCutoff;
  amount = amount < 0.0f ? 0.0f : amount > 1.0f ? 1.0f : amount;
  r.org_x[k] = p[0] + lift[0] * amount, r.org_y[k] = p[S] + lift[S] * amount, r.org_z[k] = p[2 * S] + lift[2 * S] * amount;
  r.dir_x[k] = dx, r.dir_y[k] = dy, r.dir_z[k] = dz;
}

inline void ao_lane(const RayOrigin& o, uint32_t ux, uint32_t uy, RayPacket& r, int k) {
  ao_lane_strided<1>(o.p, o.lift, o.ng, o.t, o.b, o.n, ux, uy, r, k);
}

// The points of a packet's lanes, component by component, so that a loop over lanes vectorizes.
struct LaneOrigins {
  float p[3 * kPacket], lift[3 * kPacket], ng[3 * kPacket], t[3 * kPacket], b[3 * kPacket], n[3 * kPacket];
};

// The two loops below are also compiled for AVX2, chosen at load time where the CPU has it: the
// Owen scrambling's 32-bit multiplies and table lookups vectorize only there.

// The Sobol points of indices [first, first + count) of one point's sequence.
__attribute__((target_clones("avx2", "default"))) void sobol_points(const OwenSeeds& seeds, uint32_t first, int count,
                                                                   uint32_t* ux, uint32_t* uy) {
  const OwenSeeds s = seeds;
  for (int k = 0; k < count; ++k) sobol_owen_2d_bits(first + uint32_t(k), s, ux[k], uy[k]);
}

// All lanes of a packet from one point.
__attribute__((target_clones("avx2", "default"))) void ao_packet(const RayOrigin& origin, const uint32_t* ux,
                                                                const uint32_t* uy, RayPacket& r) {
  const RayOrigin o = origin;  // a local copy, which the compiler can tell apart from r
  for (int k = 0; k < kPacket; ++k) ao_lane(o, ux[k], uy[k], r, k);
}

// Lane k of a packet from point o[k] (the footprint's points).
__attribute__((target_clones("avx2", "default"))) void ao_packet_points(const RayOrigin* const* o, const uint32_t* ux,
                                                                       const uint32_t* uy, RayPacket& r) {
  LaneOrigins l;
  for (int k = 0; k < kPacket; ++k)
    for (int c = 0; c < 3; ++c) {
      const int i = c * kPacket + k;
      l.p[i] = o[k]->p[c], l.lift[i] = o[k]->lift[c], l.ng[i] = o[k]->ng[c];
      l.t[i] = o[k]->t[c], l.b[i] = o[k]->b[c], l.n[i] = o[k]->n[c];
    }
  for (int k = 0; k < kPacket; ++k)
    ao_lane_strided<kPacket>(l.p + k, l.lift + k, l.ng + k, l.t + k, l.b + k, l.n + k, ux[k], uy[k], r, k);
}

void encode_unit(const Vec3& v, float* out) {
  Vec3 n = normalize(v);
  if (n == Vec3{}) n = {0, 0, 1};
  out[0] = float(n.x * 0.5 + 0.5), out[1] = float(n.y * 0.5 + 0.5), out[2] = float(n.z * 0.5 + 0.5);
}

// Per-texel running sums, so the adaptive pass can continue where the pilot pass stopped. A
// visibility is 0 or 1, its own square, so `sum` is also the sum of squares; the bent direction
// is summed in floats. 20 bytes a texel, not 40: a bake in halves holds two of these per texel,
// and on this project's machine fresh memory costs about 0.6 ms per MB to touch after a pause.
struct TexelState {
  float sum = 0;
  int n = 0;
  float bent[3] = {0, 0, 0};

  Vec3 bent_sum() const { return {bent[0], bent[1], bent[2]}; }
  void add_bent(Vec3 d) { bent[0] += float(d.x), bent[1] += float(d.y), bent[2] += float(d.z); }
};

double standard_error(const TexelState& ts) { return standard_error(ts.sum, ts.sum, ts.n); }

// Traces the AO rays of texels into their states.
class AoTracer {
 public:
  // `seed` 0 is kiln's own sequence (the bytes of every bake before seeds existed).
  // footprint > 0 (texels; at one sample per texel): rays leave from the texel's footprint
  // points, `low` and `uv_set` giving the footprint's size on the surface. The grid has 8 rays
  // per point at most rays (max_rays), up to 8x8 points (at 512 rays and more), in `order`
  // (Prefixes where a pass may give fewer rays than there are points).
  AoTracer(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr, double tfar,
           std::vector<TexelState>& state, uint32_t seed = 0, const Model* low = nullptr, int uv_set = 0,
           double footprint = 0, int max_rays = 0, GridOrder order = GridOrder::Rows)
      : surface_(surface), scene_(scene), g_(g), tr_(tr), eps_(scene.epsilon()), tfar_(tfar), state_(state),
        seed_(seed), low_(low), uv_set_(uv_set), footprint_(low && g.samples_per_texel == 1 ? footprint : 0),
        grid_(footprint_grid(max_rays)), order_(order) {}

  // Traces rays [from, to) of texel (x, y)'s sequence into its state; leaves the texel's
  // surface points in pts and its first covered sample in first.
  void trace(int x, int y, int from, int to, std::vector<SurfacePoint>& pts, int& first) const {
    trace_halves(x, y, from, to, 0, 0, pts, first);
  }

  // With a second half (set_second_half): rays [from, to) of the first half's sequence and
  // [from2, to2) of the second's, from the same surface points (lifted once for both).
  void trace_halves(int x, int y, int from, int to, int from2, int to2, std::vector<SurfacePoint>& pts,
                    int& first) const {
    texel_surfaces(surface_, scene_, g_, tr_, x, y, pts, first, true);
    const size_t texel = size_t(y) * g_.width + x;
    if (guide_ && !pts.empty())
      fill_guide(pts, int32_t(g_.samples[texel * g_.samples_per_texel + first].object), texel, *guide_);
    if (pts.empty() || (from >= to && from2 >= to2)) return;
    // Ray j leaves from point j mod m. A pass of fewer rays than points needs only some of them
    // (a round of a few rays per texel would otherwise lift all 64 points of an 8x8 grid): points
    // [lo, hi), the others left unset.
    const uint32_t grid_points = uint32_t(grid_ * grid_);
    auto needed = [&](int f, int t, uint32_t& l, uint32_t& h) {
      l = 0, h = grid_points;
      if (f >= t) l = grid_points, h = 0;  // none
      else if (uint32_t(t - f) < grid_points && f % grid_points < (t - 1) % grid_points + 1)
        l = uint32_t(f) % grid_points, h = uint32_t(t - 1) % grid_points + 1;
    };
    uint32_t lo, hi, lo2, hi2;
    needed(from, to, lo, hi), needed(from2, to2, lo2, hi2);
    lo = std::min(lo, lo2), hi = std::max(hi, hi2);
    bool spread = false;  // pts are the footprint's points
    if (footprint_ > 0) {
      const TexelSample& s = g_.samples[texel];
      Vec3 dx, dy;
      // The primary ray ran along the low normal (either way: the transfer does not mind).
      if (s.object < low_->objects.size() &&
          texel_steps(low_->objects[s.object], uv_set_, s.triangle, g_.width, g_.image_height, dx, dy))
        spread = footprint_points(surface_, scene_, tr_.hits.hit_at(tr_.hits.slot_from(texel)), dx, dy,
                                  low_point(*low_, s).n, footprint_, grid_, order_, lo, hi, pts);
    }
    if (!spread) lo = 0;
    const unsigned mask = tr_.mask_of(g_.samples[texel * g_.samples_per_texel + first].object);
    const uint32_t m = spread ? grid_points : uint32_t(pts.size());
    // The points' ray origins, once for both halves.
    thread_local std::vector<RayOrigin> origins;
    origins.resize(pts.size());
    for (uint32_t p = lo; p < uint32_t(pts.size()); ++p) origins[p] = ray_origin(scene_, pts[p], eps_);
    trace_rays(x, y, origins, m, lo, spread, mask, seed_, state_[texel], from, to);
    if (state2_) trace_rays(x, y, origins, m, lo, spread, mask, seed2_, (*state2_)[texel], from2, to2);
  }

  // The tracer of a bake in two halves: the second half's states and seed.
  void set_second_half(std::vector<TexelState>& state, uint32_t seed) { state2_ = &state, seed2_ = seed; }
  // While set, tracing a texel also fills its entry of `guide` (width x height, objects -1
  // where the texel has no surface point): the denoiser's guide, from the points the rays
  // need anyway.
  void set_guide(DenoiseGuide* guide) { guide_ = guide; }

 private:
  // Rays [from, to) of the sequence `seed` scrambles, from the points' origins[lo..] (m of them
  // in the sequence), into ts.
  void trace_rays(int x, int y, const std::vector<RayOrigin>& origins, uint32_t m, uint32_t lo, bool spread,
                  unsigned mask, uint32_t seed, TexelState& ts, int from, int to) const {
    if (from >= to) return;
    uint32_t texel_seed = hash32(uint32_t(g_.image_texel(x, y)) ^ 0x5bd1e995U);
    if (seed) texel_seed = hash_combine(texel_seed, seed);
    RayPacket rays;
    for (int k = 0; k < kPacket; ++k) rays.tnear[k] = 0.0f, rays.mask[k] = mask;
    uint32_t open = 0;
    double bx = 0, by = 0, bz = 0;
    thread_local std::vector<uint32_t> points_x, points_y, order;
    const int count = to - from;
    // One point, or the footprint's points: the texel's rays are one stratified sequence of
    // directions, ray j from point j mod m (split into m sequences of their own, the points'
    // short sequences would add noise: inside charts of the character pair 0.0054 -> 0.0065).
    const bool one_sequence = m == 1 || spread;
    thread_local std::vector<OwenSeeds> point_seeds;  // each point its own sequence
    if (!one_sequence) {
      point_seeds.assign(origins.size(), OwenSeeds(0U));
      for (uint32_t p = lo; p < uint32_t(origins.size()); ++p) point_seeds[p] = OwenSeeds(hash_combine(texel_seed, p));
    }
    if (one_sequence) {
      points_x.resize(size_t(count)), points_y.resize(size_t(count)), order.resize(size_t(count));
      // The texel's one sequence is scrambled by point 0's seeds (point 0 itself may be unset).
      sobol_points(OwenSeeds(hash_combine(texel_seed, 0)), uint32_t(from), count, points_x.data(), points_y.data());
      // Beyond 32 rays (sampling.h), traced in Morton order of their points: each packet then
      // looks into one patch of the hemisphere, and Embree's packet traversal visits fewer
      // nodes. The estimate is a sum over the same rays, so the order changes no AO value.
      morton_order(points_x.data(), points_y.data(), count, order.data());
    }
    for (int n = 0; n < count; n += kPacket) {
      const int batch = std::min(kPacket, count - n);
      if (m == 1) {
        alignas(32) uint32_t ux[kPacket], uy[kPacket];
        for (int k = 0; k < kPacket; ++k) {
          const uint32_t i = order[size_t(std::min(n + k, count - 1))];
          ux[k] = points_x[i], uy[k] = points_y[i];
        }
        ao_packet(origins[0], ux, uy, rays);
      } else if (one_sequence) {
        alignas(32) uint32_t ux[kPacket], uy[kPacket];
        const RayOrigin* o[kPacket];
        for (int k = 0; k < kPacket; ++k) {
          const uint32_t i = order[size_t(std::min(n + k, count - 1))];
          ux[k] = points_x[i], uy[k] = points_y[i], o[k] = &origins[(uint32_t(from) + i) % m];
        }
        ao_packet_points(o, ux, uy, rays);
      } else {
        // Several points (supersampling): ray j goes to point j mod m with index j div m.
        for (int k = 0; k < batch; ++k) {
          const uint32_t j = uint32_t(from + n + k);
          uint32_t ux, uy;
          sobol_owen_2d_bits(j / m, point_seeds[j % m], ux, uy);
          ao_lane(origins[j % m], ux, uy, rays, k);
        }
      }
      for (int k = 0; k < batch; ++k) rays.tfar[k] = float(tfar_);
      const uint32_t blocked = scene_.occluded(rays, batch);
      for (int k = 0; k < batch; ++k) {
        const bool o = !((blocked >> k) & 1U);
        open += o;
        bx += o ? rays.dir_x[k] : 0.0f, by += o ? rays.dir_y[k] : 0.0f, bz += o ? rays.dir_z[k] : 0.0f;
      }
    }
    ts.sum += float(open), ts.n = to;
    ts.add_bent({bx, by, bz});
  }

  const Model& surface_;
  const EmbreeScene& scene_;
  const GBuffer& g_;
  const PrimaryTrace& tr_;
  const double eps_, tfar_;
  std::vector<TexelState>& state_;
  const uint32_t seed_;
  const Model* low_;
  const int uv_set_;
  const double footprint_;
  const int grid_;
  const GridOrder order_;
  std::vector<TexelState>* state2_ = nullptr;
  uint32_t seed2_ = 0;
  DenoiseGuide* guide_ = nullptr;
};

// Every texel continues its sequence from ray `from` to `to` (pass 1: from 0, all the rays
// without a target). Marks the texels that have surface points.
void uniform_pass(const AoTracer& tracer, const GBuffer& g, int from, int to, const std::string& stage,
                  const ProgressFn& progress, std::vector<uint8_t>& has_points) {
  RowProgress pass_progress(progress, stage, g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<SurfacePoint> pts;
    for (int x = 0; x < g.width; ++x) {
      int first;
      tracer.trace(x, y, from, to, pts, first);
      if (!pts.empty()) has_points[size_t(y) * g.width + x] = 1;
    }
    pass_progress.row_done();
  });
}

// Both halves of a bake in halves (AoTracer::set_second_half, states a and b) continue their
// sequences: texel t's halves up to to(t) = {first's count, second's}, each from the rays it
// has. Marks the texels that have surface points (the first pass visits every texel, later ones
// only those).
template <class To>
void halves_pass(const AoTracer& tracer, const GBuffer& g, const std::vector<TexelState>& a,
                 const std::vector<TexelState>& b, To to, const std::string& stage, const ProgressFn& progress,
                 std::vector<uint8_t>& has_points, bool first_pass) {
  RowProgress pass_progress(progress, stage, g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<SurfacePoint> pts;
    for (int x = 0; x < g.width; ++x) {
      const size_t t = size_t(y) * g.width + x;
      if (!first_pass && !has_points[t]) continue;
      const auto [to_a, to_b] = to(t);
      int first;
      tracer.trace_halves(x, y, a[t].n, to_a, b[t].n, to_b, pts, first);
      if (!pts.empty()) has_points[t] = 1;
    }
    pass_progress.row_done();
  });
}

// The state of the map after a pass: mean rays per texel with surface points, and the map's
// estimated RMS standard error sqrt(mean(se^2)) over them (as write_maps reports it).
// `state(t)` gives texel t's state.
template <class State>
std::pair<double, double> convergence_point(size_t texels, State state, const std::vector<uint8_t>& has_points) {
  double rays = 0, se2 = 0;
  size_t tex = 0;
  for (size_t t = 0; t < texels; ++t) {
    const TexelState ts = state(t);
    if (!has_points[t] || ts.n <= 0) continue;
    const double se = standard_error(ts);
    rays += ts.n, se2 += se * se, ++tex;
  }
  return tex ? std::pair{rays / double(tex), std::sqrt(se2 / double(tex))} : std::pair{0.0, 0.0};
}
std::pair<double, double> convergence_point(const std::vector<TexelState>& state,
                                            const std::vector<uint8_t>& has_points) {
  return convergence_point(state.size(), [&](size_t t) { return state[t]; }, has_points);
}

// --target-error: each texel's ray count for pass 2, from the largest pilot variance of its 3x3
// neighbourhood (AO varies smoothly across texels).
std::vector<int> adaptive_counts(const GBuffer& g, const std::vector<TexelState>& state,
                                 const std::vector<uint8_t>& has_points, const OcclusionSettings& st, int min_n,
                                 int max_n) {
  std::vector<float> pilot(state.size(), 0.0f);
  for (size_t t = 0; t < state.size(); ++t)
    if (has_points[t]) pilot[t] = float(sq(standard_error(state[t])) * state[t].n);
  const std::vector<float> var = neighbourhood_max(pilot, has_points, g.width, g.height);
  return rays_for_texel_error(var, has_points, st.target_error, min_n, max_n);
}

// Pass 2 (and later): every texel with points continues its sequence (its rays so far in the
// tracer's `state`) up to its count.
void adaptive_pass(const AoTracer& tracer, const GBuffer& g, const std::vector<uint8_t>& has_points,
                   const std::vector<int>& counts, const std::vector<TexelState>& state, const ProgressFn& progress) {
  RowProgress adaptive_progress(progress, "ao adaptive", g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<SurfacePoint> pts;
    for (int x = 0; x < g.width; ++x) {
      size_t t = size_t(y) * g.width + x;
      int first;
      if (has_points[t] && counts[t] > state[t].n) tracer.trace(x, y, state[t].n, counts[t], pts, first);
    }
    adaptive_progress.row_done();
  });
}

// The AO, error and bent-normal texels from the states; the maps' statistics (without seconds).
MapStats write_maps(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                    const PrimaryTrace& tr, const std::vector<TexelState>& state,
                    const std::vector<uint8_t>& has_points, OcclusionMaps& om) {
  struct RowStats {
    size_t rays = 0, texels = 0, misses = 0;
    int max_n = 0;
    double se2 = 0;
  };
  std::vector<RowStats> rows(g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    RowStats& rs = rows[y];
    for (int x = 0; x < g.width; ++x) {
      size_t texel = size_t(y) * g.width + x;
      size_t base = texel * g.samples_per_texel;
      int first = -1;
      for (int s = 0; s < g.samples_per_texel && first < 0; ++s)
        if (g.samples[base + s].covered()) first = s;
      if (first < 0) continue;
      if (!has_points[texel]) {
        ++rs.misses;  // no high surface here: left to the padding (0 where it cannot reach)
        continue;
      }
      const TexelState& ts = state[texel];
      double se = standard_error(ts);
      *om.ao.map.image.at(x, y) = float(ts.sum / ts.n);
      *om.error.image.at(x, y) = float(se);
      const Object& lo = low.objects[g.samples[base + first].object];
      Vec3 b = ts.bent_sum();
      if (b == Vec3{}) {
        std::vector<SurfacePoint> pts;
        int f;
        texel_surfaces(surface, scene, g, tr, x, y, pts, f);
        b = pts[0].n;
      }
      encode_unit(world_to_object_normal(lo, b), om.bent.map.image.at(x, y));
      om.ao.filled[texel] = 1;
      rs.rays += size_t(ts.n);
      rs.texels += 1;
      rs.max_n = std::max(rs.max_n, ts.n);
      rs.se2 += se * se;
    }
  });
  MapStats s;
  size_t tex = 0;
  double se2 = 0;
  for (const RowStats& r : rows) {
    s.rays += r.rays, s.misses += r.misses, s.samples_max = std::max(s.samples_max, r.max_n);
    tex += r.texels, se2 += r.se2;
  }
  s.samples_mean = tex ? double(s.rays) / tex : 0;
  s.rms_error = tex ? std::sqrt(se2 / tex) : 0;
  return s;
}

// The ao, bent-normal and ao-error maps of g's size, nothing filled.
OcclusionMaps empty_maps(const GBuffer& g) {
  OcclusionMaps om;
  om.ao.map = {"ao", Image(g.width, g.height, 1), PixelType::UInt16, ".png", true, {}};
  om.bent.map = {"bent-normal", Image(g.width, g.height, 3), PixelType::UInt16, ".png", true, {}};
  om.error = {"ao-error", Image(g.width, g.height, 1), PixelType::Float, ".exr", false, {}};
  om.ao.filled.assign(size_t(g.width) * g.height, 0);
  return om;
}

// What a denoised AO bake filters with, empty: the first pass fills each texel's surface
// point and object (AoTracer::set_guide), the rounds its variance.
DenoiseGuide empty_guide(const GBuffer& g) {
  const size_t texels = size_t(g.width) * g.height;
  DenoiseGuide guide;
  guide.width = g.width, guide.height = g.height;
  guide.position.assign(texels, Vec3{}), guide.normal.assign(texels, Vec3{}), guide.object.assign(texels, -1);
  return guide;
}

// The halves a and b denoised: the filtered mean of the two, and the RMS error over the guide's
// texels before (of the plain mean, |A - B| / 2) and after (|D(A) - D(B)| / 2, each half filtered
// with twice the mean's variance).
struct DenoisedAo {
  std::vector<float> ao;
  double before = 0, after = 0;
};
DenoisedAo denoise_halves(const std::vector<TexelState>& a, const std::vector<TexelState>& b, const DenoiseGuide& guide) {
  const size_t texels = a.size();
  std::vector<float> mean(texels, 0.0f), ha(texels, 0.0f), hb(texels, 0.0f), var(texels, 0.0f);
  for (size_t t = 0; t < texels; ++t) {
    if (guide.object[t] < 0) continue;
    ha[t] = a[t].sum / float(a[t].n), hb[t] = b[t].sum / float(b[t].n);
    mean[t] = (a[t].sum + b[t].sum) / float(a[t].n + b[t].n);
    var[t] = 0.25f * (ha[t] - hb[t]) * (ha[t] - hb[t]);
  }
  const std::vector<float> variance = blur_within_objects(var, guide);
  auto rms_half = [&](const std::vector<float>& x, const std::vector<float>& y) {
    double sum2 = 0;
    size_t n = 0;
    for (size_t t = 0; t < texels; ++t)
      if (guide.object[t] >= 0) sum2 += 0.25 * (double(x[t]) - y[t]) * (double(x[t]) - y[t]), ++n;
    return n ? std::sqrt(sum2 / double(n)) : 0.0;
  };
  DenoisedAo out;
  out.before = rms_half(ha, hb);
  // Three levels (steps of 1, 2 and 4 texels) rather than the filter's five: on both golden
  // pairs, at 32, 64 and 128 rays, the wider levels added more bias than they took noise
  // (against Cycles' 1024 samples, 64 rays: bunny 0.00613 -> 0.00602, character 0.01145 ->
  // 0.01136), and they cost two fifths of the filter's time.
  DenoiseOptions options;
  options.levels = 3;
  std::vector<float> half_variance = variance;
  for (float& v : half_variance) v *= 2;
  std::vector<std::vector<float>> d = denoise_signals(
      {{&mean, 1, &mean, &variance}, {&ha, 1, &ha, &half_variance}, {&hb, 1, &hb, &half_variance}}, guide, options);
  out.ao = std::move(d[0]);
  out.after = rms_half(d[1], d[2]);
  return out;
}

// A texel's state of both halves together.
TexelState summed(const TexelState& a, const TexelState& b) {
  TexelState s{a.sum + b.sum, a.n + b.n};
  for (int c = 0; c < 3; ++c) s.bent[c] = a.bent[c] + b.bent[c];
  return s;
}

// The states of both halves summed, per texel.
void add_halves(const std::vector<TexelState>& a, const std::vector<TexelState>& b, std::vector<TexelState>& sum) {
  for (size_t t = 0; t < a.size(); ++t) sum[t] = summed(a[t], b[t]);
}

// What a bake in two halves under independent seeds holds (--denoise, --target-rmse): both
// halves' states and their sum, the texels with surface points, and the tracer of both, whose
// footprint grid is that of the most rays a half may take (max_n total), the same in every pass.
struct Halves {
  // keep_sum: `sum` is kept after every pass; else it stays empty (the denoised bake sums the
  // halves once, at the end: one image-sized array fewer to allocate and touch).
  Halves(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g, const PrimaryTrace& tr,
         const OcclusionSettings& st, int uv_set, int max_n, GridOrder order, bool keep_sum = true)
      : g(g), texels(size_t(g.width) * g.height), a(texels), b(texels), sum(keep_sum ? texels : 0),
        has_points(texels, 0), keep_sum(keep_sum),
        tracer(surface, scene, g, tr, st.distance > 0 ? st.distance : INFINITY, a, st.seed, &low, uv_set, st.footprint,
               max_n - max_n / 2, order) {
    tracer.set_second_half(b, second_half_seed(st.seed));
  }
  Halves(const Halves&) = delete;

  // Both halves continue: texel t's up to to(t) = {first's count, second's}; then their sum.
  template <class To>
  void pass(To to, const std::string& stage, const ProgressFn& progress, bool first_pass) {
    halves_pass(tracer, g, a, b, to, stage, progress, has_points, first_pass);
    if (keep_sum) add_halves(a, b, sum);
  }

  const GBuffer& g;
  const size_t texels;
  std::vector<TexelState> a, b, sum;
  std::vector<uint8_t> has_points;
  const bool keep_sum;
  AoTracer tracer;
};

// A target error the bake stopped short of, at max_n rays, as the ao map's warning.
void warn_target_missed(OcclusionMaps& om, const OcclusionSettings& st, int max_n, double estimate, const char* after) {
  char line[200];
  std::snprintf(line, sizeof line, "ao: target RMS error %g not reached at max samples %d: estimated %.5f%s",
                st.target_rmse, max_n, estimate, after);
  om.ao.map.warnings.push_back(line);
}

// --denoise: the rays of every texel in two halves under independent seeds, traced as two
// sequences (AoTracer), the maps written from their summed states, and the ao map denoised with
// the texels' surface points as guide and the halves' difference as its noise (light_denoise.cpp
// does the same for light maps). With target_rmse, in rounds: from min_samples on, both halves
// continue their sequences until the denoised map's estimated error is below the target (or
// max_samples is reached), each round's count predicted from the last ones
// (next_round_samples).
OcclusionMaps bake_denoised(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                            const PrimaryTrace& tr, const OcclusionSettings& st, const ProgressFn& progress,
                            int uv_set) {
  OcclusionMaps om = empty_maps(g);
  const bool target = st.target_rmse > 0;
  const int max_n = target ? std::max(2, st.max_samples) : st.samples;
  int n = target ? std::clamp(st.min_samples + (st.min_samples & 1), 2, max_n) : st.samples;
  Halves h(surface, scene, low, g, tr, st, uv_set, max_n, target ? GridOrder::Prefixes : GridOrder::Rows, false);
  DenoiseFigures d;
  d.seeds[0] = st.seed, d.seeds[1] = second_half_seed(st.seed);
  DenoiseGuide guide = empty_guide(g);
  h.tracer.set_guide(&guide);
  DenoisedAo dn;
  std::vector<std::pair<double, double>> convergence;
  for (int round = 1;; ++round) {
    const std::string stage = target ? "ao round " + std::to_string(round) : "ao";
    h.pass([&](size_t) { return std::pair{n - n / 2, n / 2}; }, stage, progress, round == 1);
    h.tracer.set_guide(nullptr);  // filled by the first pass, which visits every texel
    d.samples[0] = n - n / 2, d.samples[1] = n / 2;
    convergence.push_back(
        convergence_point(h.texels, [&](size_t t) { return summed(h.a[t], h.b[t]); }, h.has_points));
    Stopwatch timer;
    if (progress) progress("ao denoise", 0.0);
    dn = denoise_halves(h.a, h.b, guide);
    if (progress) progress("ao denoise", 1.0);
    d.seconds += timer.seconds();
    if (target) d.rounds.push_back({n, dn.after});
    if (!target || dn.after <= st.target_rmse || n >= max_n) break;
    n = next_round_samples(d.rounds, st.target_rmse, max_n);
  }
  d.rms_error_before = dn.before, d.rms_error_after = dn.after;
  if (target && dn.after > st.target_rmse) warn_target_missed(om, st, max_n, dn.after, " after denoising");
  for (size_t t = 0; t < h.texels; ++t) h.a[t] = summed(h.a[t], h.b[t]);  // the halves are done with
  MapStats s = write_maps(surface, scene, low, g, tr, h.a, h.has_points, om);
  for (size_t t = 0; t < h.texels; ++t)
    if (guide.object[t] >= 0) om.ao.map.image.pixels[t] = std::clamp(dn.ao[t], 0.0f, 1.0f);
  s.denoise = d;
  s.convergence = std::move(convergence);
  om.ao.stats = s;
  om.bent.stats = s;
  om.bent.stats.denoise.reset();  // bent normals are the halves' mean, not filtered
  om.bent.filled = om.ao.filled;
  return om;
}

// The RMS error of the halves' mean over the texels with points, from their difference.
double halves_rmse(const std::vector<TexelState>& a, const std::vector<TexelState>& b,
                   const std::vector<uint8_t>& has_points) {
  double sum2 = 0;
  size_t n = 0;
  for (size_t t = 0; t < a.size(); ++t) {
    if (!has_points[t] || a[t].n <= 0 || b[t].n <= 0) continue;
    const double d = 0.5 * (double(a[t].sum) / a[t].n - double(b[t].sum) / b[t].n);
    sum2 += d * d, ++n;
  }
  return n ? std::sqrt(sum2 / double(n)) : 0.0;
}

// --target-rmse without --denoise, in two halves under independent seeds whose difference
// estimates the map's error as it is (each texel's own sample variance overstates the error of
// stratified rays 2.5-3x on the golden bunny, so a target judged by it bought rays it did not
// need). Every texel first takes min_samples (half each, in two steps), then passes continue
// both halves' sequences up to the texel's Neyman-allocation count (counts_for_halves_target:
// the variances' prediction corrected to the halves' error and how fast it falls); another
// pass follows while the halves' estimate misses the target, at most four.
// The map is the halves' sum.
OcclusionMaps bake_to_target(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                             const PrimaryTrace& tr, const OcclusionSettings& st, const ProgressFn& progress,
                             int uv_set) {
  OcclusionMaps om = empty_maps(g);
  const int max_n = std::max(2, st.max_samples), min_n = std::clamp(st.min_samples, 2, max_n);
  Halves h(surface, scene, low, g, tr, st, uv_set, max_n, GridOrder::Prefixes);
  std::vector<std::pair<double, double>> passes, convergence;
  auto measure = [&] {
    convergence.push_back(convergence_point(h.sum, h.has_points));
    passes.push_back({convergence.back().first, halves_rmse(h.a, h.b, h.has_points)});
  };
  // The pilot in two steps, so that the first pass knows how fast the error falls.
  const int first = std::max(1, min_n / 4);
  h.pass([&](size_t) { return std::pair{first, first}; }, "ao pilot", progress, true);
  measure();
  h.pass([&](size_t) { return std::pair{min_n - min_n / 2, min_n / 2}; }, "ao pilot", progress, false);
  for (int pass = 0;; ++pass) {
    measure();
    if (passes.back().second <= st.target_rmse || pass == 4) break;
    std::vector<float> var(h.texels, 0.0f);
    std::vector<int> taken(h.texels, 0);
    for (size_t t = 0; t < h.texels; ++t)
      if (h.has_points[t])
        var[t] = float(sq(standard_error(h.sum[t])) * h.sum[t].n), taken[t] = h.sum[t].n;
    // Aimed 10 % below the target: a pass that ends just short costs another.
    const std::vector<int> counts =
        counts_for_halves_target(var, neighbourhood_max(var, h.has_points, g.width, g.height), h.has_points,
                                 0.9 * st.target_rmse, min_n, max_n, taken, passes, convergence.back().second);
    bool grows = false;
    for (size_t t = 0; t < h.texels && !grows; ++t) grows = h.has_points[t] && counts[t] > taken[t];
    if (!grows) break;  // every texel at max_samples, or already where the allocation puts it
    h.pass([&](size_t t) { return std::pair{counts[t] - counts[t] / 2, counts[t] / 2}; }, "ao adaptive", progress,
           false);
  }
  if (passes.back().second > st.target_rmse) warn_target_missed(om, st, max_n, passes.back().second, "");
  MapStats s = write_maps(surface, scene, low, g, tr, h.sum, h.has_points, om);
  s.convergence = std::move(convergence);
  s.target_passes = std::move(passes);
  om.ao.stats = s;
  om.bent.stats = s;
  om.bent.filled = om.ao.filled;
  return om;
}

}  // namespace

OcclusionMaps bake_occlusion(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                             const PrimaryTrace& tr, const OcclusionSettings& st, const ProgressFn& progress,
                             int uv_set) {
  Stopwatch timer;
  if (st.denoise || st.target_rmse > 0) {  // in two halves
    OcclusionMaps dn = st.denoise ? bake_denoised(surface, scene, low, g, tr, st, progress, uv_set)
                                  : bake_to_target(surface, scene, low, g, tr, st, progress, uv_set);
    dn.ao.stats.seconds = dn.bent.stats.seconds = timer.seconds();
    return dn;
  }
  OcclusionMaps om = empty_maps(g);
  const size_t texels = size_t(g.width) * g.height;
  const double tfar = st.distance > 0 ? st.distance : INFINITY;
  const bool adaptive = st.target_error > 0;
  const int min_n = adaptive ? std::max(1, std::min(st.min_samples, st.max_samples)) : st.samples;
  const int max_n = adaptive ? std::max(1, st.max_samples) : st.samples;
  std::vector<TexelState> state(texels);
  std::vector<uint8_t> has_points(texels, 0);
  const AoTracer tracer(surface, scene, g, tr, tfar, state, st.seed, &low, uv_set, st.footprint, max_n,
                        max_n > min_n ? GridOrder::Prefixes : GridOrder::Rows);
  uniform_pass(tracer, g, 0, min_n, adaptive ? "ao pilot" : "ao", progress, has_points);
  std::vector<std::pair<double, double>> convergence{convergence_point(state, has_points)};
  if (adaptive && max_n > min_n) {
    adaptive_pass(tracer, g, has_points, adaptive_counts(g, state, has_points, st, min_n, max_n), state, progress);
    convergence.push_back(convergence_point(state, has_points));
  }

  MapStats s = write_maps(surface, scene, low, g, tr, state, has_points, om);
  s.convergence = std::move(convergence);
  s.seconds = timer.seconds();
  om.ao.stats = s;
  om.bent.stats = s;
  om.bent.filled = om.ao.filled;
  return om;
}

RayMap bake_thickness(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr,
                      const OcclusionSettings& st) {
  Stopwatch timer;
  RayMap rm;
  rm.map = {"thickness", Image(g.width, g.height, 1), PixelType::UInt16, ".png", true, {}};
  rm.filled.assign(size_t(g.width) * g.height, 0);
  const double eps = scene.epsilon();
  const double dist = st.distance > 0 ? st.distance : scene.bounds().diagonal();
  const int samples = std::max(1, st.samples);
  std::vector<size_t> row_rays(g.height, 0), row_texels(g.height, 0), row_misses(g.height, 0);
  std::vector<double> row_se2(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<SurfacePoint> pts;
    Ray rays[16];
    Hit hits[16];
    for (int x = 0; x < g.width; ++x) {
      int first;
      texel_surfaces(surface, scene, g, tr, x, y, pts, first);
      if (first < 0) continue;
      size_t texel = size_t(y) * g.width + x;
      if (pts.empty()) {
        ++row_misses[y];
        continue;
      }
      const uint32_t m = uint32_t(pts.size());
      const uint32_t seed = hash32(uint32_t(g.image_texel(x, y)) ^ 0x27d4eb2fU);
      double sum = 0, sum2 = 0;
      for (int n = 0; n < samples; n += 16) {
        int batch = std::min(16, samples - n);
        for (int k = 0; k < batch; ++k) {
          uint32_t j = uint32_t(n + k), p = j % m;
          Vec3 d = to_world(cosine_hemisphere(sobol_owen_2d(j / m, hash_combine(seed, p))), -pts[p].n);
          rays[k] = {pts[p].p - pts[p].ng * eps, d, 0.0, dist, tr.mask_of(g.samples[texel * g.samples_per_texel + first].object)};
        }
        scene.intersect(rays, hits, size_t(batch), false);
        for (int k = 0; k < batch; ++k) {
          double v = hits[k].hit() ? std::min(double(hits[k].t), dist) / dist : 1.0;
          sum += v, sum2 += v * v;
        }
      }
      double mean = sum / samples;
      double var = samples > 1 ? std::max(0.0, (sum2 - samples * mean * mean) / (samples - 1)) : 0.0;
      *rm.map.image.at(x, y) = float(mean);
      rm.filled[texel] = 1;
      row_rays[y] += size_t(samples);
      row_texels[y] += 1;
      row_se2[y] += var / samples;
    }
  });
  size_t tex = 0;
  double se2 = 0;
  for (int y = 0; y < g.height; ++y)
    rm.stats.rays += row_rays[y], rm.stats.misses += row_misses[y], tex += row_texels[y], se2 += row_se2[y];
  rm.stats.samples_mean = tex ? double(rm.stats.rays) / tex : 0;
  rm.stats.samples_max = tex ? samples : 0;
  rm.stats.rms_error = tex ? std::sqrt(se2 / tex) : 0;
  rm.stats.seconds = timer.seconds();
  return rm;
}

}  // namespace kiln::detail
