// Texture transfer through surface correspondences (see transfer.h).
#include "kiln/raster/transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// The hit's UV in `uv_set` of its source triangle.
Vec2 hit_uv(const Model& source, const SurfaceHit& s, int uv_set) {
  const CornerAttribute<Vec2>& uv = source.objects[s.object].uvs[uv_set];
  return uv.at(s.triangle, 0) * double(s.b0()) + uv.at(s.triangle, 1) * double(s.b1) + uv.at(s.triangle, 2) * double(s.b2);
}

void check_hits(const GBuffer& g, const std::vector<SurfaceHit>& hits, const Model& source) {
  if (hits.size() != g.samples.size())
    throw Error("transfer: " + std::to_string(hits.size()) + " hits for " + std::to_string(g.samples.size()) +
                " G-buffer samples");
  for (const SurfaceHit& h : hits)
    if (h.covered() && (h.object >= source.objects.size() || h.triangle >= source.objects[h.object].triangle_count()))
      throw Error("transfer: hit on object " + std::to_string(h.object) + " triangle " + std::to_string(h.triangle) +
                  " which the source does not have");
}

// The transfer loop shared by every transfer: `read(hit, ddx, ddy, out)` gives a hit's value
// (false: the hit has none, e.g. a material without the texture); ddx, ddy are the per-texel
// derivatives of the hit's UV in `deriv_uv_set` (from same-triangle neighbours) when
// `derivatives` is set, else zero.
template <class Read>
TransferResult transfer_loop(const GBuffer& g, const std::vector<SurfaceHit>& hits, const Model& source, int channels,
                             ColorSpace space, bool derivatives, int deriv_uv_set, const Read& read) {
  const int w = g.width, h = g.height, n = g.samples_per_texel, c = channels;
  auto hit_at = [&](int x, int y) -> const SurfaceHit& { return hits[(size_t(y) * w + x) * n]; };
  auto same_triangle = [](const SurfaceHit& a, const SurfaceHit& b) {
    return b.covered() && a.object == b.object && a.triangle == b.triangle;
  };
  auto has_uv = [&](const SurfaceHit& s) { return source.objects[s.object].has_uvs(deriv_uv_set); };

  TransferResult r;
  r.image = Image(w, h, c);
  r.image.color_space = space;
  r.filled.assign(size_t(w) * h, 0);
  std::vector<size_t> hit_rows(h, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const auto& rows) {
    std::vector<float> value(c);
    std::vector<double> sum(c);
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < w; ++x) {
        // Derivatives of the source UV per low texel, from same-triangle neighbours.
        Vec2 ddx{}, ddy{};
        if (derivatives && hit_at(x, y).covered() && has_uv(hit_at(x, y))) {
          const SurfaceHit& s = hit_at(x, y);
          const Vec2 here = hit_uv(source, s, deriv_uv_set);
          auto uv = [&](int xx, int yy) { return hit_uv(source, hit_at(xx, yy), deriv_uv_set); };
          if (x + 1 < w && same_triangle(s, hit_at(x + 1, y))) ddx = uv(x + 1, y) - here;
          else if (x > 0 && same_triangle(s, hit_at(x - 1, y))) ddx = here - uv(x - 1, y);
          if (y + 1 < h && same_triangle(s, hit_at(x, y + 1))) ddy = uv(x, y + 1) - here;
          else if (y > 0 && same_triangle(s, hit_at(x, y - 1))) ddy = here - uv(x, y - 1);
        }
        std::fill(sum.begin(), sum.end(), 0.0);
        int count = 0;
        for (int si = 0; si < n; ++si) {
          const SurfaceHit& s = hits[(size_t(y) * w + x) * n + si];
          if (!s.covered() || !read(s, ddx, ddy, value.data())) continue;
          for (int k = 0; k < c; ++k) sum[k] += value[k];
          ++count;
        }
        hit_rows[y] += count;
        if (count == 0) continue;
        float* out = r.image.at(x, y);
        for (int k = 0; k < c; ++k) out[k] = float(sum[k] / count);
        r.filled[size_t(y) * w + x] = 1;
      }
  });
  for (size_t k : hit_rows) r.hit_samples += k;
  size_t covered = 0;
  for (const TexelSample& s : g.samples) covered += s.covered();
  r.missed_samples = covered - std::min(covered, r.hit_samples);
  return r;
}

// Channel `from` (0..3 = R, G, B, A; -1 = none, reads 1) of a texel of v.size() channels as
// glTF reads images: grey images are grey in R, G and B; a missing alpha is 1.
float texture_channel(const std::vector<float>& v, int from) {
  const int n = int(v.size());
  if (from < 0) return 1.0f;
  if (n >= 3) return from < n ? v[size_t(from)] : 1.0f;
  if (from == 3) return n == 2 ? v[1] : 1.0f;
  return v[0];
}

}  // namespace

TransferResult transfer_texture(const GBuffer& g, const std::vector<SurfaceHit>& hits, const Model& source,
                                int source_uv_set, const std::vector<Image>& levels, const SampleOptions& options) {
  check_hits(g, hits, source);
  if (levels.empty() || levels[0].empty()) throw Error("transfer: empty texture");
  for (const SurfaceHit& h : hits)
    if (h.covered() && !source.objects[h.object].has_uvs(source_uv_set))
      throw Error("transfer: hit on object " + std::to_string(h.object) + " triangle " + std::to_string(h.triangle) +
                  " which has no UV set " + std::to_string(source_uv_set));
  const bool trilinear = options.filter == Filter::Trilinear;
  return transfer_loop(g, hits, source, levels[0].channels, levels[0].color_space, trilinear, source_uv_set,
                       [&](const SurfaceHit& s, Vec2 ddx, Vec2 ddy, float* out) {
                         sample(levels, hit_uv(source, s, source_uv_set), ddx, ddy, options, out);
                         return true;
                       });
}

TransferResult transfer_material(const GBuffer& g, const std::vector<SurfaceHit>& hits, const Model& source,
                                 const MaterialChannel& channel) {
  check_hits(g, hits, source);
  const int c = channel.channels;
  if (c < 1 || c > 4) throw Error("transfer: a material channel has 1 to 4 channels");
  bool trilinear = false;
  for (const MaterialLayer& l : channel.layers) trilinear |= !l.levels.empty() && l.options.filter == Filter::Trilinear;
  auto layer_of = [&](const SurfaceHit& s) -> const MaterialLayer& {
    const Object& o = source.objects[s.object];
    const int32_t m = o.materials.empty() ? kNoMaterial : o.materials[s.triangle];
    return m >= 0 && size_t(m) < channel.layers.size() ? channel.layers[size_t(m)] : channel.fallback;
  };
  // Derivatives are taken in UV set 0; a layer reading another set scales alike on a mesh
  // whose sets are similar, and only the LOD depends on them.
  return transfer_loop(g, hits, source, c, channel.color_space, trilinear, 0,
                       [&](const SurfaceHit& s, Vec2 ddx, Vec2 ddy, float* out) {
                         const MaterialLayer& l = layer_of(s);
                         if (!l.defined) return false;
                         float texel[4] = {1, 1, 1, 1};
                         if (!l.levels.empty()) {
                           if (!source.objects[s.object].has_uvs(l.uv_set)) return false;
                           thread_local std::vector<float> v;  // one per worker, not one per sample
                           v.resize(size_t(l.levels[0].channels));
                           sample(l.levels, hit_uv(source, s, l.uv_set), ddx, ddy, l.options, v.data());
                           for (int k = 0; k < 4; ++k) texel[k] = texture_channel(v, l.swizzle[size_t(k)]);
                         }
                         for (int k = 0; k < c; ++k) out[k] = float(l.factor[k] * texel[k]);
                         return true;
                       });
}

TransferResult transfer_between_uv_sets(const Model& model, const GBuffer& gbuffer, int source_uv_set,
                                        const std::vector<Image>& levels, const SampleOptions& options) {
  return transfer_texture(gbuffer, gbuffer.samples, model, source_uv_set, levels, options);
}

}  // namespace kiln
