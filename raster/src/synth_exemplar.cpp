// Exemplar-based synthesis (kiln/raster/synth.h): parallel controllable texture synthesis after
// Lefebvre and Hoppe 2005. The output is a map of exemplar coordinates S, built coarse to fine
// over a Gaussian stack of the exemplar (every level at full resolution, level l blurred to the
// scale h_l = 2^(L-l)): each level upsamples the coarser level's coordinates (each pixel's four
// children continue its patch), jitters them by a hash of the seed and the pixel, and corrects
// them by neighbourhood matching (Wei and Levoy 2000) over k-coherence candidates (Tong et al.
// 2002): the exemplar pixels whose neighbourhoods are nearest to those that the output's
// neighbours already copy. Corrections run in four interleaved sub-passes that read only the
// previous sub-pass's result, so every pixel is a function of the seed alone and any thread
// count gives the same bytes. Output neighbourhoods wrap around the output, so it tiles. The
// finest level copies exemplar pixels as they are, so the output holds only exemplar values.
//
// Written here rather than taken from a library: Debian packages no texture synthesis library
// (the k-nearest neighbour search is nanoflann's, the PCA Eigen's).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nanoflann.hpp>

#include "kiln/mesh/error.h"
#include "kiln/raster/synth.h"
#include "synth_util.h"
#include "pixel_encoding.h"

namespace kiln {

namespace {

constexpr int kMaxSize = 16384;

struct Coord {
  int x = 0, y = 0;
};

double hash_unit(uint32_t seed, uint64_t index) { return detail::hash_unit(seed, index, 0xd1b54a32d192ed03ULL); }
using detail::for_rows;

int wrap(int v, int n) { return ((v % n) + n) % n; }

// The exemplar's values in the space the neighbourhoods are compared in: as its file stored
// them (sRGB-encoded colour for an sRGB image, roughly perceptual), alpha as it is.
Image matching_values(const Image& exemplar) {
  Image m = exemplar;
  if (exemplar.color_space != ColorSpace::sRGB) return m;
  const int c = m.channels;
  for (size_t i = 0; i < m.pixels.size(); ++i)
    if (!(detail::has_alpha(c) && int(i % c) == c - 1))
      m.pixels[i] = float(detail::srgb_encode(std::clamp(m.pixels[i], 0.0f, 1.0f)));
  return m;
}

// One binomial (1 4 6 4 1)/16 pass along x or y with taps `step` pixels apart, edges clamped:
// applied with step h to the level of scale h, it gives the level of scale 2h (a trous).
Image binomial_pass(const Image& in, int step, bool along_x) {
  static constexpr float kTaps[5] = {1 / 16.f, 4 / 16.f, 6 / 16.f, 4 / 16.f, 1 / 16.f};
  Image out(in.width, in.height, in.channels);
  out.color_space = in.color_space;
  for_rows(in.height, [&](int y) {
    for (int x = 0; x < in.width; ++x) {
      float* o = out.at(x, y);
      for (int t = 0; t < 5; ++t) {
        const int d = (t - 2) * step;
        const float* s = along_x ? in.at(std::clamp(x + d, 0, in.width - 1), y)
                                 : in.at(x, std::clamp(y + d, 0, in.height - 1));
        for (int c = 0; c < in.channels; ++c) o[c] += kTaps[t] * s[c];
      }
    }
  });
  return out;
}

// stack[l] is the exemplar blurred to scale 2^(levels-1-l); stack.back() is the exemplar itself.
std::vector<Image> gaussian_stack(const Image& finest, int levels) {
  std::vector<Image> stack(levels);
  stack[levels - 1] = finest;
  for (int l = levels - 1; l > 0; --l) {
    const int h = 1 << (levels - 1 - l);
    stack[l - 1] = binomial_pass(binomial_pass(stack[l], h, true), h, false);
  }
  return stack;
}

// The n x n neighbourhood vectors of one level: value (dx, dy) of pixel u's vector is the level
// at u + h (dx, dy), edges clamped, weighted by a Gaussian falloff (Wei and Levoy weight the
// centre most), stored sqrt-weighted so a plain squared distance is the weighted one.
struct Neighbourhoods {
  int n = 0, channels = 0, dims = 0;
  std::vector<float> weights;  // sqrt weight per window offset
  std::vector<float> values;   // dims per exemplar pixel
  const float* of(int index) const { return values.data() + size_t(index) * dims; }
};

std::vector<float> window_weights(int n) {
  std::vector<float> w(size_t(n) * n);
  const double sigma = n / 3.0;
  const int r = n / 2;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      w[size_t(dy + r) * n + dx + r] = float(std::sqrt(std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma))));
  return w;
}

Neighbourhoods exemplar_neighbourhoods(const Image& level, int n, int h) {
  Neighbourhoods nb;
  nb.n = n;
  nb.channels = level.channels;
  nb.dims = n * n * level.channels;
  nb.weights = window_weights(n);
  nb.values.resize(size_t(level.width) * level.height * nb.dims);
  const int r = n / 2;
  for_rows(level.height, [&](int y) {
    for (int x = 0; x < level.width; ++x) {
      float* v = nb.values.data() + (size_t(y) * level.width + x) * nb.dims;
      for (int k = 0; k < n * n; ++k) {
        const int sx = std::clamp(x + h * (k % n - r), 0, level.width - 1);
        const int sy = std::clamp(y + h * (k / n - r), 0, level.height - 1);
        const float* s = level.at(sx, sy);
        for (int c = 0; c < level.channels; ++c) *v++ = nb.weights[k] * s[c];
      }
    }
  });
  return nb;
}

float squared_distance(const float* a, const float* b, int dims) {
  float sum = 0.0f;
  for (int i = 0; i < dims; ++i) {
    const float d = a[i] - b[i];
    sum += d * d;
  }
  return sum;
}

// The neighbourhoods projected on their first principal components, for the k-d tree: a tree
// search is only fast in a few dimensions (Lefebvre and Hoppe use 8).
struct Projected {
  int dims = 0;
  std::vector<float> points;
  // nanoflann's dataset interface
  size_t kdtree_get_point_count() const { return points.size() / dims; }
  float kdtree_get_pt(size_t i, size_t d) const { return points[i * dims + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

Projected principal_projection(const Neighbourhoods& nb, int count, int components) {
  // The covariance from at most ~16k neighbourhoods on a regular stride: plenty for the first
  // few components, and bounded work for large exemplars.
  const int stride = std::max(1, count / 16384);
  const int d = nb.dims;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
  int samples = 0;
  for (int i = 0; i < count; i += stride, ++samples)
    mean += Eigen::Map<const Eigen::VectorXf>(nb.of(i), d).cast<double>();
  mean /= samples;
  for (int i = 0; i < count; i += stride) {
    const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXf>(nb.of(i), d).cast<double>() - mean;
    cov.selfadjointView<Eigen::Lower>().rankUpdate(v);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov.selfadjointView<Eigen::Lower>());
  components = std::min(components, d);
  // Eigenvalues come in increasing order: the last columns are the principal axes.
  const Eigen::MatrixXf axes = eig.eigenvectors().rightCols(components).cast<float>();
  const Eigen::VectorXf meanf = mean.cast<float>();
  Projected p;
  p.dims = components;
  p.points.resize(size_t(count) * components);
  tbb::parallel_for(tbb::blocked_range<int>(0, count), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i < r.end(); ++i)
      Eigen::Map<Eigen::VectorXf>(p.points.data() + size_t(i) * components, components) =
          axes.transpose() * (Eigen::Map<const Eigen::VectorXf>(nb.of(i), d) - meanf);
  });
  return p;
}

// The k-coherence sets of one level: for each exemplar pixel, itself and then the k - 1 pixels
// whose neighbourhoods are nearest to its own (Tong et al. 2002), none within a window's radius
// of it (those would repeat the same patch shifted). Found among the 4k nearest by the
// projection, ranked by the full distance.
std::vector<int> coherence_sets(const Neighbourhoods& nb, int width, int height, int k) {
  const int count = width * height;
  std::vector<int> sets(size_t(count) * k, -1);
  const Projected p = principal_projection(nb, count, 8);
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Projected>, Projected, -1, uint32_t>;
  Tree tree(p.dims, p, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const int query = std::min(count, 4 * k + 8);
  const int exclusion = nb.n / 2;
  tbb::parallel_for(tbb::blocked_range<int>(0, count), [&](const tbb::blocked_range<int>& r) {
    std::vector<uint32_t> found(query);
    std::vector<float> dist(query);
    std::vector<std::pair<float, int>> ranked;
    for (int i = r.begin(); i < r.end(); ++i) {
      int* set = sets.data() + size_t(i) * k;
      set[0] = i;
      const size_t got = tree.knnSearch(p.points.data() + size_t(i) * p.dims, query, found.data(), dist.data());
      ranked.clear();
      for (size_t j = 0; j < got; ++j) {
        const int o = int(found[j]);
        if (std::abs(o % width - i % width) <= exclusion && std::abs(o / width - i / width) <= exclusion) continue;
        ranked.emplace_back(squared_distance(nb.of(i), nb.of(o), nb.dims), o);
      }
      std::sort(ranked.begin(), ranked.end());  // ties by index: the same order on every run
      for (int j = 1; j < k && j - 1 < int(ranked.size()); ++j) set[j] = ranked[j - 1].second;
    }
  });
  return sets;
}

// The coordinate map of one output level, n x n pixels, wrapping.
struct CoordMap {
  int size = 0;
  std::vector<Coord> at;
  Coord& operator()(int x, int y) { return at[size_t(wrap(y, size)) * size + wrap(x, size)]; }
  const Coord& operator()(int x, int y) const { return at[size_t(wrap(y, size)) * size + wrap(x, size)]; }
};

struct Level {
  const Image* values;  // the stack level, matching values
  Neighbourhoods neighbourhoods;
  std::vector<int> coherence;
  int coherence_k = 0;
  int h = 1;
};

// The output's neighbourhood of pixel (x, y), in the layout of Neighbourhoods::values: what
// the exemplar holds at the coordinates its n x n neighbours copy.
void gather(const CoordMap& s, const Level& level, int x, int y, float* out) {
  const Neighbourhoods& nb = level.neighbourhoods;
  const int r = nb.n / 2;
  for (int k = 0; k < nb.n * nb.n; ++k) {
    const Coord c = s(x + k % nb.n - r, y + k / nb.n - r);
    const float* v = level.values->at(c.x, c.y);
    for (int ch = 0; ch < nb.channels; ++ch) *out++ = nb.weights[k] * v[ch];
  }
}

// The best k-coherence candidate for pixel (x, y): for each 3 x 3 neighbour, the pixels that
// continue the neighbour's patch, or a patch like it, to (x, y).
Coord best_candidate(const CoordMap& s, const Level& level, int x, int y, std::vector<float>& scratch,
                     std::vector<int>& tried) {
  const Image& e = *level.values;
  scratch.resize(level.neighbourhoods.dims);
  gather(s, level, x, y, scratch.data());
  tried.clear();
  Coord best = s(x, y);
  float best_distance = INFINITY;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const Coord v = s(x + dx, y + dy);
      const int* set = level.coherence.data() + (size_t(v.y) * e.width + v.x) * level.coherence_k;
      for (int j = 0; j < level.coherence_k && set[j] >= 0; ++j) {
        const int cx = set[j] % e.width - level.h * dx, cy = set[j] / e.width - level.h * dy;
        if (cx < 0 || cy < 0 || cx >= e.width || cy >= e.height) continue;
        const int index = cy * e.width + cx;
        if (std::find(tried.begin(), tried.end(), index) != tried.end()) continue;
        tried.push_back(index);
        const float d = squared_distance(scratch.data(), level.neighbourhoods.of(index), level.neighbourhoods.dims);
        if (d < best_distance) best_distance = d, best = {cx, cy};
      }
    }
  return best;
}

// One correction pass: four sub-passes over the pixels of each parity (x mod 2, y mod 2), each
// reading only the map the previous one left (Lefebvre and Hoppe's sub-pass order).
void correct(CoordMap& s, const Level& level) {
  for (int sub = 0; sub < 4; ++sub) {
    CoordMap next = s;
    const int px = sub & 1, py = sub >> 1;
    tbb::parallel_for(tbb::blocked_range<int>(0, s.size), [&](const tbb::blocked_range<int>& rows) {
      std::vector<float> scratch;
      std::vector<int> tried;
      for (int y = rows.begin(); y < rows.end(); ++y) {
        if ((y & 1) != py) continue;
        for (int x = px; x < s.size; x += 2) next(x, y) = best_candidate(s, level, x, y, scratch, tried);
      }
    });
    s = std::move(next);
  }
}

// Coarsest level: every pixel an independent uniform exemplar coordinate.
CoordMap random_coordinates(int size, int width, int height, uint32_t seed) {
  CoordMap s{size, std::vector<Coord>(size_t(size) * size)};
  for (size_t i = 0; i < s.at.size(); ++i)
    s.at[i] = {std::min(width - 1, int(hash_unit(seed, 2 * i) * width)),
               std::min(height - 1, int(hash_unit(seed, 2 * i + 1) * height))};
  return s;
}

// The next finer level: child (2x + i, 2y + j) continues its parent's patch, h apart from its
// siblings, then moves by jitter * h * (a hash in [-1, 1]), rounded; coordinates stay inside.
CoordMap upsample_and_jitter(const CoordMap& coarse, int size, int h, double jitter, int width, int height,
                             uint32_t seed, int level) {
  CoordMap s{size, std::vector<Coord>(size_t(size) * size)};
  const int lo = h == 1 ? -1 : -h / 2, hi = h == 1 ? 0 : h / 2;
  const uint64_t stream = uint64_t(level) << 40;
  for_rows(size, [&](int y) {
    for (int x = 0; x < size; ++x) {
      const Coord p = coarse(x / 2, y / 2);
      const uint64_t i = stream + 2 * (uint64_t(y) * size + x);
      const int jx = int(std::floor(h * jitter * (2 * hash_unit(seed, i) - 1) + 0.5));
      const int jy = int(std::floor(h * jitter * (2 * hash_unit(seed, i + 1) - 1) + 0.5));
      s(x, y) = {std::clamp(p.x + (x & 1 ? hi : lo) + jx, 0, width - 1),
                 std::clamp(p.y + (y & 1 ? hi : lo) + jy, 0, height - 1)};
    }
  });
  return s;
}

// Levels when not set: enough that the coarsest neighbourhood spans the exemplar (7 x 32 pixels
// over a 128-pixel exemplar), so its large features are matched, not only its texels.
int automatic_levels(int width, int height, int n) {
  const double ratio = double(std::min(width, height)) / n;
  return ratio < 2 ? 1 : int(std::floor(std::log2(ratio))) + 1;
}

void check(const Image& exemplar, const ExemplarSynthSettings& st) {
  const std::string what = "exemplar synthesis: ";
  if (st.size < 1 || st.size > kMaxSize)
    throw Error(what + "size " + std::to_string(st.size) + " is outside 1.." + std::to_string(kMaxSize));
  if (st.neighborhood < 3 || st.neighborhood % 2 == 0 || st.neighborhood > 31)
    throw Error(what + "neighborhood " + std::to_string(st.neighborhood) + " is not an odd width in 3..31");
  if (exemplar.empty() || exemplar.channels < 1 || exemplar.channels > 4)
    throw Error(what + "the exemplar has no pixels or " + std::to_string(exemplar.channels) + " channels (1 to 4 taken)");
  if (exemplar.width < st.neighborhood || exemplar.height < st.neighborhood)
    throw Error(what + "exemplar " + std::to_string(exemplar.width) + "x" + std::to_string(exemplar.height) +
                " is smaller than the " + std::to_string(st.neighborhood) + "x" + std::to_string(st.neighborhood) +
                " neighborhood");
  if (st.levels < 0 || st.levels > 16) throw Error(what + "levels " + std::to_string(st.levels) + " is outside 0..16");
  if (st.coherence < 1 || st.coherence > 16)
    throw Error(what + "coherence " + std::to_string(st.coherence) + " is outside 1..16");
  if (st.correction_passes < 0 || st.correction_passes > 8)
    throw Error(what + "correction passes " + std::to_string(st.correction_passes) + " is outside 0..8");
  if (!(st.jitter >= 0 && st.jitter <= 1)) throw Error(what + "jitter " + std::to_string(st.jitter) + " is outside 0..1");
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

Image synthesize_exemplar(const Image& exemplar, const ExemplarSynthSettings& settings, SynthInfo* info) {
  check(exemplar, settings);
  const int n = settings.neighborhood, w = exemplar.width, hgt = exemplar.height;
  const int levels = settings.levels > 0 ? settings.levels : automatic_levels(w, hgt, n);
  const std::vector<Image> stack = gaussian_stack(matching_values(exemplar), levels);

  CoordMap s;
  for (int l = 0; l < levels; ++l) {
    const int h = 1 << (levels - 1 - l);
    const int size = (settings.size + h - 1) / h;
    s = l == 0 ? random_coordinates(size, w, hgt, settings.seed)
               : upsample_and_jitter(s, size, h, settings.jitter, w, hgt, settings.seed, l);
    Level level{&stack[l], exemplar_neighbourhoods(stack[l], n, h), {}, settings.coherence, h};
    level.coherence = coherence_sets(level.neighbourhoods, w, hgt, settings.coherence);
    for (int pass = 0; pass < settings.correction_passes; ++pass) correct(s, level);
  }

  Image out(settings.size, settings.size, exemplar.channels);
  out.color_space = exemplar.color_space;
  for_rows(settings.size, [&](int y) {
    for (int x = 0; x < settings.size; ++x) {
      const Coord c = s(x, y);
      std::copy_n(exemplar.at(c.x, c.y), exemplar.channels, out.at(x, y));
    }
  });
  if (info) {
    auto& m = info->metadata;
    m.emplace_back("exemplar", std::to_string(w) + "x" + std::to_string(hgt));
    m.emplace_back("neighborhood", std::to_string(n));
    m.emplace_back("levels", std::to_string(levels));
    m.emplace_back("coherence", std::to_string(settings.coherence));
    m.emplace_back("correction_passes", std::to_string(settings.correction_passes));
    m.emplace_back("jitter", number(settings.jitter));
    m.emplace_back("seed", std::to_string(settings.seed));
  }
  return out;
}

}  // namespace kiln
