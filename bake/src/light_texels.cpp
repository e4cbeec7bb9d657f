// A light bake's texels (light_texels.h): passes added together, and band bytes. Band bytes: a
// header of the image's shape, then the band's per-texel arrays in ImageTexels order, then each
// row's counters (the convergence counters have a length per row).
#include "light_texels.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "kiln/mesh/error.h"
#include "scene_geometry.h"

namespace kiln::detail {

namespace {

// Written field by field: a struct's padding bytes would make the bytes differ between runs.
struct BandHeader {
  int32_t width = 0, rows = 0, begin = 0, end = 0;
  uint64_t groups = 0;
  uint8_t directional = 0;
};

template <class T>
void put(std::string& out, const T* p, size_t n) {
  out.append(reinterpret_cast<const char*>(p), n * sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& what) : bytes_(bytes), what_(what) {}
  template <class T>
  void get(T* p, size_t n) {
    if (at_ + n * sizeof(T) > bytes_.size()) throw Error(what_ + ": light texels cut short");
    std::memcpy(reinterpret_cast<char*>(p), bytes_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  const std::string& what_;
  size_t at_ = 0;
};

}  // namespace

double texel_luminance(const ImageTexels& t, size_t i) {
  const size_t G = std::max<size_t>(t.groups, 1);
  Vec3 sum{};
  for (size_t q = 0; q < G; ++q) sum += t.irr[i * G + q];
  return luminance(sum);
}

double mean_samples(const ImageTexels& t) {
  double sum = 0;
  size_t covered = 0;
  for (size_t i = 0; i < t.filled.size(); ++i)
    if (t.filled[i]) sum += t.used[i], ++covered;
  return covered ? sum / double(covered) : 0.0;
}

void add_samples(ImageTexels& a, const ImageTexels& b) {
  const size_t G = std::max<size_t>(a.groups, 1);
  for (size_t i = 0; i < a.filled.size(); ++i) {
    if (!a.filled[i] || !b.used[i]) continue;
    const double wa = double(a.used[i]) / (a.used[i] + b.used[i]), wb = 1 - wa;
    Vec3 total{};
    for (size_t q = 0; q < G; ++q) {
      a.irr[i * G + q] = a.irr[i * G + q] * wa + b.irr[i * G + q] * wb;
      a.lit[i * G + q] = a.lit[i * G + q] * wa + b.lit[i * G + q] * wb;
      total += a.irr[i * G + q];
    }
    if (!a.sh_irr.empty())
      for (int k = 0; k < 4; ++k) {
        a.sh_irr[i].c[k] = a.sh_irr[i].c[k] * wa + b.sh_irr[i].c[k] * wb;
        a.sh_lit[i].c[k] = a.sh_lit[i].c[k] * wa + b.sh_lit[i].c[k] * wb;
      }
    a.error[i] = float(std::hypot(wa * a.error[i], wb * b.error[i]));
    const double lum = luminance(total);
    a.rel_error2[i] = lum > 0 ? float(double(a.error[i]) * a.error[i] / (lum * lum)) : -1.0f;
    a.used[i] += b.used[i];
  }
  for (size_t y = 0; y < a.row_rays.size(); ++y) {
    for (size_t q = 0; q < a.row_rays[y].size(); ++q) a.row_rays[y][q] += b.row_rays[y][q];
    for (size_t q = 0; q < a.row_shared[y].size(); ++q) a.row_shared[y][q] += b.row_shared[y][q];
    a.row_leaks[y].rays += b.row_leaks[y].rays;
  }
}

std::string band_bytes(const ImageTexels& t, int first_row, int image_rows) {
  const BandHeader h{t.width, image_rows, first_row, first_row + t.rows(), t.groups, uint8_t(!t.sh_irr.empty())};
  std::string out;
  for (int32_t v : {h.width, h.rows, h.begin, h.end}) put(out, &v, 1);
  put(out, &h.groups, 1);
  put(out, &h.directional, 1);
  const size_t k = std::max<size_t>(t.groups, 1), first = 0, n = t.filled.size();
  put(out, t.irr.data() + first * k, n * k);
  put(out, t.lit.data() + first * k, n * k);
  put(out, t.error.data() + first, n);
  put(out, t.rel_error2.data() + first, n);
  put(out, t.used.data() + first, n);
  put(out, t.filled.data() + first, n);
  if (h.directional) put(out, t.sh_irr.data() + first, n), put(out, t.sh_lit.data() + first, n);
  for (int y = 0; y < t.rows(); ++y) {
    put(out, t.row_rays[y].data(), t.row_rays[y].size());
    put(out, t.row_shared[y].data(), t.row_shared[y].size());
    put(out, &t.row_leaks[y], 1);
    const uint64_t c = t.row_conv_sum[y].size();
    put(out, &c, 1);
    put(out, t.row_conv_sum[y].data(), c);
    put(out, t.row_conv_n[y].data(), c);
  }
  return out;
}

void read_band(const std::string& bytes, ImageTexels& t, std::vector<uint8_t>& claimed, const std::string& what) {
  Reader r(bytes, what);
  BandHeader h;
  for (int32_t* v : {&h.width, &h.rows, &h.begin, &h.end}) r.get(v, 1);
  r.get(&h.groups, 1);
  r.get(&h.directional, 1);
  if (h.width != t.width || h.rows != t.rows() || h.groups != t.groups || bool(h.directional) != !t.sh_irr.empty() ||
      !(0 <= h.begin && h.begin <= h.end && h.end <= t.rows()))
    throw Error(what + ": light texels of another image (" + std::to_string(h.width) + "x" + std::to_string(h.rows) +
                ", " + std::to_string(h.groups) + " sources) than this bake's (" + std::to_string(t.width) + "x" +
                std::to_string(t.rows()) + ", " + std::to_string(t.groups) + ")");
  for (int y = h.begin; y < h.end; ++y) {
    if (claimed[size_t(y)]) throw Error(what + ": row " + std::to_string(y) + " is in two bands");
    claimed[size_t(y)] = 1;
  }
  const size_t k = std::max<size_t>(t.groups, 1), first = size_t(h.begin) * t.width;
  const size_t n = size_t(h.end - h.begin) * t.width;
  r.get(t.irr.data() + first * k, n * k);
  r.get(t.lit.data() + first * k, n * k);
  r.get(t.error.data() + first, n);
  r.get(t.rel_error2.data() + first, n);
  r.get(t.used.data() + first, n);
  r.get(t.filled.data() + first, n);
  if (h.directional) r.get(t.sh_irr.data() + first, n), r.get(t.sh_lit.data() + first, n);
  for (int y = h.begin; y < h.end; ++y) {
    r.get(t.row_rays[y].data(), t.row_rays[y].size());
    r.get(t.row_shared[y].data(), t.row_shared[y].size());
    r.get(&t.row_leaks[y], 1);
    uint64_t c = 0;
    r.get(&c, 1);
    if (c > 64) throw Error(what + ": light texels corrupt (a row with " + std::to_string(c) + " convergence points)");
    t.row_conv_sum[y].resize(c);
    t.row_conv_n[y].resize(c);
    r.get(t.row_conv_sum[y].data(), c);
    r.get(t.row_conv_n[y].data(), c);
  }
  if (!r.done()) throw Error(what + ": light texels have trailing bytes");
}

}  // namespace kiln::detail
