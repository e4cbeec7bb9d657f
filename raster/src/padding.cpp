// Jump flooding (Rong & Tan, I3D 2006) and pull-push (Gortler et al., SIGGRAPH 1996) padding;
// see padding.h. The iterative flood lives in dilate.cpp.
#include "kiln/raster/padding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/raster/dilate.h"

namespace kiln {

namespace {

void check_mask(const Image& image, const std::vector<uint8_t>& filled, const char* what) {
  if (filled.size() != size_t(image.width) * image.height)
    throw Error(std::string(what) + ": mask has " + std::to_string(filled.size()) + " entries for a " +
                std::to_string(image.width) + "x" + std::to_string(image.height) + " image");
}

// The exact Chebyshev dilation of `filled` by r: separable running-window "any" in x, then y.
std::vector<uint8_t> chebyshev_dilation(const std::vector<uint8_t>& filled, int w, int h, int r) {
  std::vector<uint8_t> rows(filled.size()), out(filled.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const auto& range) {
    for (int y = range.begin(); y != range.end(); ++y) {
      // Two sweeps: nearest filled to the left and to the right.
      int left = -1 << 30;
      std::vector<int> right(w);
      int next = 1 << 30;
      for (int x = w - 1; x >= 0; --x) {
        if (filled[size_t(y) * w + x]) next = x;
        right[x] = next;
      }
      for (int x = 0; x < w; ++x) {
        if (filled[size_t(y) * w + x]) left = x;
        rows[size_t(y) * w + x] = (x - left <= r || right[x] - x <= r) ? 1 : 0;
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, w), [&](const auto& range) {
    std::vector<int> down(h);
    for (int x = range.begin(); x != range.end(); ++x) {
      int next = 1 << 30;
      for (int y = h - 1; y >= 0; --y) {
        if (rows[size_t(y) * w + x]) next = y;
        down[y] = next;
      }
      int up = -1 << 30;
      for (int y = 0; y < h; ++y) {
        if (rows[size_t(y) * w + x]) up = y;
        out[size_t(y) * w + x] = (y - up <= r || down[y] - y <= r) ? 1 : 0;
      }
    }
  });
  return out;
}

}  // namespace

int protected_mip_level(int radius) {
  int level = 0;
  while (level < 30 && padding_for_mip_level(level + 1) <= radius) ++level;
  return level;
}

PaddingMode parse_padding_mode(const std::string& name) {
  if (name == "flood") return PaddingMode::Flood;
  if (name == "jump") return PaddingMode::Jump;
  if (name == "push-pull") return PaddingMode::PushPull;
  throw Error("unknown padding mode '" + name + "' (flood, jump, push-pull)");
}

void pad(Image& image, std::vector<uint8_t>& filled, int radius, PaddingMode mode) {
  switch (mode) {
    case PaddingMode::Jump:
      return dilate_jump_flood(image, filled, radius);
    case PaddingMode::PushPull:
      return push_pull(image, filled);
    case PaddingMode::Flood:
    default:
      return dilate(image, filled, radius);
  }
}

void dilate_jump_flood(Image& image, std::vector<uint8_t>& filled, int radius) {
  check_mask(image, filled, "jump flood");
  const int w = image.width, h = image.height, c = image.channels;
  if (radius <= 0 || w == 0 || h == 0) return;
  radius = std::min(radius, std::max(w, h));
  const std::vector<uint8_t> target = chebyshev_dilation(filled, w, h, radius);

  // nearest[p]: the texel index of the nearest filled texel found so far, -1 for none.
  std::vector<int64_t> nearest(filled.size(), -1), next(filled.size());
  for (size_t p = 0; p < filled.size(); ++p)
    if (filled[p]) nearest[p] = int64_t(p);
  // Ordering of candidates: Chebyshev distance, then squared Euclidean, then index.
  auto better = [&](int x, int y, int64_t a, int64_t b) {
    if (b < 0) return a >= 0;
    if (a < 0) return false;
    const int ax = int(a % w) - x, ay = int(a / w) - y, bx = int(b % w) - x, by = int(b / w) - y;
    const int ca = std::max(std::abs(ax), std::abs(ay)), cb = std::max(std::abs(bx), std::abs(by));
    if (ca != cb) return ca < cb;
    const int ea = ax * ax + ay * ay, eb = bx * bx + by * by;
    if (ea != eb) return ea < eb;
    return a < b;
  };
  auto pass = [&](int step) {
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const auto& rows) {
      for (int y = rows.begin(); y != rows.end(); ++y)
        for (int x = 0; x < w; ++x) {
          const size_t p = size_t(y) * w + x;
          int64_t best = nearest[p];
          if (target[p] && !filled[p])
            for (int dy = -step; dy <= step; dy += step)
              for (int dx = -step; dx <= step; dx += step) {
                const int nx = x + dx, ny = y + dy;
                if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
                const int64_t cand = nearest[size_t(ny) * w + nx];
                if (better(x, y, cand, best)) best = cand;
              }
          next[p] = best;
        }
    });
    nearest.swap(next);
  };
  int step = 1;
  while (step * 2 <= radius) step *= 2;
  for (; step >= 1; step /= 2) pass(step);
  pass(1);  // JFA+1: repairs most of jump flooding's rare misses
  // Guarantee: one-ring passes propagate exactly like a breadth-first search, so continuing
  // until every texel of the target set has a seed within radius makes the result complete.
  auto incomplete = [&] {
    for (size_t p = 0; p < filled.size(); ++p) {
      if (!target[p] || filled[p]) continue;
      const int64_t s = nearest[p];
      if (s < 0) return true;
      const int x = int(p % w), y = int(p / w);
      if (std::max(std::abs(int(s % w) - x), std::abs(int(s / w) - y)) > radius) return true;
    }
    return false;
  };
  for (int extra = 0; extra <= radius && incomplete(); ++extra) pass(1);

  for (size_t p = 0; p < filled.size(); ++p) {
    if (!target[p] || filled[p] || nearest[p] < 0) continue;
    std::copy_n(&image.pixels[size_t(nearest[p]) * c], c, &image.pixels[p * c]);
  }
  for (size_t p = 0; p < filled.size(); ++p)
    if (target[p] && nearest[p] >= 0) filled[p] = 1;
}

void push_pull(Image& image, std::vector<uint8_t>& filled) {
  check_mask(image, filled, "push-pull");
  const int c = image.channels;
  if (image.width == 0 || image.height == 0 || std::find(filled.begin(), filled.end(), 1) == filled.end()) return;

  struct Level {
    int w, h;
    std::vector<double> value, weight;  // value: c per texel, normalized (not premultiplied)
  };
  std::vector<Level> levels(1);
  levels[0] = {image.width, image.height, std::vector<double>(image.pixels.begin(), image.pixels.end()),
               std::vector<double>(filled.size())};
  for (size_t p = 0; p < filled.size(); ++p) levels[0].weight[p] = filled[p] ? 1.0 : 0.0;

  // Pull: each parent is the weighted mean of its (up to) 2x2 children, its weight their sum
  // capped at 1.
  while (levels.back().w > 1 || levels.back().h > 1) {
    const Level& f = levels.back();
    Level p{(f.w + 1) / 2, (f.h + 1) / 2, {}, {}};
    p.value.assign(size_t(p.w) * p.h * c, 0.0);
    p.weight.assign(size_t(p.w) * p.h, 0.0);
    for (int y = 0; y < p.h; ++y)
      for (int x = 0; x < p.w; ++x) {
        const size_t q = size_t(y) * p.w + x;
        double sum = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int fx = 2 * x + dx, fy = 2 * y + dy;
            if (fx >= f.w || fy >= f.h) continue;
            const size_t i = size_t(fy) * f.w + fx;
            const double wt = f.weight[i];
            if (wt == 0) continue;
            sum += wt;
            for (int k = 0; k < c; ++k) p.value[q * c + k] += wt * f.value[i * c + k];
          }
        if (sum > 0)
          for (int k = 0; k < c; ++k) p.value[q * c + k] /= sum;
        p.weight[q] = std::min(1.0, sum);
      }
    levels.push_back(std::move(p));
  }

  // Push: from the top down, a texel of weight w < 1 becomes w * own + (1 - w) * the bilinear
  // upsampling of its parent level (texel-center aligned), so the fill is smooth, not blocky.
  for (int l = int(levels.size()) - 2; l >= 0; --l) {
    Level& f = levels[l];
    const Level& p = levels[l + 1];
    tbb::parallel_for(tbb::blocked_range<int>(0, f.h), [&](const auto& rows) {
      for (int y = rows.begin(); y != rows.end(); ++y)
        for (int x = 0; x < f.w; ++x) {
          const size_t i = size_t(y) * f.w + x;
          const double wt = f.weight[i];
          if (wt >= 1) continue;
          const double sx = std::clamp((x + 0.5) / 2 - 0.5, 0.0, p.w - 1.0), sy = std::clamp((y + 0.5) / 2 - 0.5, 0.0, p.h - 1.0);
          const int x0 = int(sx), y0 = int(sy), x1 = std::min(x0 + 1, p.w - 1), y1 = std::min(y0 + 1, p.h - 1);
          const double fx = sx - x0, fy = sy - y0;
          for (int k = 0; k < c; ++k) {
            auto at = [&](int px, int py) { return p.value[(size_t(py) * p.w + px) * c + k]; };
            const double top = at(x0, y0) + fx * (at(x1, y0) - at(x0, y0));
            const double bottom = at(x0, y1) + fx * (at(x1, y1) - at(x0, y1));
            const double up = top + fy * (bottom - top);
            f.value[i * c + k] = wt * f.value[i * c + k] + (1 - wt) * up;
          }
          f.weight[i] = 1;
        }
    });
  }
  for (size_t p = 0; p < filled.size(); ++p) {
    if (filled[p]) continue;
    for (int k = 0; k < c; ++k) image.pixels[p * c + k] = float(levels[0].value[p * c + k]);
    filled[p] = 1;
  }
}

}  // namespace kiln
