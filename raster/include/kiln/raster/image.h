// Float images in memory and their files (libpng and OpenImageIO behind this header).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "kiln/mesh/memory.h"

namespace kiln {

// How the values in a file relate to the linear floats in memory.
enum class ColorSpace {
  Linear,  // data maps (position, normals, AO, height) and HDR light
  sRGB,    // color maps: integer files are sRGB-encoded, memory stays linear
};

enum class PixelType { UInt8, UInt16, Half, Float };

// Row-major, top row first, channels interleaved; values are linear in memory.
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;
  ColorSpace color_space = ColorSpace::Linear;

  Image() = default;
  Image(int w, int h, int c, float fill = 0.0f)
      : width(w), height(h), channels(c) {
    assign_large(pixels, size_t(w) * h * c, fill);
  }
  float* at(int x, int y) { return pixels.data() + (size_t(y) * width + x) * channels; }
  const float* at(int x, int y) const { return pixels.data() + (size_t(y) * width + x) * channels; }
  bool empty() const { return pixels.empty(); }
};

// Text key/value pairs stored in a file beside the pixels (how an image was made).
using ImageMetadata = std::vector<std::pair<std::string, std::string>>;

struct ImageWriteOptions {
  PixelType type = PixelType::Float;
  // Written in this order: PNG tEXt chunks, in other formats OpenImageIO attributes (EXR header
  // strings, TIFF tags where the format has them). Keys are 1-79 printable ASCII characters
  // without leading or trailing spaces (PNG's rule), values have no NUL; else write_image throws.
  ImageMetadata metadata = {};
};

// Format from the extension (.png .exr .tif/.tiff, plus anything OpenImageIO writes). Integer
// types clamp to [0,1] (sRGB-encoded when image.color_space is sRGB); EXR stores half or float.
// The image's color space is recorded in the file's metadata, then options.metadata. Atomic: written to a temporary
// name and renamed. Throws kiln::Error naming the file.
void write_image(const Image& image, const std::filesystem::path& path, const ImageWriteOptions& options = {});

// Reads any format OpenImageIO knows into linear floats (sRGB files decoded). Throws kiln::Error
// for a missing file or one that is not an image.
Image read_image(const std::filesystem::path& path);

// Decodes an encoded image held in memory (an image embedded in a glTF file): PNG through
// libpng, every other format (JPEG, ...) through OpenImageIO; `format_hint` is a MIME type
// ("image/jpeg") or a file name with an extension, used when the bytes are not PNG. sRGB
// files are decoded as read_image does. Throws kiln::Error naming `name` for bytes that are not
// an image.
Image decode_image(const std::vector<uint8_t>& bytes, const std::string& name, const std::string& format_hint = "");

// Every MIP level of a file (one entry for a file without levels), as read_image reads each.
std::vector<Image> read_image_levels(const std::filesystem::path& path);

// One tiled (64x64), mipmapped file of levels[0..]: a texture renderers read directly
// (OpenImageIO's TextureSystem, RenderMan, Arnold .tx). Level k must be
// max(1, W >> k) x max(1, H >> k) with the channels of level 0, whose color space applies to
// all. Formats: those OpenImageIO writes with MIP levels and tiles (.exr, .tif); others throw.
// Pixel types and sRGB encoding as write_image. Atomic.
void write_mipmapped_image(const std::vector<Image>& levels, const std::filesystem::path& path,
                           const ImageWriteOptions& options = {});

}  // namespace kiln
