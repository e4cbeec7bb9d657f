// PNG files through libpng (see image_module.h for why PNG does not go through OpenImageIO).
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include "kiln/raster/image.h"

namespace kiln::detail {

// The name ends in .png (any case): write_image chooses PNG by the extension.
bool has_png_extension(const std::filesystem::path& path);
// The file starts with the PNG signature: read_image chooses the reader by the content.
bool has_png_signature(const std::filesystem::path& path);

// 8- or 16-bit PNG of `image` at `tmp` (float types become 16-bit). Linear files carry gAMA 1.0,
// sRGB ones an sRGB chunk; both also say so in an "oiio:ColorSpace" text chunk, as OpenImageIO
// writes and reads it, then `metadata` as tEXt chunks. Throws kiln::Error naming `name`.
void write_png(const Image& image, const std::filesystem::path& tmp, const std::string& name, PixelType type,
               const ImageMetadata& metadata = {});

// Any PNG (palette, grey, alpha, 1- to 16-bit) as linear floats in [0,1]. sRGB-decoded unless the
// file says it is linear (gAMA 1.0 or an "oiio:ColorSpace" text chunk of Linear) or has another
// gamma, matching OpenImageIO's reading of the same chunks. Throws kiln::Error naming the file.
Image read_png(const std::filesystem::path& path);
// The same from an open stream or from encoded bytes in memory; `name` is used in messages.
Image read_png(FILE* file, const std::string& name);
Image read_png(const unsigned char* data, size_t size, const std::string& name);

}  // namespace kiln::detail
