// Texture transfer through surface correspondences (see transfer.h).
#include "kiln/raster/transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

TransferResult transfer_texture(const GBuffer& g, const std::vector<SurfaceHit>& hits, const Model& source,
                                int source_uv_set, const std::vector<Image>& levels, const SampleOptions& options) {
  if (hits.size() != g.samples.size())
    throw Error("transfer: " + std::to_string(hits.size()) + " hits for " + std::to_string(g.samples.size()) +
                " G-buffer samples");
  if (levels.empty() || levels[0].empty()) throw Error("transfer: empty texture");
  for (const SurfaceHit& h : hits) {
    if (!h.covered()) continue;
    if (h.object >= source.objects.size() || !source.objects[h.object].has_uvs(source_uv_set) ||
        h.triangle >= source.objects[h.object].triangle_count())
      throw Error("transfer: hit on object " + std::to_string(h.object) + " triangle " + std::to_string(h.triangle) +
                  " which has no UV set " + std::to_string(source_uv_set));
  }
  const int w = g.width, h = g.height, n = g.samples_per_texel, c = levels[0].channels;
  auto source_uv = [&](const SurfaceHit& s) {
    const CornerAttribute<Vec2>& uv = source.objects[s.object].uvs[source_uv_set];
    return uv.at(s.triangle, 0) * double(s.b0()) + uv.at(s.triangle, 1) * double(s.b1) +
           uv.at(s.triangle, 2) * double(s.b2);
  };
  auto hit_at = [&](int x, int y) -> const SurfaceHit& { return hits[(size_t(y) * w + x) * n]; };
  auto same_triangle = [](const SurfaceHit& a, const SurfaceHit& b) {
    return b.covered() && a.object == b.object && a.triangle == b.triangle;
  };

  TransferResult r;
  r.image = Image(w, h, c);
  r.image.color_space = levels[0].color_space;
  r.filled.assign(size_t(w) * h, 0);
  std::vector<size_t> hit_rows(h, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const auto& rows) {
    std::vector<float> value(c);
    std::vector<double> sum(c);
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < w; ++x) {
        // Derivatives of the source UV per low texel, from same-triangle neighbours.
        Vec2 ddx{}, ddy{};
        if (options.filter == Filter::Trilinear && hit_at(x, y).covered()) {
          const SurfaceHit& s = hit_at(x, y);
          const Vec2 here = source_uv(s);
          if (x + 1 < w && same_triangle(s, hit_at(x + 1, y))) ddx = source_uv(hit_at(x + 1, y)) - here;
          else if (x > 0 && same_triangle(s, hit_at(x - 1, y))) ddx = here - source_uv(hit_at(x - 1, y));
          if (y + 1 < h && same_triangle(s, hit_at(x, y + 1))) ddy = source_uv(hit_at(x, y + 1)) - here;
          else if (y > 0 && same_triangle(s, hit_at(x, y - 1))) ddy = here - source_uv(hit_at(x, y - 1));
        }
        std::fill(sum.begin(), sum.end(), 0.0);
        int count = 0;
        for (int si = 0; si < n; ++si) {
          const SurfaceHit& s = hits[(size_t(y) * w + x) * n + si];
          if (!s.covered()) continue;
          sample(levels, source_uv(s), ddx, ddy, options, value.data());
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

TransferResult transfer_between_uv_sets(const Model& model, const GBuffer& gbuffer, int source_uv_set,
                                        const std::vector<Image>& levels, const SampleOptions& options) {
  return transfer_texture(gbuffer, gbuffer.samples, model, source_uv_set, levels, options);
}

}  // namespace kiln
