// Padding by iterative nearest-texel flood (morphological dilation with value propagation, one
// ring per pass, as in the "edge padding" of texture bakers).
//
// Each pass reads only texels that were filled before the pass and writes only texels that
// were empty, so new values go straight into the image and the result depends neither on
// traversal order nor on the number of threads. A pass visits only its frontier (the empty
// texels next to filled ones), not the whole image: at 2048² with 4 passes that is a few
// hundred thousand texels instead of 16 million.
#include "kiln/raster/dilate.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/mesh/memory.h"

namespace kiln {

void dilate(Image& image, std::vector<uint8_t>& filled, int radius) {
  const int w = image.width, h = image.height, c = image.channels;
  if (filled.size() != size_t(w) * h)
    throw Error("dilate: mask has " + std::to_string(filled.size()) + " entries for a " + std::to_string(w) + "x" +
                std::to_string(h) + " image");
  if (radius <= 0 || w == 0 || h == 0) return;

  // pass_of[t]: the pass that filled t (0: filled on entry), kEmpty while empty. A texel counts
  // as filled in pass k when pass_of < k.
  constexpr uint8_t kEmpty = 255;
  const int passes = std::min(radius, int(kEmpty) - 1);
  UninitializedVector<uint8_t> pass_of;  // written below, block by block, in parallel
  resize_touched(pass_of, filled.size());
  auto for_each_neighbour = [&](int x, int y, auto&& f) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int nx = x + dx, ny = y + dy;
        if ((dx || dy) && nx >= 0 && ny >= 0 && nx < w && ny < h) f(nx, ny);
      }
  };
  // The first frontier: empty texels with a filled 8-neighbour, in texel order. It reads the
  // whole image, so blocks of rows find theirs in parallel.
  constexpr int kBlockRows = 16;
  const int blocks = (h + kBlockRows - 1) / kBlockRows;
  // Frontier texels as (y << 16) | x (sizes are at most 16384): no division to find x and y.
  auto pack = [](int x, int y) { return uint32_t(y) << 16 | uint32_t(x); };
  std::vector<std::vector<uint32_t>> block_frontier(blocks);
  tbb::parallel_for(0, blocks, [&](int b) {
    const int y0 = b * kBlockRows, y1 = std::min(h, y0 + kBlockRows);
    for (size_t t = size_t(y0) * w; t < size_t(y1) * w; ++t) pass_of[t] = filled[t] ? 0 : kEmpty;
    // column[x + 1]: any filled texel at x in rows y-1..y+1; the 3x3 test is then three reads.
    std::vector<uint8_t> column(size_t(w) + 2, 0);
    for (int y = y0; y < y1; ++y) {
      const uint8_t* row = &filled[size_t(y) * w];
      const uint8_t* up = y > 0 ? row - w : row;
      const uint8_t* down = y + 1 < h ? row + w : row;
      for (int x = 0; x < w; ++x) column[x + 1] = uint8_t(up[x] | row[x] | down[x]);
      for (int x = 0; x < w; ++x)
        if (!row[x] && (column[x] | column[x + 1] | column[x + 2])) block_frontier[b].push_back(pack(x, y));
    }
  });
  std::vector<uint32_t> frontier;
  for (const auto& f : block_frontier) frontier.insert(frontier.end(), f.begin(), f.end());

  std::vector<uint8_t> took;
  std::vector<uint32_t> next;
  for (int pass = 1; pass <= passes && !frontier.empty(); ++pass) {
    took.assign(frontier.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, frontier.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<double> sum(c);
      for (size_t i = r.begin(); i != r.end(); ++i) {
        if (i + 16 < r.end()) {
          // Frontier texels are sparse along their rows: each reads image lines no other did, so
          // their loads are issued ahead (the image is far larger than the caches).
          const int px = int(frontier[i + 16] & 0xFFFF), py = int(frontier[i + 16] >> 16);
          for (int dy = -1; dy <= 1; ++dy)
            if (py + dy >= 0 && py + dy < h) __builtin_prefetch(image.at(px, py + dy));
        }
        const int x = int(frontier[i] & 0xFFFF), y = int(frontier[i] >> 16);
        // Mean of the neighbours at offsets `d` filled before this pass; 0 when none.
        auto mean_of = [&](const int (*d)[2]) {
          int count = 0;
          std::fill(sum.begin(), sum.end(), 0.0);
          for (int k = 0; k < 4; ++k) {
            int nx = x + d[k][0], ny = y + d[k][1];
            if (nx < 0 || ny < 0 || nx >= w || ny >= h || pass_of[size_t(ny) * w + nx] >= pass) continue;
            const float* p = image.at(nx, ny);
            for (int ch = 0; ch < c; ++ch) sum[ch] += p[ch];
            ++count;
          }
          return count;
        };
        static constexpr int kEdge[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
        static constexpr int kDiagonal[4][2] = {{-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
        int count = mean_of(kEdge);
        if (count == 0) count = mean_of(kDiagonal);
        if (count == 0) continue;
        float* out = image.at(x, y);
        for (int ch = 0; ch < c; ++ch) out[ch] = float(sum[ch] / count);
        took[i] = 1;
      }
    });
    // Mark this pass's texels, then gather the next frontier: their empty neighbours, each
    // claimed once (atomically: chunks of the frontier gather in parallel). Which chunk claims a
    // shared neighbour varies from run to run, and so may the frontier's order, but no value
    // depends on it: a pass reads only texels filled before it.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, frontier.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i)
        if (took[i]) {
          const size_t t = size_t(frontier[i] >> 16) * w + (frontier[i] & 0xFFFF);
          pass_of[t] = uint8_t(pass), filled[t] = 1;
        }
    });
    constexpr size_t kChunk = 4096;
    std::vector<std::vector<uint32_t>> claimed((frontier.size() + kChunk - 1) / kChunk);
    tbb::parallel_for(size_t(0), claimed.size(), [&](size_t k) {
      for (size_t i = k * kChunk; i < std::min(frontier.size(), (k + 1) * kChunk); ++i) {
        if (!took[i]) continue;
        const int x = int(frontier[i] & 0xFFFF), y = int(frontier[i] >> 16);
        for_each_neighbour(x, y, [&](int nx, int ny) {
          std::atomic_ref<uint8_t> state(pass_of[size_t(ny) * w + nx]);
          uint8_t empty = kEmpty;
          // Queued: still empty for the next pass's reads (kEmpty - 1 >= any pass), and taken by
          // it, since this pass's texel is its neighbour.
          if (state.load(std::memory_order_relaxed) == kEmpty &&
              state.compare_exchange_strong(empty, kEmpty - 1, std::memory_order_relaxed))
            claimed[k].push_back(pack(nx, ny));
        });
      }
    });
    next.clear();
    for (const auto& part : claimed) next.insert(next.end(), part.begin(), part.end());
    frontier.swap(next);
  }
}

}  // namespace kiln
