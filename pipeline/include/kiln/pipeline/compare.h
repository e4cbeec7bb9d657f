// `kiln compare`: two baked maps texel by texel over the covered texels, with the measure that
// fits the map (an angle for normal maps, linear-light difference for colour, absolute
// difference for data, mismatches for ID maps), its statistics, and a heat map of where they
// differ. `kiln test` (kiln/pipeline/test_cases.h) compares with the same measures.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln {

// How two texels are compared; the per-texel error is:
enum class Measure {
  Normal,        // tangent-space normal (n*0.5+0.5): angle in degrees between the decoded unit vectors
  NormalObject,  // object-space normal (n*0.5+0.5), bent normals: the same angle
  Color,         // Euclidean distance of linear RGB (sRGB files decoded), or |d alpha| when larger
  Data,          // the largest absolute difference over the channels
  Id,            // 1 where any channel differs, else 0 (statistics count mismatched texels)
};

const char* measure_name(Measure m);           // "normal", "normal-object", "color", "data", "id"
std::optional<Measure> find_measure(const std::string& name);
const char* measure_unit(Measure m);           // "degrees", "linear", "value", "mismatch"

// The measure a map file's name implies: its stem, or a '_'-separated part of it
// (<object>_<map>_<light>), names a kiln map (normal, normal-object, bent-normal -> the angles;
// color, texture, irradiance, lightmap -> color; id -> id; position, ao, height, coverage, ...,
// *_sh, *_dir -> data); else the file's colour space (sRGB files are colour), else data.
Measure default_measure(const std::filesystem::path& file, const Image& image);

struct CompareOptions {
  std::optional<Measure> measure;       // default: default_measure of A
  bool normal_y_down_a = false;         // A's green channel is -y (DirectX); --normal-y -
  bool normal_y_down_b = false;
  // Covered texels: where any mask's first channel is > 0 (coverage maps). With no mask: the
  // texels non-zero in either map (which then includes padding).
  std::vector<Image> masks;
  bool include_padding = false;         // with masks: also the texels non-zero in either map
  std::optional<double> tolerance;      // a texel is over when its error exceeds this (none: 0)
  size_t max_over = 0;                  // this many texels may be over
};

struct CompareStats {
  Measure measure = Measure::Data;
  std::string unit;
  size_t count = 0;                     // covered texels compared
  size_t over = 0;                      // of those, over the tolerance
  double mean = 0, rms = 0, p50 = 0, p99 = 0, max = 0;
  int max_x = -1, max_y = -1;           // texel of the largest error (-1: no covered texel)
  double tolerance = 0;                 // as used (0 when none was given)
  bool tolerance_given = false;
  size_t max_over = 0;
  bool passed = true;                   // over <= max_over
};

struct Comparison {
  CompareStats stats;
  int width = 0, height = 0;
  std::vector<float> error;             // per texel, row-major; NaN where not covered
};

// Compares two images of one size and channel count; `a_name`, `b_name` name them in errors
// (kiln::Error "A and B: sizes differ: 256x256 and 128x128").
Comparison compare_images(const Image& a, const Image& b, const CompareOptions& options,
                          const std::string& a_name = "A", const std::string& b_name = "B");

// Reads both files (and the options' measure defaults from A's name) and compares them.
// `mask_files` are read into the masks. Every failure, unreadable file included, is one
// kiln::Error naming both files.
Comparison compare_files(const std::filesystem::path& a, const std::filesystem::path& b, CompareOptions options,
                         const std::vector<std::filesystem::path>& mask_files = {});

// The coverage map written beside `map` by the same bake (coverage.exr/.png/.tif in its
// directory) when there is one of `width` x `height`; else "".
std::filesystem::path coverage_beside(const std::filesystem::path& map, int width, int height);

// The statistics as one JSON object: mean, rms, p50, p99, max, count, over, measure, unit,
// tolerance, max_over, pass, max_texel.
std::string compare_json(const CompareStats& stats);

// One number with its unit for messages: "0.52°", "0.0031", "12 texels".
std::string format_error(const CompareStats& stats, double value);

// Writes the error as an 8-bit sRGB PNG: a viridis ramp from 0 (dark blue) to `scale` (yellow;
// larger errors clamp to it), uncovered texels grey (128). scale: the tolerance when one was
// given and > 0, else the largest error (1 when that is 0). The PNG carries no text metadata,
// so the scale goes to the sidecar <heatmap without extension>.json (measure, unit, scale,
// ramp, statistics). Both written atomically. Returns the scale.
double write_heatmap(const Comparison& comparison, const std::filesystem::path& png,
                     const std::string& a_name = "", const std::string& b_name = "");

}  // namespace kiln
