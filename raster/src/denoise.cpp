// The edge-aware à-trous filter (see denoise.h). Written here rather than taken from a library:
// the denoisers packaged for Debian (OpenImageDenoise is not) filter camera images, not texels
// whose neighbours are decided by a G-buffer.
#include "kiln/raster/denoise.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include "kiln/mesh/error.h"
#include "seam_partners.h"

namespace kiln {

namespace {

constexpr float kDrop = 16;  // taps whose exponent passes this (e^-16) are dropped
constexpr double kKernel[5] = {1.0 / 16, 1.0 / 4, 3.0 / 8, 1.0 / 4, 1.0 / 16};  // B3 spline

// k when p = 2^k (the default 64: x^p by six products), else -1 (std::pow).
int squarings_of(double p) {
  for (int k = 0; k <= 10; ++k)
    if (p == double(1 << k)) return k;
  return -1;
}

}  // namespace

double texel_world_size(const DenoiseGuide& g) {
  std::vector<double> d;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x + 1 < g.width; ++x) {
      size_t i = size_t(y) * g.width + x;
      if (g.object[i] >= 0 && g.object[i] == g.object[i + 1]) d.push_back(length(g.position[i + 1] - g.position[i]));
    }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

std::vector<float> blur_within_objects(const std::vector<float>& v, const DenoiseGuide& g) {
  std::vector<float> out(v.size(), 0.0f);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const size_t p = size_t(y) * g.width + x;
      if (g.object[p] < 0) continue;
      double s = 0;
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= g.width || qy >= g.height) continue;
          const size_t q = size_t(qy) * g.width + qx;
          if (g.object[q] == g.object[p]) s += v[q], ++n;
        }
      out[p] = float(s / n);
    }
  return out;
}


namespace {

// The guide in rows of floats, for a tap loop the compiler vectorizes. Positions are taken
// relative to their bounding box's centre: a float then keeps the offset between neighbours
// to 24 bits of the model's size, however far from the origin the model lies.
struct FloatGuide {
  std::vector<float> px, py, pz, nx, ny, nz;
  explicit FloatGuide(const DenoiseGuide& g) {
    const size_t n = g.position.size();
    Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; ++i)
      if (g.object[i] >= 0) lo = min(lo, g.position[i]), hi = max(hi, g.position[i]);
    const Vec3 c = lo.x <= hi.x ? (lo + hi) * 0.5 : Vec3{0, 0, 0};
    for (std::vector<float>* v : {&px, &py, &pz, &nx, &ny, &nz}) v->resize(n);
    for (size_t i = 0; i < n; ++i) {
      if (g.object[i] < 0) continue;
      const Vec3 q = g.position[i] - c;
      px[i] = float(q.x), py[i] = float(q.y), pz[i] = float(q.z);
      nx[i] = float(g.normal[i].x), ny[i] = float(g.normal[i].y), nz[i] = float(g.normal[i].z);
    }
  }
};

// e^-e for e in [0, 17], branch-free (std::exp is a call, which keeps the loop scalar): 2^t with
// t = -e log2(e) split into round(t) and a remainder in [-1/2, 1/2], whose power of two is its
// Taylor series to the 6th term (relative error below 3e-6, far inside what a weight needs).
inline float exp_neg(float e) {
  const float t = -e * 1.44269504f;
  const int i = int(t + 32.5f) - 32;  // round(t) for t > -32
  const float f = (t - float(i)) * 0.693147181f;
  const float p = 1 + f * (1 + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 + f * (1.0f / 720))))));
  return p * std::bit_cast<float>(int32_t(uint32_t(i + 127) << 23));
}

// One tap along a row: texel p = row + x against q = qrow + x.
struct TapRow {
  const int32_t* obj;
  const FloatGuide& f;
  size_t row, qrow;
  float inv_p, k, normal_power;
};

// The tap's guide weight k e^-d (n.n')^power per texel of the row (0 for texels of other
// objects, uncovered ones, and taps whose position exponent d already drops them), and d.
// Compiled per normal power (by Squarings products, the default 64 = 2^6, or by std::pow) so
// that the loop has no branch and vectorizes.
template <int Squarings>
__attribute__((always_inline)) inline void guide_weights(const TapRow& t, int x0, int x1, float* __restrict w,
                                                         float* __restrict d) {
  // Raw pointers, so that the stores cannot alias the vectors' own pointers.
  const float *__restrict px = t.f.px.data(), *__restrict py = t.f.py.data(), *__restrict pz = t.f.pz.data();
  const float *__restrict nx = t.f.nx.data(), *__restrict ny = t.f.ny.data(), *__restrict nz = t.f.nz.data();
  const int32_t* __restrict obj = t.obj;
  const size_t row = t.row, qrow = t.qrow;
  const float inv_p = t.inv_p, k = t.k;
  for (int x = x0; x < x1; ++x) {
    const size_t p = row + x, q = qrow + x;
    const float ddx = px[q] - px[p], ddy = py[q] - py[p], ddz = pz[q] - pz[p];
    const float e = (ddx * ddx + ddy * ddy + ddz * ddz) * inv_p;
    float cn = std::max(0.0f, nx[p] * nx[q] + ny[p] * ny[q] + nz[p] * nz[q]);
    if constexpr (Squarings >= 0) {
      for (int s = 0; s < Squarings; ++s) cn *= cn;
    } else {
      cn = float(std::pow(double(cn), double(t.normal_power)));
    }
    const bool keep = (obj[p] >= 0) & (obj[q] == obj[p]) & (e <= kDrop);
    const float weight = k * exp_neg(std::min(e, kDrop + 1)) * cn;
    w[x] = keep ? weight : 0.0f;
    d[x] = e;
  }
}

// The loops below are also compiled for AVX2, chosen at load time where the CPU has it (eight
// lanes instead of SSE2's four; no FMA, so both give the same bytes).
__attribute__((target_clones("avx2", "default"))) void guide_weights_64(const TapRow& t, int x0, int x1, float* w,
                                                                       float* d) {
  guide_weights<6>(t, x0, x1, w, d);
}

// One signal's weights for the tap: the guide's, times the value term e^-v with
// v = (l_q - l_p)^2 / (sigma^2 (var_p + var_q)); dropped where d + v passes kDrop.
__attribute__((target_clones("avx2", "default"))) void value_weights(const float* __restrict gw, const float* __restrict d, const float* __restrict lum,
                   const float* __restrict var, size_t row, size_t qrow, float vs2, int x0, int x1,
                   float* __restrict w) {
  for (int x = x0; x < x1; ++x) {
    const size_t p = row + x, q = qrow + x;
    const float dl = lum[q] - lum[p];
    const float v = dl * dl / (vs2 * (var[p] + var[q]) + 1e-30f);
    const float weight = gw[x] * exp_neg(std::min(v, kDrop + 1));
    w[x] = d[x] + v <= kDrop ? weight : 0.0f;
  }
}

// A seam partner's guide weight (seam_partners.h): the kernel's weight of a tap beside the
// centre, with the position and normal terms of any tap; 0 where the position term drops it.
constexpr float kSeamKernel = float(3.0 / 8 * 1.0 / 4);
float seam_weight(const FloatGuide& f, size_t p, size_t q, float inv_p, float normal_power, int squarings, float& e) {
  const float ddx = f.px[q] - f.px[p], ddy = f.py[q] - f.py[p], ddz = f.pz[q] - f.pz[p];
  e = (ddx * ddx + ddy * ddy + ddz * ddz) * inv_p;
  if (e > kDrop) return 0;
  float cn = std::max(0.0f, f.nx[p] * f.nx[q] + f.ny[p] * f.ny[q] + f.nz[p] * f.nz[q]);
  if (squarings >= 0)
    for (int s = 0; s < squarings; ++s) cn *= cn;
  else
    cn = float(std::pow(double(cn), double(normal_power)));
  return kSeamKernel * exp_neg(e) * cn;
}

// One tap's weights w added into a row's sums: weights, luminance, variance (when valued) and
// single-channel values.
__attribute__((target_clones("avx2", "default"))) void accumulate(const float* __restrict w, const float* __restrict lum,
                                                                 const float* __restrict var, const float* __restrict cur,
                                                                 size_t qrow, int x0, int x1, float* __restrict ws,
                                                                 float* __restrict ls, float* __restrict vs,
                                                                 float* __restrict sm) {
  for (int x = x0; x < x1; ++x) ws[x] += w[x], ls[x] += w[x] * lum[qrow + x];
  if (var)
    for (int x = x0; x < x1; ++x) vs[x] += w[x] * w[x] * var[qrow + x];
  if (cur)
    for (int x = x0; x < x1; ++x) sm[x] += w[x] * cur[qrow + x];
}

// A signal while it is filtered: its values, luminance and variance at the current level and
// the next, and the row's sums.
struct SignalState {
  int channels;
  bool valued;
  // One channel that is its own luminance (AO, a half's luminance): lum and lum_next stay empty
  // and the values stand in for them, which saves two image-sized arrays and their zeroing.
  bool lum_is_values;
  std::vector<float> cur, next, lum, lum_next, var, var_next;
  const float* luminance() const { return lum_is_values ? cur.data() : lum.data(); }
};

void copy_row(SignalState& s, size_t row, int W) {
  const size_t C = size_t(s.channels);
  std::copy_n(s.cur.begin() + long(row * C), size_t(W) * C, s.next.begin() + long(row * C));
  if (!s.lum_is_values) std::copy_n(s.lum.begin() + long(row), W, s.lum_next.begin() + long(row));
  if (s.valued) std::copy_n(s.var.begin() + long(row), W, s.var_next.begin() + long(row));
}

}  // namespace

std::vector<std::vector<float>> denoise_signals(const std::vector<DenoiseSignal>& signals, const DenoiseGuide& g,
                                                const DenoiseOptions& o) {
  const size_t n = size_t(g.width) * g.height;
  const std::string size = std::to_string(g.width) + "x" + std::to_string(g.height) + " texels";
  if (g.position.size() != n || g.normal.size() != n || g.object.size() != n)
    throw Error("denoise: the guide must be " + size);
  std::vector<SignalState> state;
  for (const DenoiseSignal& sg : signals) {
    if (!sg.values || !sg.luminance || sg.channels < 1 || sg.values->size() != n * size_t(sg.channels) ||
        sg.luminance->size() != n || (sg.variance && !sg.variance->empty() && sg.variance->size() != n))
      throw Error("denoise: the values, luminance and variance must all be " + size);
    const bool alias = sg.luminance == sg.values && sg.channels == 1;
    SignalState st{sg.channels, sg.variance && !sg.variance->empty(), alias, *sg.values, {}, {}, {}, {}, {}};
    st.next.resize(st.cur.size());
    if (!alias) st.lum = *sg.luminance, st.lum_next.resize(n);
    if (st.valued) st.var = *sg.variance, st.var_next.resize(n);
    state.push_back(std::move(st));
  }
  const double texel = texel_world_size(g);
  const FloatGuide f(g);
  const detail::SeamPartners seams = o.seams ? detail::seam_partners(g, texel) : detail::SeamPartners{};
  const int32_t* obj = g.object.data();
  const int W = g.width;
  const int squarings = squarings_of(o.normal_power);
  const float vs2 = float(o.value_sigma * o.value_sigma);
  for (int level = 0; level < o.levels; ++level) {
    const int step = 1 << level;
    const double sp = o.position_sigma * step * texel;
    const float inv_p = float(sp > 0 ? 1 / (2 * sp * sp) : 0);
    tbb::parallel_for(0, g.height, [&](int y) {
      const size_t row = size_t(y) * W;
      if (std::all_of(obj + row, obj + row + W, [](int32_t id) { return id < 0; })) {
        for (SignalState& s : state) copy_row(s, row, W);
        return;
      }
      // Per signal and texel of the row: the summed weights, weighted values, luminance and
      // variance.
      const size_t S = state.size();
      std::vector<float> gw(W), d(W), w(W);
      std::vector<std::vector<float>> wsum(S, std::vector<float>(W, 0.0f)), lsum = wsum, vsum = wsum, sum(S);
      for (size_t i = 0; i < S; ++i)
        if (!state[i].lum_is_values) sum[i].assign(size_t(W) * state[i].channels, 0.0f);
      for (int dy = -2; dy <= 2; ++dy) {
        const int qy = y + dy * step;
        if (qy < 0 || qy >= g.height) continue;
        for (int dx = -2; dx <= 2; ++dx) {
          const int off = dx * step;
          const int x0 = std::max(0, -off), x1 = std::min(W, W - off);
          const size_t qrow = size_t(qy) * W + off;  // q = qrow + x
          const float k = float(kKernel[dx + 2] * kKernel[dy + 2]);
          const bool centre = dx == 0 && dy == 0;
          if (centre) {
            // The texel itself: the kernel's weight alone.
            for (int x = x0; x < x1; ++x) gw[x] = obj[row + x] >= 0 ? k : 0.0f;
          } else {
            const TapRow t{obj, f, row, qrow, inv_p, k, float(o.normal_power)};
            if (squarings == 6) guide_weights_64(t, x0, x1, gw.data(), d.data());
            else guide_weights<-1>(t, x0, x1, gw.data(), d.data());
          }
          for (size_t i = 0; i < S; ++i) {
            SignalState& s = state[i];
            const float* wi = gw.data();
            if (s.valued && !centre) {
              value_weights(gw.data(), d.data(), s.luminance(), s.var.data(), row, qrow, vs2, x0, x1, w.data());
              wi = w.data();
            }
            const size_t C = size_t(s.channels);
            float* sm = sum[i].data();
            const float* cur = s.cur.data();
            accumulate(wi, s.luminance(), s.valued ? s.var.data() : nullptr, C == 1 && !s.lum_is_values ? cur : nullptr,
                       qrow, x0, x1, wsum[i].data(), lsum[i].data(), vsum[i].data(), sm);
            if (C > 1)
              for (int x = x0; x < x1; ++x)
                for (size_t c = 0; c < C; ++c) sm[size_t(x) * C + c] += wi[x] * cur[(qrow + x) * C + c];
          }
        }
      }
      // Seam partners lie about a texel away, the first level's spacing; at the coarser levels
      // they would be as close as the texel's own value is, and weighed as a neighbour they
      // took weight from the independent taps (a plane cut by a seam: its border's error rose
      // 1.7x at five levels). Carrying each level's taps across the seam is not done.
      if (!seams.empty() && level == 0)
        for (int x = 0; x < W; ++x) {
          const size_t p = row + x;
          for (uint32_t j = seams.start[p]; j < seams.start[p + 1]; ++j) {
            const size_t q = seams.index[j];
            float e = 0;
            const float gq = seam_weight(f, p, q, inv_p, float(o.normal_power), squarings, e);
            if (!(gq > 0)) continue;
            for (size_t i = 0; i < S; ++i) {
              SignalState& s = state[i];
              float w = gq;
              if (s.valued) {
                const float* lum = s.luminance();
                const float dl = lum[q] - lum[p];
                const float v = dl * dl / (vs2 * (s.var[p] + s.var[q]) + 1e-30f);
                if (e + v > kDrop) continue;
                w *= exp_neg(v);
              }
              wsum[i][x] += w, lsum[i][x] += w * s.luminance()[q];
              if (s.valued) vsum[i][x] += w * w * s.var[q];
              const size_t C = size_t(s.channels);
              if (!s.lum_is_values)
                for (size_t c = 0; c < C; ++c) sum[i][size_t(x) * C + c] += w * s.cur[q * C + c];
            }
          }
        }
      for (size_t i = 0; i < S; ++i) {
        SignalState& s = state[i];
        const size_t C = size_t(s.channels);
        for (int x = 0; x < W; ++x) {
          const size_t p = row + x;
          if (obj[p] < 0) {
            for (size_t c = 0; c < C; ++c) s.next[p * C + c] = s.cur[p * C + c];
            if (!s.lum_is_values) s.lum_next[p] = s.lum[p];
            if (s.valued) s.var_next[p] = s.var[p];
            continue;
          }
          if (s.lum_is_values) {
            s.next[p] = lsum[i][x] / wsum[i][x];
          } else {
            for (size_t c = 0; c < C; ++c) s.next[p * C + c] = sum[i][size_t(x) * C + c] / wsum[i][x];
            s.lum_next[p] = lsum[i][x] / wsum[i][x];
          }
          if (s.valued) s.var_next[p] = vsum[i][x] / (wsum[i][x] * wsum[i][x]);
        }
      }
    });
    for (SignalState& s : state) {
      std::swap(s.cur, s.next);
      std::swap(s.lum, s.lum_next);
      std::swap(s.var, s.var_next);
    }
  }
  std::vector<std::vector<float>> out;
  for (SignalState& s : state) out.push_back(std::move(s.cur));
  return out;
}

std::vector<float> denoise(const std::vector<float>& values, int channels, const std::vector<float>& luminance,
                           const DenoiseGuide& g, const DenoiseOptions& o) {
  return std::move(denoise_signals({{&values, channels, &luminance, &g.variance}}, g, o)[0]);
}

}  // namespace kiln
