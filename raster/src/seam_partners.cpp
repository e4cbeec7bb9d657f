// Seam partners (see seam_partners.h): border texels hashed by their surface position into a
// grid of cells twice the reach, each texel's candidates read from the eight cells around it.
#include "seam_partners.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

namespace kiln::detail {

namespace {

constexpr int kMaxPartners = 4;
constexpr double kReach = 1.5;  // in texel sizes
constexpr int kWindow = 2;      // the filter's first level reaches this many texels each way

// Covered texels with an uncovered texel, another object's or the image's edge within kWindow:
// only there can the other side of a seam lie outside the texel neighbourhood.
std::vector<uint32_t> border_texels(const DenoiseGuide& g) {
  std::vector<uint8_t> border(size_t(g.width) * g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      const size_t p = size_t(y) * g.width + x;
      if (g.object[p] < 0) continue;
      bool edge = false;
      for (int dy = -kWindow; dy <= kWindow && !edge; ++dy)
        for (int dx = -kWindow; dx <= kWindow && !edge; ++dx) {
          const int qx = x + dx, qy = y + dy;
          edge = qx < 0 || qy < 0 || qx >= g.width || qy >= g.height ||
                 g.object[size_t(qy) * g.width + qx] != g.object[p];
        }
      border[p] = edge;
    }
  });
  std::vector<uint32_t> out;
  for (size_t p = 0; p < border.size(); ++p)
    if (border[p]) out.push_back(uint32_t(p));
  return out;
}

// A cell's key: its three coordinates' low 21 bits. Cells far apart may share a key; that only
// adds candidates, which the distance test then drops.
uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  const uint64_t m = (uint64_t(1) << 21) - 1;
  return (uint64_t(x) & m) | (uint64_t(y) & m) << 21 | (uint64_t(z) & m) << 42;
}

}  // namespace

SeamPartners seam_partners(const DenoiseGuide& g, double texel) {
  SeamPartners out;
  if (!(texel > 0)) return out;
  const std::vector<uint32_t> border = border_texels(g);
  if (border.empty()) return out;
  const double reach = kReach * texel, cell = 2 * reach;
  Vec3 lo = g.position[border[0]];
  for (uint32_t p : border) lo = min(lo, g.position[p]);
  auto cell_of = [&](Vec3 p) {
    const Vec3 c = (p - lo) * (1 / cell);
    return std::array<double, 3>{c.x, c.y, c.z};
  };
  std::vector<std::pair<uint64_t, uint32_t>> cells(border.size());
  tbb::parallel_for(size_t(0), border.size(), [&](size_t i) {
    const auto c = cell_of(g.position[border[i]]);
    cells[i] = {cell_key(int64_t(c[0]), int64_t(c[1]), int64_t(c[2])), border[i]};
  });
  std::sort(cells.begin(), cells.end());

  // Per border texel, its nearest partners (distance, then index: deterministic).
  std::vector<std::array<uint32_t, kMaxPartners>> found(border.size());
  std::vector<uint8_t> count(border.size(), 0);
  tbb::parallel_for(size_t(0), border.size(), [&](size_t i) {
    const uint32_t p = border[i];
    const int px = int(p % uint32_t(g.width)), py = int(p / uint32_t(g.width));
    const Vec3 pos = g.position[p];
    const auto c = cell_of(pos);
    // The cell holding p and, per axis, the neighbour on p's side: every point within the
    // reach (half a cell) lies in these eight.
    int64_t base[3], side[3];
    for (int a = 0; a < 3; ++a) {
      base[a] = int64_t(c[a]);
      side[a] = c[a] - double(base[a]) < 0.5 ? base[a] - 1 : base[a] + 1;
    }
    std::array<std::pair<double, uint32_t>, kMaxPartners + 1> best;
    int n = 0;
    for (int k = 0; k < 8; ++k) {
      const uint64_t key = cell_key(k & 1 ? side[0] : base[0], k & 2 ? side[1] : base[1], k & 4 ? side[2] : base[2]);
      auto it = std::lower_bound(cells.begin(), cells.end(), std::pair<uint64_t, uint32_t>{key, 0});
      for (; it != cells.end() && it->first == key; ++it) {
        const uint32_t q = it->second;
        if (q == p || g.object[q] != g.object[p]) continue;
        const int qx = int(q % uint32_t(g.width)), qy = int(q / uint32_t(g.width));
        if (std::abs(qx - px) <= kWindow && std::abs(qy - py) <= kWindow) continue;
        const Vec3 d = g.position[q] - pos;
        const double d2 = dot(d, d);
        if (!(d2 < reach * reach)) continue;
        // Insert into the sorted few.
        std::pair<double, uint32_t> e{d2, q};
        int j = std::min(n, kMaxPartners);
        best[size_t(j)] = e;
        while (j > 0 && best[size_t(j)] < best[size_t(j - 1)]) std::swap(best[size_t(j)], best[size_t(j - 1)]), --j;
        n = std::min(n + 1, kMaxPartners);
      }
    }
    for (int j = 0; j < n; ++j) found[i][size_t(j)] = best[size_t(j)].second;
    count[i] = uint8_t(n);
  });

  size_t total = 0;
  for (uint8_t c : count) total += c;
  if (!total) return out;
  out.start.assign(g.position.size() + 1, 0);
  for (size_t i = 0; i < border.size(); ++i) out.start[border[i] + 1] = count[i];
  for (size_t t = 0; t + 1 < out.start.size(); ++t) out.start[t + 1] += out.start[t];
  out.index.resize(total);
  for (size_t i = 0; i < border.size(); ++i)
    std::copy_n(found[i].begin(), count[i], out.index.begin() + long(out.start[border[i]]));
  return out;
}

}  // namespace kiln::detail
