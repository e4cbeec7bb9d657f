// UV seam detection, measurement and stitching (see seams.h).
#include "kiln/raster/seams.h"

#include <algorithm>
#include <cmath>

#include "kiln/mesh/weld.h"

namespace kiln {

namespace {

// The four texels and weights a clamp-to-edge bilinear lookup at `uv` reads.
struct Footprint {
  size_t texel[4];
  double weight[4];
};

Footprint footprint(const Image& image, Vec2 uv) {
  const int w = image.width, h = image.height;
  double s = uv.x * w - 0.5, t = (1.0 - uv.y) * h - 0.5;
  if (!std::isfinite(s) || !std::isfinite(t)) s = t = 0;
  s = std::clamp(s, -1.0, double(w)), t = std::clamp(t, -1.0, double(h));
  const int i = int(std::floor(s)), j = int(std::floor(t));
  const double f = s - i, g = t - j;
  auto cx = [&](int x) { return std::clamp(x, 0, w - 1); };
  auto cy = [&](int y) { return std::clamp(y, 0, h - 1); };
  Footprint fp;
  fp.texel[0] = size_t(cy(j)) * w + cx(i), fp.weight[0] = (1 - f) * (1 - g);
  fp.texel[1] = size_t(cy(j)) * w + cx(i + 1), fp.weight[1] = f * (1 - g);
  fp.texel[2] = size_t(cy(j + 1)) * w + cx(i), fp.weight[2] = (1 - f) * g;
  fp.texel[3] = size_t(cy(j + 1)) * w + cx(i + 1), fp.weight[3] = f * g;
  return fp;
}

double lookup(const Image& image, const Footprint& fp, int channel) {
  double v = 0;
  for (int k = 0; k < 4; ++k) v += fp.weight[k] * image.pixels[fp.texel[k] * image.channels + channel];
  return v;
}

struct SamplePair {
  Footprint a, b;
};

std::vector<SamplePair> seam_samples(const Image& image, const std::vector<SeamEdge>& seams) {
  std::vector<SamplePair> out;
  for (const SeamEdge& e : seams) {
    auto texels = [&](Vec2 p, Vec2 q) { return length(Vec2{(q.x - p.x) * image.width, (q.y - p.y) * image.height}); };
    const double len = std::max(texels(e.a0, e.a1), texels(e.b0, e.b1));
    const int n = std::clamp(int(std::ceil(2 * len)), 2, 1 << 20);
    for (int k = 0; k < n; ++k) {
      const double t = (k + 0.5) / n;
      out.push_back({footprint(image, e.a0 + (e.a1 - e.a0) * t), footprint(image, e.b0 + (e.b1 - e.b0) * t)});
    }
  }
  return out;
}

SeamStats measure(const Image& image, const std::vector<SamplePair>& pairs, size_t edges) {
  SeamStats st;
  st.edges = edges;
  st.samples = pairs.size();
  double sum = 0;
  for (const SamplePair& p : pairs) {
    double d = 0;
    for (int c = 0; c < image.channels; ++c) d = std::max(d, std::abs(lookup(image, p.a, c) - lookup(image, p.b, c)));
    sum += d;
    st.max = std::max(st.max, d);
  }
  st.mean = pairs.empty() ? 0.0 : sum / double(pairs.size());
  return st;
}

}  // namespace

std::vector<SeamEdge> find_seams(const Model& model, int uv_set) {
  std::vector<SeamEdge> seams;
  for (size_t oi = 0; oi < model.objects.size(); ++oi) {
    const Object& o = model.objects[oi];
    if (!o.has_uvs(uv_set) || o.uvs[uv_set].index.size() < 3 * o.triangles.size()) continue;
    const CornerAttribute<Vec2>& uv = o.uvs[uv_set];
    // Welded by exact position (kiln/mesh/weld.h), so unwelded files (one vertex per corner)
    // still match.
    const std::vector<uint32_t> id = weld_positions(o.positions);
    // Sides of undirected edges as (welded key, corner 3t + c of the edge's start), sorted: each
    // edge's sides are adjacent, in corner order.
    std::vector<std::pair<uint64_t, uint32_t>> sides;
    sides.reserve(3 * o.triangles.size());
    for (size_t t = 0; t < o.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) {
        const uint32_t p = id[o.triangles[t][c]], q = id[o.triangles[t][(c + 1) % 3]];
        if (p != q) sides.push_back({uint64_t(std::min(p, q)) << 32 | std::max(p, q), uint32_t(3 * t + c)});
      }
    std::sort(sides.begin(), sides.end());
    // Each seam oriented and ordered by its first side (lowest corner), so the seams - and what
    // stitching does with them - do not depend on how the file numbers its vertices.
    std::vector<std::pair<uint32_t, SeamEdge>> found;
    for (size_t i = 0; i < sides.size();) {
      size_t j = i;
      while (j < sides.size() && sides[j].first == sides[i].first) ++j;
      if (j - i == 2) {  // else boundary or non-manifold: no partner side
        const uint32_t ka = sides[i].second, kb = sides[i + 1].second;
        const size_t ta = ka / 3, tb = kb / 3;
        const int ca = int(ka % 3), cb = int(kb % 3), da = (ca + 1) % 3, db = (cb + 1) % 3;
        const bool same_start = id[o.triangles[tb][cb]] == id[o.triangles[ta][ca]];
        SeamEdge e{uint32_t(oi), uv.at(ta, ca), uv.at(ta, da), uv.at(tb, same_start ? cb : db),
                   uv.at(tb, same_start ? db : cb)};
        if (!(e.a0 == e.b0 && e.a1 == e.b1)) found.push_back({ka, e});  // else continuous in UV: no seam
      }
      i = j;
    }
    std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [corner, e] : found) seams.push_back(e);
  }
  return seams;
}

SeamStats measure_seams(const Image& image, const std::vector<SeamEdge>& seams) {
  return measure(image, seam_samples(image, seams), seams.size());
}

SeamStats stitch_seams(Image& image, const std::vector<SeamEdge>& seams, int iterations) {
  const std::vector<SamplePair> pairs = seam_samples(image, seams);
  const int c = image.channels;
  std::vector<double> delta(image.pixels.size());
  std::vector<uint32_t> count(size_t(image.width) * image.height);
  for (int it = 0; it < iterations; ++it) {
    std::fill(delta.begin(), delta.end(), 0.0);
    std::fill(count.begin(), count.end(), 0u);
    for (const SamplePair& p : pairs) {
      double na = 0, nb = 0;
      for (int k = 0; k < 4; ++k) na += p.a.weight[k] * p.a.weight[k], nb += p.b.weight[k] * p.b.weight[k];
      for (int ch = 0; ch < c; ++ch) {
        // Move each side half the difference: the minimum-norm change of its four texels
        // that shifts its bilinear value by that much.
        const double half = 0.5 * (lookup(image, p.a, ch) - lookup(image, p.b, ch));
        for (int k = 0; k < 4; ++k) {
          if (na > 0) delta[p.a.texel[k] * c + ch] -= p.a.weight[k] * half / na;
          if (nb > 0) delta[p.b.texel[k] * c + ch] += p.b.weight[k] * half / nb;
        }
      }
      for (int k = 0; k < 4; ++k) {
        if (p.a.weight[k] > 0) ++count[p.a.texel[k]];
        if (p.b.weight[k] > 0) ++count[p.b.texel[k]];
      }
    }
    // Jacobi: each texel takes the mean of the moves its lookups ask for.
    for (size_t t = 0; t < count.size(); ++t)
      if (count[t])
        for (int ch = 0; ch < c; ++ch) image.pixels[t * c + ch] = float(image.pixels[t * c + ch] + delta[t * c + ch] / count[t]);
  }
  return measure(image, pairs, seams.size());
}

}  // namespace kiln
