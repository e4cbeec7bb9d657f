// Bands of rows joined into the whole image's unfinished bake (see band_join.h).
#include "band_join.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace kiln {

MapStats merge_band_stats(const std::vector<MapStats>& bands) {
  MapStats m = bands.at(0);
  m.rays = m.misses = 0;
  m.samples_max = 0;
  m.seconds = 0;
  double texels = 0, se2 = 0, oct_sum = 0, oct_n = 0;
  std::vector<double> conv_rays(bands[0].convergence.size(), 0), conv_se2(conv_rays.size(), 0);
  for (const MapStats& t : bands) {
    m.rays += t.rays, m.misses += t.misses, m.seconds += t.seconds;
    m.samples_max = std::max(m.samples_max, t.samples_max);
    const double n = t.samples_mean > 0 ? std::round(double(t.rays) / t.samples_mean) : 0;
    texels += n, se2 += t.rms_error * t.rms_error * n;
    for (size_t k = 0; k < t.convergence.size() && k < conv_rays.size() && n > 0; ++k)
      conv_rays[k] += std::round(t.convergence[k].first * n), conv_se2[k] += t.convergence[k].second * t.convergence[k].second * n;
    if (t.octaves) {
      oct_sum += t.octaves->first * n, oct_n += n;
      m.octaves->second = std::min(m.octaves->second, t.octaves->second);
    }
  }
  m.samples_mean = texels > 0 ? double(m.rays) / texels : 0;
  m.rms_error = texels > 0 ? std::sqrt(se2 / texels) : 0;
  for (size_t k = 0; k < conv_rays.size(); ++k)
    m.convergence[k] = texels > 0 ? std::pair{conv_rays[k] / texels, std::sqrt(conv_se2[k] / texels)} : std::pair{0.0, 0.0};
  if (m.octaves && oct_n > 0) m.octaves->first = oct_sum / oct_n;
  return m;
}

namespace detail {

namespace {

template <class T>
void put_rows(std::vector<T>& whole, const std::vector<T>& band, size_t at) {
  if (!band.empty()) std::memcpy(whole.data() + at, band.data(), band.size() * sizeof(T));
}

}  // namespace

void BandJoin::add(BakeResult band, int first_row) {
  const size_t texels = size_t(width_) * height_, at = size_t(first_row) * width_;
  if (first_) {
    // Per triangle and per run the same in every band (counts, matching, warnings); per texel
    // and sample each band's own, summed below.
    whole_.raster = band.raster;
    whole_.raster.covered_texels = whole_.raster.overlapping_samples = whole_.raster.conservative_samples = 0;
    whole_.objects_without_uvs = band.objects_without_uvs;
    whole_.matched_pairs = band.matched_pairs;
    whole_.warnings = band.warnings;
    if (!band.missed.empty()) whole_.missed.assign(texels, 0);
    whole_.unfinished.resize(band.unfinished.size());
    stats_.resize(band.unfinished.size());
    for (size_t i = 0; i < band.unfinished.size(); ++i) {
      const UnfinishedMap& b = band.unfinished[i];
      UnfinishedMap& w = whole_.unfinished[i];
      w.kind = b.kind;
      w.map.name = b.map.name, w.map.type = b.map.type, w.map.extension = b.map.extension, w.map.pad = b.map.pad;
      if (!b.raw.empty() || b.map.image.pixels.empty()) {
        w.raw.assign(texels, 0.0);
      } else {
        w.map.image = Image(width_, height_, b.map.image.channels);
        w.map.image.color_space = b.map.image.color_space;
      }
      w.filled.assign(texels, 0);
    }
    first_ = false;
  }
  for (size_t i = 0; i < band.unfinished.size(); ++i) {
    UnfinishedMap& b = band.unfinished[i];
    UnfinishedMap& w = whole_.unfinished[i];
    if (!w.raw.empty())
      put_rows(w.raw, b.raw, at);
    else
      put_rows(w.map.image.pixels, b.map.image.pixels, at * w.map.image.channels);
    put_rows(w.filled, b.filled, at);
    w.raw_range = {std::min(w.raw_range.first, b.raw_range.first), std::max(w.raw_range.second, b.raw_range.second)};
    for (const std::string& warning : b.map.warnings)
      if (std::find(w.map.warnings.begin(), w.map.warnings.end(), warning) == w.map.warnings.end())
        w.map.warnings.push_back(warning);
    stats_[i].push_back(std::move(b.stats));
  }
  if (!whole_.missed.empty()) put_rows(whole_.missed, band.missed, at);
  whole_.raster.covered_texels += band.raster.covered_texels;
  whole_.raster.overlapping_samples += band.raster.overlapping_samples;
  whole_.raster.conservative_samples += band.raster.conservative_samples;
  whole_.primary_rays += band.primary_rays;
  whole_.covered_samples += band.covered_samples;
  whole_.missed_samples += band.missed_samples;
  whole_.missed_texels += band.missed_texels;
  whole_.seconds_raster += band.seconds_raster;
  whole_.seconds_scene += band.seconds_scene;
  whole_.seconds_maps += band.seconds_maps;
  whole_.seconds_primary += band.seconds_primary;
}

BakeResult BandJoin::take() {
  for (size_t i = 0; i < stats_.size(); ++i) whole_.unfinished[i].stats = merge_band_stats(stats_[i]);
  return std::move(whole_);
}

}  // namespace detail
}  // namespace kiln
