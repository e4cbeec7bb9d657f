#include "kiln/pipeline/compare.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "files.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

struct MeasureInfo {
  Measure measure;
  const char* name;
  const char* unit;
};
constexpr MeasureInfo kMeasures[] = {
    {Measure::Normal, "normal", "degrees"},
    {Measure::NormalObject, "normal-object", "degrees"},
    {Measure::Color, "color", "linear"},
    {Measure::Data, "data", "value"},
    {Measure::Id, "id", "mismatch"},
};

const MeasureInfo& info(Measure m) {
  for (const MeasureInfo& i : kMeasures)
    if (i.measure == m) return i;
  return kMeasures[3];
}

// The measure kiln's map names imply.
std::optional<Measure> measure_of_map(const std::string& name) {
  if (name == "normal") return Measure::Normal;
  if (name == "normal-object" || name == "bent-normal") return Measure::NormalObject;
  if (name == "color" || name == "texture" || name == "irradiance" || name == "lightmap") return Measure::Color;
  if (name == "id") return Measure::Id;
  if (name == "position" || name == "coverage" || name == "height" || name == "ao" || name == "ao-error" ||
      name == "thickness" || name == "miss" || name == "curvature" || name == "sh" || name == "dir")
    return Measure::Data;
  return std::nullopt;
}

bool nonzero(const float* p, int channels) {
  for (int c = 0; c < channels; ++c)
    if (p[c] != 0.0f) return true;
  return false;
}

constexpr double kDegrees = 57.29577951308232;

// Angle in degrees between the normals stored in a and b (v = n*0.5+0.5); a zero vector is
// 0° from another zero vector and 180° from anything else.
// A tangent-space texel of a two-channel map (2 channels, or B = 0: z = -1, which no
// tangent-space normal has; kiln/bake/bump.h) has its z rebuilt, z = sqrt(1 - x² - y²).
void decode_normal(const float* p, int channels, bool tangent, double n[3]) {
  n[0] = n[1] = n[2] = 0;
  for (int c = 0; c < std::min(channels, 3); ++c) n[c] = 2.0 * p[c] - 1.0;
  if (tangent && (channels == 2 || p[2] == 0.0f)) n[2] = std::sqrt(std::max(0.0, 1 - n[0] * n[0] - n[1] * n[1]));
}

double normal_angle(const float* a, const float* b, int a_channels, int b_channels, bool tangent, bool a_down,
                    bool b_down) {
  double u[3], v[3];
  decode_normal(a, a_channels, tangent, u);
  decode_normal(b, b_channels, tangent, v);
  if (a_down) u[1] = -u[1];
  if (b_down) v[1] = -v[1];
  double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  double lv = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (lu < 1e-9 || lv < 1e-9) return lu < 1e-9 && lv < 1e-9 ? 0.0 : 180.0;
  // atan2 of |u x v| and u.v: accurate at small angles, where acos of the dot is not.
  double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
  double cross = std::sqrt(cx * cx + cy * cy + cz * cz);
  double dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  return std::atan2(cross, dot) * kDegrees;
}

double texel_error(Measure m, const float* a, const float* b, int channels, int b_channels, const CompareOptions& o) {
  switch (m) {
    case Measure::Normal:
    case Measure::NormalObject:
      return normal_angle(a, b, channels, b_channels, m == Measure::Normal, o.normal_y_down_a, o.normal_y_down_b);
    case Measure::Color: {
      int rgb = std::min(channels, 3);
      double sq = 0;
      for (int c = 0; c < rgb; ++c) sq += double(a[c] - b[c]) * double(a[c] - b[c]);
      double e = std::sqrt(sq);
      if (channels >= 4) e = std::max(e, double(std::fabs(a[3] - b[3])));
      return e;
    }
    case Measure::Data: {
      double e = 0;
      for (int c = 0; c < channels; ++c) e = std::max(e, double(std::fabs(double(a[c]) - double(b[c]))));
      return e;
    }
    case Measure::Id:
      for (int c = 0; c < channels; ++c)
        if (a[c] != b[c]) return 1.0;
      return 0.0;
  }
  return 0.0;
}

std::string size_text(const Image& i) { return std::to_string(i.width) + "x" + std::to_string(i.height); }

// sRGB 8-bit code -> linear.
float srgb_to_linear(double code) {
  double c = code / 255.0;
  return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

// Viridis at nine control points (sRGB codes).
constexpr double kRamp[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},  {44, 113, 142}, {33, 144, 141},
                                {39, 173, 129}, {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
constexpr double kGrey = 128;

std::string hex(const double rgb[3]) {
  char s[8];
  std::snprintf(s, sizeof s, "#%02x%02x%02x", int(rgb[0]), int(rgb[1]), int(rgb[2]));
  return s;
}

nlohmann::json stats_object(const CompareStats& s) {
  nlohmann::json j = {{"measure", measure_name(s.measure)},
                      {"unit", s.unit},
                      {"count", s.count},
                      {"over", s.over},
                      {"mean", s.mean},
                      {"rms", s.rms},
                      {"p50", s.p50},
                      {"p99", s.p99},
                      {"max", s.max},
                      {"tolerance", s.tolerance},
                      {"max_over", s.max_over},
                      {"pass", s.passed}};
  if (s.max_x >= 0) j["max_texel"] = {s.max_x, s.max_y};
  return j;
}

}  // namespace

const char* measure_name(Measure m) { return info(m).name; }
const char* measure_unit(Measure m) { return info(m).unit; }

std::optional<Measure> find_measure(const std::string& name) {
  for (const MeasureInfo& i : kMeasures)
    if (name == i.name) return i.measure;
  return std::nullopt;
}

Measure default_measure(const fs::path& file, const Image& image) {
  const std::string stem = file.stem().string();
  if (auto m = measure_of_map(stem)) return *m;
  // <object>_<map>[_<light>] and <map>_sh / <map>_dir: a spherical-harmonics or direction
  // file is data whatever map it belongs to.
  std::vector<std::string> parts;
  std::stringstream ss(stem);
  for (std::string p; std::getline(ss, p, '_');) parts.push_back(p);
  if (parts.size() > 1) {
    for (const std::string& p : parts)
      if (p == "sh" || p == "dir") return Measure::Data;
    for (const std::string& p : parts)
      if (auto m = measure_of_map(p)) return *m;
  }
  return image.color_space == ColorSpace::sRGB ? Measure::Color : Measure::Data;
}

Comparison compare_images(const Image& a, const Image& b, const CompareOptions& options, const std::string& a_name,
                          const std::string& b_name) {
  const std::string both = a_name + " and " + b_name;
  if (a.width != b.width || a.height != b.height)
    throw Error(both + ": sizes differ: " + size_text(a) + " and " + size_text(b));
  const Measure m = options.measure.value_or(Measure::Data);
  // A two-channel tangent-space map (2 channels) compares with a 3-channel one.
  const bool two_and_three = m == Measure::Normal && std::min(a.channels, b.channels) == 2 && std::max(a.channels, b.channels) >= 3;
  if (a.channels != b.channels && !two_and_three)
    throw Error(both + ": channel counts differ: " + std::to_string(a.channels) + " and " + std::to_string(b.channels));
  for (size_t i = 0; i < options.masks.size(); ++i)
    if (options.masks[i].width != a.width || options.masks[i].height != a.height)
      throw Error(both + ": mask " + std::to_string(i + 1) + " is " + size_text(options.masks[i]) + ", the maps " +
                  size_text(a));
  if ((m == Measure::Normal && std::min(a.channels, b.channels) < 2) || (m == Measure::NormalObject && a.channels < 3))
    throw Error(both + ": a normal map needs 3 channels (2 for a tangent-space map), these have " +
                std::to_string(a.channels));

  Comparison r;
  r.width = a.width;
  r.height = a.height;
  CompareStats& s = r.stats;
  s.measure = m;
  s.unit = measure_unit(m);
  s.tolerance_given = options.tolerance.has_value();
  s.tolerance = options.tolerance.value_or(0.0);
  s.max_over = options.max_over;
  const size_t texels = size_t(a.width) * a.height;
  r.error.assign(texels, std::numeric_limits<float>::quiet_NaN());

  std::vector<double> values;
  double sum = 0, sq = 0;
  for (size_t i = 0; i < texels; ++i) {
    const float* pa = a.pixels.data() + i * a.channels;
    const float* pb = b.pixels.data() + i * b.channels;
    bool covered = false;
    for (const Image& mask : options.masks) covered = covered || mask.pixels[i * mask.channels] > 0.0f;
    if (options.masks.empty() || options.include_padding)
      covered = covered || nonzero(pa, a.channels) || nonzero(pb, b.channels);
    if (!covered) continue;
    double e = texel_error(m, pa, pb, a.channels, b.channels, options);
    r.error[i] = float(e);
    values.push_back(e);
    sum += e;
    sq += e * e;
    if (e > s.max || s.max_x < 0) {
      s.max = e;
      s.max_x = int(i % a.width);
      s.max_y = int(i / a.width);
    }
    if (e > s.tolerance) ++s.over;
  }
  s.count = values.size();
  if (s.count) {
    s.mean = sum / s.count;
    s.rms = std::sqrt(sq / s.count);
    auto pct = [&](double p) {
      size_t k = std::min(values.size() - 1, size_t(p * (values.size() - 1) + 0.5));
      std::nth_element(values.begin(), values.begin() + k, values.end());
      return values[k];
    };
    s.p50 = pct(0.5);
    s.p99 = pct(0.99);
  }
  s.passed = s.over <= s.max_over;
  return r;
}

Comparison compare_files(const fs::path& a, const fs::path& b, CompareOptions options,
                         const std::vector<fs::path>& mask_files) {
  const std::string both = a.string() + " and " + b.string();
  Image ia, ib;
  try {
    ia = read_image(a);
    ib = read_image(b);
    for (const fs::path& m : mask_files) options.masks.push_back(read_image(m));
  } catch (const Error& e) {
    throw Error("comparing " + both + ": " + e.what());
  }
  if (!options.measure) options.measure = default_measure(a, ia);
  return compare_images(ia, ib, options, a.string(), b.string());
}

fs::path coverage_beside(const fs::path& map, int width, int height) {
  const fs::path dir = map.has_parent_path() ? map.parent_path() : fs::path(".");
  for (const char* ext : {".exr", ".png", ".tif", ".tiff"}) {
    fs::path p = dir / (std::string("coverage") + ext);
    std::error_code ec;
    if (!fs::is_regular_file(p, ec) || fs::equivalent(p, map, ec)) continue;
    try {
      Image c = read_image(p);
      if (c.width == width && c.height == height) return p;
    } catch (const Error&) {
    }
  }
  return {};
}

std::string compare_json(const CompareStats& stats) { return stats_object(stats).dump(); }

std::string format_error(const CompareStats& s, double value) {
  char buf[64];
  if (s.measure == Measure::Id) {
    std::snprintf(buf, sizeof buf, "%.0f", value);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "%.4g", value);
  std::string t = buf;
  if (s.measure == Measure::Normal || s.measure == Measure::NormalObject) t += "°";
  return t;
}

double write_heatmap(const Comparison& c, const fs::path& png, const std::string& a_name,
                     const std::string& b_name) {
  const CompareStats& s = c.stats;
  double scale = s.tolerance_given && s.tolerance > 0 ? s.tolerance : s.max;
  if (!(scale > 0)) scale = 1.0;
  Image img(c.width, c.height, 3);
  img.color_space = ColorSpace::sRGB;
  const float grey = srgb_to_linear(kGrey);
  for (size_t i = 0; i < c.error.size(); ++i) {
    float* p = img.pixels.data() + i * 3;
    float e = c.error[i];
    if (std::isnan(e)) {
      p[0] = p[1] = p[2] = grey;
      continue;
    }
    double t = std::clamp(double(e) / scale, 0.0, 1.0) * 8.0;
    int k = std::min(int(t), 7);
    double f = t - k;
    for (int ch = 0; ch < 3; ++ch) p[ch] = srgb_to_linear(kRamp[k][ch] * (1 - f) + kRamp[k + 1][ch] * f);
  }
  if (png.has_parent_path()) detail::create_output_dir(png.parent_path());
  ImageWriteOptions wo;
  wo.type = PixelType::UInt8;
  write_image(img, png, wo);

  nlohmann::json ramp = nlohmann::json::array();
  for (int k = 0; k < 9; ++k) ramp.push_back({scale * k / 8.0, hex(kRamp[k])});
  nlohmann::json side = {{"image", png.filename().string()},
                         {"measure", measure_name(s.measure)},
                         {"unit", s.unit},
                         {"scale_min", 0.0},
                         {"scale_max", scale},
                         {"ramp", ramp},
                         {"above_scale", "the top colour"},
                         {"uncovered", hex(std::array<double, 3>{kGrey, kGrey, kGrey}.data())},
                         {"stats", stats_object(s)}};
  if (!a_name.empty()) side["a"] = a_name;
  if (!b_name.empty()) side["b"] = b_name;
  fs::path json_path = png;
  json_path.replace_extension(".json");
  write_text_atomically(json_path, side.dump(2) + "\n", "heat map scale");
  return scale;
}

}  // namespace kiln
