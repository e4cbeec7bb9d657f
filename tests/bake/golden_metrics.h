// Comparison of baked maps with the Blender references in tests/data/golden (shared by the
// golden test and bench/golden_compare.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln::golden {

// The stored values of a file read as sRGB. Blender's data PNGs carry no colour-space tag, so
// the reader takes them as sRGB and decodes them; data maps need the encoded values back.
inline Image raw_values(Image img) {
  if (img.color_space != ColorSpace::sRGB) return img;
  for (float& v : img.pixels) {
    double x = v;
    v = float(x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055);
  }
  img.color_space = ColorSpace::Linear;
  return img;
}

// 2x2 box downsampling (the reference at half resolution). Odd sizes drop the last row/column.
inline Image downsample2(const Image& in) {
  Image out(in.width / 2, in.height / 2, in.channels);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < in.channels; ++c)
        out.at(x, y)[c] = 0.25f * (in.at(2 * x, 2 * y)[c] + in.at(2 * x + 1, 2 * y)[c] + in.at(2 * x, 2 * y + 1)[c] +
                                   in.at(2 * x + 1, 2 * y + 1)[c]);
  out.color_space = in.color_space;
  return out;
}

// Mask at half resolution: a texel counts when all four of its full-size texels do.
inline Image downsample_mask2(const Image& in) {
  Image out(in.width / 2, in.height / 2, 1);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      out.at(x, y)[0] = std::min({in.at(2 * x, 2 * y)[0], in.at(2 * x + 1, 2 * y)[0], in.at(2 * x, 2 * y + 1)[0],
                                  in.at(2 * x + 1, 2 * y + 1)[0]});
  return out;
}

struct AngleStats {
  size_t texels = 0;
  double mean = 0, p99 = 0, max = 0;  // degrees
};

// Angles between the normals encoded 0.5 n + 0.5 in `a` and `b` over the texels where mask > 0.5.
inline AngleStats normal_angles(const Image& a, const Image& b, const Image& mask) {
  std::vector<double> angles;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      if (mask.at(x, y)[0] <= 0.5f) continue;
      double na[3], nb[3], la = 0, lb = 0, d = 0;
      for (int c = 0; c < 3; ++c) {
        na[c] = 2.0 * a.at(x, y)[c] - 1, nb[c] = 2.0 * b.at(x, y)[c] - 1;
        la += na[c] * na[c], lb += nb[c] * nb[c], d += na[c] * nb[c];
      }
      double cosang = (la > 0 && lb > 0) ? d / std::sqrt(la * lb) : -1;
      angles.push_back(std::acos(std::clamp(cosang, -1.0, 1.0)) * 180.0 / M_PI);
    }
  AngleStats s;
  s.texels = angles.size();
  if (angles.empty()) return s;
  double sum = 0;
  for (double v : angles) sum += v;
  s.mean = sum / angles.size();
  std::sort(angles.begin(), angles.end());
  s.p99 = angles[std::min(angles.size() - 1, size_t(0.99 * angles.size()))];
  s.max = angles.back();
  return s;
}

// RMS difference of channel 0 over the mask.
inline double rmse(const Image& a, const Image& b, const Image& mask) {
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      if (mask.at(x, y)[0] <= 0.5f) continue;
      double d = double(a.at(x, y)[0]) - b.at(x, y)[0];
      sum += d * d;
      ++n;
    }
  return n ? std::sqrt(sum / n) : 0.0;
}

// Mean of (a - b) in channel 0 over the mask: a systematic offset, as opposed to noise.
inline double mean_difference(const Image& a, const Image& b, const Image& mask) {
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.at(x, y)[0] > 0.5f) sum += double(a.at(x, y)[0]) - b.at(x, y)[0], ++n;
  return n ? sum / n : 0.0;
}

// The mask split in two: border texels (in the mask with a texel outside it among their eight
// neighbours: the texels whose centre is within about a texel of a chart edge) and the inside.
struct MaskParts {
  Image inside, border;
};
inline MaskParts split_border(const Image& mask) {
  MaskParts p{Image(mask.width, mask.height, 1), Image(mask.width, mask.height, 1)};
  auto in = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < mask.width && y < mask.height && mask.at(x, y)[0] > 0.5f;
  };
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      if (!in(x, y)) continue;
      bool edge = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) edge = edge || !in(x + dx, y + dy);
      (edge ? p.border : p.inside).at(x, y)[0] = 1;
    }
  return p;
}

// Channel 0 alone (Blender writes grey maps as RGB or RGBA).
inline Image first_channel(const Image& img) {
  if (img.channels == 1) return img;
  Image grey(img.width, img.height, 1);
  for (size_t i = 0; i < grey.pixels.size(); ++i) grey.pixels[i] = img.pixels[i * img.channels];
  grey.color_space = img.color_space;
  return grey;
}

// Share of the mask's texels where |a - b| exceeds `tolerance` in channel 0.
inline double share_off_by(const Image& a, const Image& b, const Image& mask, double tolerance) {
  size_t n = 0, off = 0;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.at(x, y)[0] > 0.5f) ++n, off += std::abs(double(a.at(x, y)[0]) - b.at(x, y)[0]) > tolerance;
  return n ? double(off) / n : 0.0;
}

}  // namespace kiln::golden
