// The encoding of linear float pixels into file values, shared by every image codec of raster/
// (libpng here, OpenImageIO in the lazily loaded module). The sRGB transfer function
// (IEC 61966-2-1) is applied by kiln, not by a codec, so the encoding is exact and the same for
// every format. Alpha (the last channel of 2- and 4-channel images) is never encoded.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln::detail {

inline double srgb_encode(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}
inline double srgb_decode(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

inline bool has_alpha(int channels) { return channels == 2 || channels == 4; }

// Linear floats -> integers: clamp to [0,1] (NaN -> 0), sRGB-encode colour channels when asked,
// round to nearest.
// Values [begin, end) of image.pixels into out[0, end - begin).
template <class T>
void quantize(const Image& image, bool encode_srgb, size_t begin, size_t end, T* out) {
  const double scale = double(std::numeric_limits<T>::max());
  const int c = image.channels;
  const float* in = image.pixels.data();
  if (!encode_srgb) {
    // v * scale is exact in double (a float times a 16-bit integer), so adding 0.5 and
    // truncating rounds exactly as lround does for v >= 0; the loop vectorizes.
    for (size_t i = begin; i < end; ++i) {
      const float f = in[i];
      const double v = f > 0.0f ? std::min(double(f), 1.0) : 0.0;  // NaN -> 0
      out[i - begin] = T(v * scale + 0.5);
    }
    return;
  }
  for (size_t i = begin; i < end; ++i) {
    double v = in[i];
    v = std::isnan(v) ? 0.0 : std::clamp(v, 0.0, 1.0);
    bool alpha = has_alpha(c) && int(i % c) == c - 1;
    if (!alpha) v = srgb_encode(v);
    out[i - begin] = T(std::lround(v * scale));
  }
}
template <class T>
std::vector<T> quantize(const Image& image, bool encode_srgb) {
  std::vector<T> out(image.pixels.size());
  quantize(image, encode_srgb, 0, out.size(), out.data());
  return out;
}

// File values already scaled to [0,1] -> linear: sRGB-decodes colour channels of an sRGB file,
// and never lets NaN through (Inf may be real HDR data).
inline void finish_decoded(Image& image, bool srgb_file) {
  if (srgb_file) {
    image.color_space = ColorSpace::sRGB;
    const int c = image.channels;
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      if (has_alpha(c) && int(i % c) == c - 1) continue;
      image.pixels[i] = float(srgb_decode(image.pixels[i]));
    }
  }
  for (float& v : image.pixels)
    if (std::isnan(v)) v = 0.0f;
}

}  // namespace kiln::detail
