// MIP chains (Williams, "Pyramidal Parametrics", SIGGRAPH 1983) with separable resampling
// filters: exact-area box (NVIDIA, "Non-Power-of-Two Mipmapping", 2005, polyphase box), Kaiser-
// windowed sinc (Kaiser, "Nonrecursive digital filter design using the I0-sinh window", 1974)
// and Lanczos-3 (Duchon, "Lanczos filtering in one and two dimensions", 1979); alpha coverage
// preservation after Castano, "Computing Alpha Mipmaps" (2010). See mip.h for the conventions.
#include "kiln/raster/mip.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 3.0;       // windowed-sinc support, in output texels
constexpr double kKaiserBeta = 4.0;

double sinc(double x) { return x == 0 ? 1.0 : std::sin(kPi * x) / (kPi * x); }

// Modified Bessel function of the first kind, order 0 (power series; converges fast for the
// small arguments used here).
double bessel_i0(double x) {
  double sum = 1, term = 1;
  for (int k = 1; k < 50 && term > 1e-17 * sum; ++k) {
    term *= (x / (2 * k)) * (x / (2 * k));
    sum += term;
  }
  return sum;
}

double kernel(MipFilter f, double x) {
  if (std::abs(x) >= kRadius) return 0;
  if (f == MipFilter::Lanczos) return sinc(x) * sinc(x / kRadius);
  const double r = x / kRadius;
  return sinc(x) * bessel_i0(kKaiserBeta * std::sqrt(1 - r * r)) / bessel_i0(kKaiserBeta);
}

struct Tap {
  int index;
  double weight;
};

// For each of the m outputs of an axis of n inputs, the inputs it reads and their weights.
std::vector<std::vector<Tap>> axis_taps(int n, int m, MipFilter filter, Wrap wrap) {
  const double scale = double(n) / m;
  std::vector<std::vector<Tap>> taps(m);
  for (int j = 0; j < m; ++j) {
    std::vector<Tap>& t = taps[j];
    if (filter == MipFilter::Box) {
      const double lo = j * scale, hi = (j + 1) * scale;
      for (int i = int(std::floor(lo)); i < int(std::ceil(hi)); ++i) {
        const double w = std::min(hi, i + 1.0) - std::max(lo, double(i));
        if (w > 0) t.push_back({std::clamp(i, 0, n - 1), w});
      }
    } else {
      const double c = (j + 0.5) * scale;  // output center in input edge coordinates
      for (int i = int(std::floor(c - kRadius * scale)); i <= int(std::ceil(c + kRadius * scale)); ++i) {
        const double w = kernel(filter, (i + 0.5 - c) / scale);
        if (w != 0) t.push_back({wrap_index(i, n, wrap), w});
      }
    }
    double sum = 0;
    for (const Tap& tap : t) sum += tap.weight;
    for (Tap& tap : t) tap.weight /= sum;  // sum > 0: the central lobe always dominates
  }
  return taps;
}

// Separable resampling of a planar-interleaved buffer (w x h x c doubles) to mw x mh.
std::vector<double> resample(const std::vector<double>& in, int w, int h, int c, int mw, int mh, MipFilter filter,
                             Wrap wrap) {
  const auto tx = axis_taps(w, mw, filter, wrap), ty = axis_taps(h, mh, filter, wrap);
  std::vector<double> mid(size_t(mw) * h * c, 0.0), out(size_t(mw) * mh * c, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const auto& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < mw; ++x) {
        double* o = &mid[(size_t(y) * mw + x) * c];
        for (const Tap& t : tx[x]) {
          const double* p = &in[(size_t(y) * w + t.index) * c];
          for (int k = 0; k < c; ++k) o[k] += t.weight * p[k];
        }
      }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, mh), [&](const auto& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (const Tap& t : ty[y])
        for (int x = 0; x < mw; ++x) {
          double* o = &out[(size_t(y) * mw + x) * c];
          const double* p = &mid[(size_t(t.index) * mw + x) * c];
          for (int k = 0; k < c; ++k) o[k] += t.weight * p[k];
        }
  });
  return out;
}

bool has_alpha(const Image& image) { return image.channels == 2 || image.channels == 4; }

double alpha_coverage(const Image& image, double scale, float cutoff) {
  size_t n = 0;
  const int c = image.channels;
  for (size_t i = c - 1; i < image.pixels.size(); i += c) n += std::min(1.0, image.pixels[i] * scale) >= cutoff;
  return double(n) / (double(image.width) * image.height);
}

// Scales the alpha of `level` so its coverage at `cutoff` matches `target` (binary search on
// the scale; coverage is monotonic in it).
void match_alpha_coverage(Image& level, double target, float cutoff) {
  const double tolerance = 1.0 / (double(level.width) * level.height);
  if (std::abs(alpha_coverage(level, 1.0, cutoff) - target) <= tolerance) return;
  double lo = 0, hi = 1;
  while (alpha_coverage(level, hi, cutoff) < target && hi < 1024) hi *= 2;
  for (int it = 0; it < 24; ++it) {
    const double mid = 0.5 * (lo + hi);
    (alpha_coverage(level, mid, cutoff) < target ? lo : hi) = mid;
  }
  // Coverage is a step function of the scale: take whichever bracket end is closer.
  const double scale =
      std::abs(alpha_coverage(level, lo, cutoff) - target) < std::abs(alpha_coverage(level, hi, cutoff) - target) ? lo : hi;
  const int c = level.channels;
  for (size_t i = c - 1; i < level.pixels.size(); i += c) level.pixels[i] = float(std::min(1.0, level.pixels[i] * scale));
}

void renormalize_normals(Image& image) {
  const int c = image.channels;
  for (size_t i = 0; i + 2 < image.pixels.size(); i += c) {
    float* p = &image.pixels[i];
    Vec3 n = normalize(Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1});
    if (n == Vec3{}) n = {0, 0, 1};
    p[0] = float(n.x * 0.5 + 0.5), p[1] = float(n.y * 0.5 + 0.5), p[2] = float(n.z * 0.5 + 0.5);
  }
}

// downsample without the alpha-coverage step (which needs level 0's coverage).
Image filter_level(const Image& image, const MipOptions& options) {
  const int w = image.width, h = image.height, c = image.channels;
  const int mw = std::max(1, w / 2), mh = std::max(1, h / 2);
  const bool alpha = has_alpha(image);
  // Working channels: colors premultiplied by alpha, plain colors (for texels whose filtered
  // alpha is zero), alpha.
  const int colors = alpha ? c - 1 : c, wc = alpha ? 2 * colors + 1 : c;
  std::vector<double> in(size_t(w) * h * wc);
  for (size_t p = 0; p < size_t(w) * h; ++p) {
    const float* src = &image.pixels[p * c];
    double* dst = &in[p * wc];
    if (!alpha) {
      std::copy_n(src, c, dst);
      continue;
    }
    const double a = src[c - 1];
    for (int k = 0; k < colors; ++k) dst[k] = src[k] * a, dst[colors + k] = src[k];
    dst[wc - 1] = a;
  }
  std::vector<double> out = resample(in, w, h, wc, mw, mh, options.filter, options.wrap);
  Image level(mw, mh, c);
  level.color_space = image.color_space;
  for (size_t p = 0; p < size_t(mw) * mh; ++p) {
    const double* src = &out[p * wc];
    float* dst = &level.pixels[p * c];
    if (!alpha) {
      for (int k = 0; k < c; ++k) dst[k] = float(src[k]);
      continue;
    }
    const double a = std::clamp(src[wc - 1], 0.0, 1.0);
    for (int k = 0; k < colors; ++k) dst[k] = float(a > 1e-6 ? src[k] / src[wc - 1] : src[colors + k]);
    dst[c - 1] = float(a);
  }
  if (options.normal_map) renormalize_normals(level);
  return level;
}

void check(const Image& image, const MipOptions& options) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != size_t(image.width) * image.height * image.channels)
    throw Error("mip: empty or inconsistent image");
  if (options.normal_map && image.channels < 3)
    throw Error("mip: a normal map needs 3 channels, the image has " + std::to_string(image.channels));
}

}  // namespace

MipFilter parse_mip_filter(const std::string& name) {
  if (name == "box") return MipFilter::Box;
  if (name == "kaiser") return MipFilter::Kaiser;
  if (name == "lanczos") return MipFilter::Lanczos;
  throw Error("unknown MIP filter '" + name + "' (box, kaiser, lanczos)");
}

Image downsample(const Image& image, const MipOptions& options) {
  check(image, options);
  if (image.width == 1 && image.height == 1) return image;
  Image level = filter_level(image, options);
  if (has_alpha(image) && options.preserve_alpha_coverage)
    match_alpha_coverage(level, alpha_coverage(image, 1.0, options.alpha_cutoff), options.alpha_cutoff);
  return level;
}

std::vector<Image> build_mip_chain(const Image& image, const MipOptions& options) {
  check(image, options);
  std::vector<Image> levels{image};
  if (options.normal_map) renormalize_normals(levels[0]);
  const bool coverage = has_alpha(image) && options.preserve_alpha_coverage;
  const double target = coverage ? alpha_coverage(image, 1.0, options.alpha_cutoff) : 0.0;
  // Each level is filtered from the previous one before its alpha is rescaled, so scaling
  // errors do not compound down the chain.
  Image previous = levels[0];
  while ((previous.width > 1 || previous.height > 1) &&
         (options.max_levels <= 0 || int(levels.size()) < options.max_levels)) {
    Image next = filter_level(previous, options);
    previous = next;
    if (coverage) match_alpha_coverage(next, target, options.alpha_cutoff);
    levels.push_back(std::move(next));
  }
  return levels;
}

std::filesystem::path mip_level_path(const std::filesystem::path& path, int level) {
  std::filesystem::path out = path;
  out.replace_filename(path.stem().string() + ".mip" + std::to_string(level) + path.extension().string());
  return out;
}

}  // namespace kiln
