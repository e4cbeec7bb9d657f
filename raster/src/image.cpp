// Image files through OpenImageIO. Memory is always linear float; the sRGB transfer function
// (IEC 61966-2-1) is applied here, not by OpenImageIO, so the encoding is exact and the same
// for every format. Alpha (the last channel of 2- and 4-channel images) is never encoded and
// is kept unassociated (straight), as baked maps are.
#include "kiln/raster/image.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace {

namespace OIIO = OIIO_NAMESPACE;

double srgb_encode(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}
double srgb_decode(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

bool has_alpha(int channels) { return channels == 2 || channels == 4; }

std::string oiio_error(const OIIO::ImageOutput* out) {
  std::string e = out ? out->geterror() : std::string();
  std::string global = OIIO::geterror();
  if (e.empty()) e = global;
  return e.empty() ? "unknown OpenImageIO error" : e;
}
std::string oiio_error(const OIIO::ImageInput* in) {
  std::string e = in ? in->geterror() : std::string();
  std::string global = OIIO::geterror();
  if (e.empty()) e = global;
  return e.empty() ? "unknown OpenImageIO error" : e;
}

// The pixel type the file gets: the requested one where the format can store it, else the
// closest it can (PNG has no float: 16-bit; EXR has no integers worth using: half).
PixelType file_type(const std::string& format, PixelType requested) {
  bool is_float = requested == PixelType::Half || requested == PixelType::Float;
  if (format == "png" || format == "pnm") return is_float ? PixelType::UInt16 : requested;
  if (format == "jpeg" || format == "bmp" || format == "targa" || format == "webp" || format == "gif")
    return PixelType::UInt8;
  if (format == "openexr") return is_float ? requested : PixelType::Half;
  if (format == "hdr") return PixelType::Float;
  return requested;
}

// Quantizes linear floats to an integer type: clamp to [0,1] (NaN -> 0), sRGB-encode color
// channels when asked, round to nearest.
template <class T>
std::vector<T> quantize(const Image& image, bool encode_srgb) {
  const double scale = double(std::numeric_limits<T>::max());
  std::vector<T> out(image.pixels.size());
  const int c = image.channels;
  for (size_t i = 0; i < out.size(); ++i) {
    double v = image.pixels[i];
    v = std::isnan(v) ? 0.0 : std::clamp(v, 0.0, 1.0);
    bool alpha = has_alpha(c) && int(i % c) == c - 1;
    if (encode_srgb && !alpha) v = srgb_encode(v);
    out[i] = T(std::lround(v * scale));
  }
  return out;
}

// Hands the pixels to an opened output: integer types quantized (sRGB-encoded when asked),
// float as is (OpenImageIO converts to half where the spec says so).
bool write_pixels(OIIO::ImageOutput* out, const Image& image, PixelType type, bool srgb_file) {
  if (type == PixelType::UInt8) {
    auto data = quantize<uint8_t>(image, srgb_file);
    return out->write_image(OIIO::TypeDesc::UINT8, data.data());
  }
  if (type == PixelType::UInt16) {
    auto data = quantize<uint16_t>(image, srgb_file);
    return out->write_image(OIIO::TypeDesc::UINT16, data.data());
  }
  return out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
}

bool is_srgb_name(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  return s == "srgb" || s.rfind("srgb_", 0) == 0 || s == "srgb_texture";
}

}  // namespace

void write_image(const Image& image, const std::filesystem::path& path, const ImageWriteOptions& options) {
  const std::string name = path.string();
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != size_t(image.width) * image.height * image.channels)
    throw Error(name + ": cannot write an empty or inconsistent image (" + std::to_string(image.width) + "x" +
                std::to_string(image.height) + "x" + std::to_string(image.channels) + ")");

  write_atomically(path, [&](const std::filesystem::path& tmp) {
    // The format comes from the real name's extension (the temporary keeps it too).
    auto out = OIIO::ImageOutput::create(name);
    if (!out) throw Error(name + ": cannot write image: " + oiio_error(static_cast<OIIO::ImageOutput*>(nullptr)));
    const PixelType type = file_type(out->format_name(), options.type);
    const bool integer = type == PixelType::UInt8 || type == PixelType::UInt16;
    const bool srgb_file = integer && image.color_space == ColorSpace::sRGB;

    OIIO::TypeDesc td = type == PixelType::UInt8    ? OIIO::TypeDesc::UINT8
                        : type == PixelType::UInt16 ? OIIO::TypeDesc::UINT16
                        : type == PixelType::Half   ? OIIO::TypeDesc::HALF
                                                    : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(image.width, image.height, image.channels, td);
    spec.attribute("oiio:ColorSpace", srgb_file ? "sRGB" : "Linear");
    spec.attribute("oiio:UnassociatedAlpha", 1);
    // OpenEXR output stamps the current time unless DateTime is set; empty writes none, so the
    // same bake gives byte-identical files.
    spec.attribute("DateTime", "");
    if (!out->open(tmp.string(), spec)) throw Error(name + ": cannot write image: " + oiio_error(out.get()));

    if (!write_pixels(out.get(), image, type, srgb_file)) {
      std::string e = oiio_error(out.get());
      out->close();
      throw Error(name + ": cannot write image: " + e);
    }
    if (!out->close()) throw Error(name + ": cannot write image: " + oiio_error(out.get()));
  });
}

namespace {

// Reads the current subimage/MIP level of `in` as linear floats.
Image read_level(OIIO::ImageInput& in, const std::string& name, int level) {
  const OIIO::ImageSpec& spec = in.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    throw Error(name + ": unsupported image layout (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                "x" + std::to_string(spec.nchannels) + ")");
  Image image(spec.width, spec.height, spec.nchannels);
  if (!in.read_image(0, level, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw Error(name + ": cannot read image: " + oiio_error(&in));

  // Integer files are sRGB-encoded when they say so, and PNG/JPEG also when they say nothing
  // (the web's default); float formats are linear by definition.
  const std::string format = in.format_name();
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  const bool integer = !spec.format.is_floating_point();
  const bool srgb = integer && (is_srgb_name(cs) || (cs.empty() && (format == "png" || format == "jpeg")));
  if (srgb) {
    image.color_space = ColorSpace::sRGB;
    const int c = image.channels;
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      if (has_alpha(c) && int(i % c) == c - 1) continue;
      image.pixels[i] = float(srgb_decode(image.pixels[i]));
    }
  }
  for (float& v : image.pixels)
    if (std::isnan(v)) v = 0.0f;  // NaN never leaves the reader (Inf may be real HDR data)
  return image;
}

std::unique_ptr<OIIO::ImageInput> open_input(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(name + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw Error(name + ": is a directory, not an image");
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(name, &config);
  if (!in) throw Error(name + ": not a readable image: " + oiio_error(static_cast<OIIO::ImageInput*>(nullptr)));
  return in;
}

}  // namespace

Image read_image(const std::filesystem::path& path) {
  auto in = open_input(path);
  Image image = read_level(*in, path.string(), 0);
  in->close();
  return image;
}

std::vector<Image> read_image_levels(const std::filesystem::path& path) {
  auto in = open_input(path);
  std::vector<Image> levels;
  for (int level = 0; level == 0 || in->seek_subimage(0, level); ++level) levels.push_back(read_level(*in, path.string(), level));
  in->close();
  return levels;
}

void write_mipmapped_image(const std::vector<Image>& levels, const std::filesystem::path& path,
                           const ImageWriteOptions& options) {
  const std::string name = path.string();
  if (levels.empty()) throw Error(name + ": no MIP levels to write");
  for (size_t k = 0; k < levels.size(); ++k) {
    const Image& l = levels[k];
    const int want_w = std::max(1, levels[0].width >> k), want_h = std::max(1, levels[0].height >> k);
    if (l.width != want_w || l.height != want_h || l.channels != levels[0].channels || l.channels <= 0 ||
        l.pixels.size() != size_t(l.width) * l.height * l.channels)
      throw Error(name + ": MIP level " + std::to_string(k) + " is " + std::to_string(l.width) + "x" +
                  std::to_string(l.height) + "x" + std::to_string(l.channels) + ", expected " + std::to_string(want_w) +
                  "x" + std::to_string(want_h) + "x" + std::to_string(levels[0].channels));
  }
  const ColorSpace color_space = levels[0].color_space;

  write_atomically(path, [&](const std::filesystem::path& tmp) {
    auto out = OIIO::ImageOutput::create(name);
    if (!out) throw Error(name + ": cannot write image: " + oiio_error(static_cast<OIIO::ImageOutput*>(nullptr)));
    // OpenEXR has MIP levels proper; TIFF stores them as reduced-resolution subimages of a
    // file tagged as a texture, which OpenImageIO reads back as MIP levels.
    const bool mip_levels = out->supports("mipmap");
    if (!out->supports("tiles") || !(mip_levels || out->supports("multiimage")))
      throw Error(name + ": the " + std::string(out->format_name()) +
                  " format cannot hold tiled MIP levels (use .exr or .tif)");
    const auto append = mip_levels ? OIIO::ImageOutput::AppendMIPLevel : OIIO::ImageOutput::AppendSubimage;
    const PixelType type = file_type(out->format_name(), options.type);
    const bool integer = type == PixelType::UInt8 || type == PixelType::UInt16;
    const bool srgb_file = integer && color_space == ColorSpace::sRGB;
    OIIO::TypeDesc td = type == PixelType::UInt8    ? OIIO::TypeDesc::UINT8
                        : type == PixelType::UInt16 ? OIIO::TypeDesc::UINT16
                        : type == PixelType::Half   ? OIIO::TypeDesc::HALF
                                                    : OIIO::TypeDesc::FLOAT;
    for (size_t k = 0; k < levels.size(); ++k) {
      const Image& image = levels[k];
      OIIO::ImageSpec spec(image.width, image.height, image.channels, td);
      spec.tile_width = spec.tile_height = 64;
      spec.attribute("oiio:ColorSpace", srgb_file ? "sRGB" : "Linear");
      spec.attribute("oiio:UnassociatedAlpha", 1);
      spec.attribute("textureformat", "Plain Texture");
      if (!out->open(tmp.string(), spec, k == 0 ? OIIO::ImageOutput::Create : append))
        throw Error(name + ": cannot write MIP level " + std::to_string(k) + ": " + oiio_error(out.get()));
      // libtiff reports a harmless EXIF directory failure on appended subimages; do not let it
      // linger into the next error message.
      (void)out->geterror();
      if (!write_pixels(out.get(), image, type, srgb_file)) {
        std::string e = oiio_error(out.get());
        out->close();
        throw Error(name + ": cannot write MIP level " + std::to_string(k) + ": " + e);
      }
    }
    if (!out->close()) throw Error(name + ": cannot write image: " + oiio_error(out.get()));
  });
}

}  // namespace kiln
