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

#include <string>

#include "kiln/mesh/error.h"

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
  std::vector<uint8_t> pass_of(filled.size());
  auto for_each_neighbour = [&](int x, int y, auto&& f) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int nx = x + dx, ny = y + dy;
        if ((dx || dy) && nx >= 0 && ny >= 0 && nx < w && ny < h) f(size_t(ny) * w + nx);
      }
  };
  // The first frontier: empty texels with a filled 8-neighbour, in texel order. It reads the
  // whole image, so blocks of rows find theirs in parallel.
  constexpr int kBlockRows = 16;
  const int blocks = (h + kBlockRows - 1) / kBlockRows;
  std::vector<std::vector<size_t>> block_frontier(blocks);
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
        if (!row[x] && (column[x] | column[x + 1] | column[x + 2])) block_frontier[b].push_back(size_t(y) * w + x);
    }
  });
  std::vector<size_t> frontier;
  for (const auto& f : block_frontier) frontier.insert(frontier.end(), f.begin(), f.end());

  std::vector<uint8_t> took;
  std::vector<size_t> next;
  for (int pass = 1; pass <= passes && !frontier.empty(); ++pass) {
    took.assign(frontier.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, frontier.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<double> sum(c);
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const size_t t = frontier[i];
        const int x = int(t % w), y = int(t / w);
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
    // Mark this pass's texels, then gather the next frontier: their empty neighbours, once each.
    for (size_t i = 0; i < frontier.size(); ++i)
      if (took[i]) pass_of[frontier[i]] = uint8_t(pass), filled[frontier[i]] = 1;
    next.clear();
    for (size_t i = 0; i < frontier.size(); ++i) {
      if (!took[i]) continue;
      const size_t t = frontier[i];
      for_each_neighbour(int(t % w), int(t / w), [&](size_t n) {
        if (pass_of[n] == kEmpty) pass_of[n] = kEmpty - 1, next.push_back(n);  // queued
      });
    }
    for (size_t n : next) pass_of[n] = kEmpty;
    frontier.swap(next);
  }
}

}  // namespace kiln
