// Padding by iterative nearest-texel flood (morphological dilation with value propagation, one
// ring per pass, as in the "edge padding" of texture bakers).
//
// Each pass reads only texels that were filled before the pass and writes only texels that
// were empty, so the new values can go straight into the image: the pass is double-buffered in
// effect (only the mask is copied) and the result does not depend on traversal order or on the
// number of threads.
#include "kiln/raster/dilate.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

void dilate(Image& image, std::vector<uint8_t>& filled, int radius) {
  const int w = image.width, h = image.height, c = image.channels;
  if (filled.size() != size_t(w) * h)
    throw Error("dilate: mask has " + std::to_string(filled.size()) + " entries for a " + std::to_string(w) + "x" +
                std::to_string(h) + " image");
  if (radius <= 0 || w == 0 || h == 0) return;

  std::vector<uint8_t> before;
  for (int pass = 0; pass < radius; ++pass) {
    before = filled;
    std::atomic<bool> changed{false};
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
      std::vector<double> sum(c);
      bool any = false;
      for (int y = rows.begin(); y != rows.end(); ++y)
        for (int x = 0; x < w; ++x) {
          if (before[size_t(y) * w + x]) continue;
          auto is_filled = [&](int nx, int ny) {
            return nx >= 0 && ny >= 0 && nx < w && ny < h && before[size_t(ny) * w + nx];
          };
          // Mean of the filled neighbours at offsets `d`; 0 when none.
          auto mean_of = [&](const int (*d)[2]) {
            int count = 0;
            std::fill(sum.begin(), sum.end(), 0.0);
            for (int k = 0; k < 4; ++k) {
              int nx = x + d[k][0], ny = y + d[k][1];
              if (!is_filled(nx, ny)) continue;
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
          filled[size_t(y) * w + x] = 1;
          any = true;
        }
      if (any) changed = true;
    });
    if (!changed) break;  // nothing left to reach
  }
}

}  // namespace kiln
