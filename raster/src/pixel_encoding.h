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

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "kiln/raster/image.h"

namespace kiln::detail {

inline double srgb_encode(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}
inline double srgb_decode(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

inline bool has_alpha(int channels) { return channels == 2 || channels == 4; }

// in[0, n) -> out[0, n) without transfer function: clamp to [0,1] (NaN -> 0), round to nearest.
// v * scale is exact in double (a float times a 16-bit integer), so adding 0.5 and truncating
// rounds exactly as lround does for v >= 0. GCC turns the scalar loop into compares and branches,
// not vector code (1.6 ns a value: 48 ms of CPU for a 2048² RGB map), so SSE2 (every x86-64)
// takes 8 values a step with the same double arithmetic, two lanes at a time.
template <class T>
void quantize_linear(const float* in, size_t n, T* out) {
  static_assert(sizeof(T) <= 2);
  const double scale = double(std::numeric_limits<T>::max());
  size_t i = 0;
#if defined(__SSE2__)
  const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0), s = _mm_set1_pd(scale), half = _mm_set1_pd(0.5);
  // Two floats (the low two of f) -> two int32 (the low two of the result). MAXPD returns its
  // second operand when the first is NaN, so max(v, 0) maps NaN to 0 as the scalar code does.
  auto round2 = [&](__m128 f) {
    const __m128d v = _mm_min_pd(_mm_max_pd(_mm_cvtps_pd(f), zero), one);
    return _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(v, s), half));
  };
  auto round4 = [&](const float* p) {
    const __m128 f = _mm_loadu_ps(p);
    return _mm_unpacklo_epi64(round2(f), round2(_mm_movehl_ps(f, f)));
  };
  for (; i + 8 <= n; i += 8) {
    const __m128i lo = round4(in + i), hi = round4(in + i + 4);
    if constexpr (sizeof(T) == 2) {
      // SSE2 packs int32 with signed saturation only: shift [0, 65535] into int16's range and back.
      const __m128i bias = _mm_set1_epi32(32768);
      const __m128i packed = _mm_packs_epi32(_mm_sub_epi32(lo, bias), _mm_sub_epi32(hi, bias));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm_xor_si128(packed, _mm_set1_epi16(short(0x8000))));
    } else {
      const __m128i words = _mm_packs_epi32(lo, hi);  // values <= 255
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + i), _mm_packus_epi16(words, words));
    }
  }
#endif
  for (; i < n; ++i) {
    const float f = in[i];
    const double v = f > 0.0f ? std::min(double(f), 1.0) : 0.0;  // NaN -> 0
    out[i] = T(v * scale + 0.5);
  }
}

// Linear floats -> integers: clamp to [0,1] (NaN -> 0), sRGB-encode colour channels when asked,
// round to nearest.
// Values [begin, end) of image.pixels into out[0, end - begin).
template <class T>
void quantize(const Image& image, bool encode_srgb, size_t begin, size_t end, T* out) {
  const double scale = double(std::numeric_limits<T>::max());
  const int c = image.channels;
  const float* in = image.pixels.data();
  if (!encode_srgb) return quantize_linear(in + begin, end - begin, out);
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
