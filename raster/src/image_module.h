// The interface between raster/'s image functions and the OpenImageIO module
// (raster/oiio/image_oiio.cpp, built as libkiln_image_oiio.so and loaded on first use).
//
// Why a module: Debian 12's libOpenImageIO links 258 shared libraries (OpenCV, FFmpeg, DCMTK,
// OpenVDB, ...) that cost every kiln process about 0.45 s of CPU to load and relocate before
// main() runs. PNG, the format of kiln's 8- and 16-bit maps, goes through libpng directly
// (image_png.cpp); every other format loads OpenImageIO then, and only then.
#pragma once

#include <string>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln::detail {

inline constexpr int kImageModuleVersion = 3;

// Each function returns "" on success, else one line naming `name` and the problem.
struct ImageModuleApi {
  int version;
  // Writes `image` to `tmp` in the format of `name`'s extension, `metadata` as string attributes.
  std::string (*write)(const Image& image, const std::string& tmp, const std::string& name, PixelType type,
                       const ImageMetadata& metadata);
  // Reads level 0, or every MIP level, of an existing file.
  std::string (*read)(const std::string& name, bool all_levels, std::vector<Image>& levels);
  // Level 0 of an encoded image in memory; `format_hint` is OpenImageIO's format name ("jpeg").
  std::string (*read_memory)(const unsigned char* data, size_t size, const std::string& name,
                             const std::string& format_hint, Image& image);
  // One tiled, mipmapped file (see write_mipmapped_image).
  std::string (*write_mipmapped)(const std::vector<Image>& levels, const std::string& tmp, const std::string& name,
                                 PixelType type);
};

// The loaded module; throws kiln::Error saying where it was looked for when it cannot be loaded.
const ImageModuleApi& image_module();

}  // namespace kiln::detail

extern "C" const kiln::detail::ImageModuleApi* kiln_image_module_api();
