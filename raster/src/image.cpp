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
    if (!out->open(tmp.string(), spec)) throw Error(name + ": cannot write image: " + oiio_error(out.get()));

    bool ok;
    if (type == PixelType::UInt8) {
      auto data = quantize<uint8_t>(image, srgb_file);
      ok = out->write_image(OIIO::TypeDesc::UINT8, data.data());
    } else if (type == PixelType::UInt16) {
      auto data = quantize<uint16_t>(image, srgb_file);
      ok = out->write_image(OIIO::TypeDesc::UINT16, data.data());
    } else {
      ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    }
    if (!ok) {
      std::string e = oiio_error(out.get());
      out->close();
      throw Error(name + ": cannot write image: " + e);
    }
    if (!out->close()) throw Error(name + ": cannot write image: " + oiio_error(out.get()));
  });
}

Image read_image(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(name + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw Error(name + ": is a directory, not an image");

  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(name, &config);
  if (!in) throw Error(name + ": not a readable image: " + oiio_error(static_cast<OIIO::ImageInput*>(nullptr)));
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    throw Error(name + ": unsupported image layout (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                "x" + std::to_string(spec.nchannels) + ")");

  Image image(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw Error(name + ": cannot read image: " + oiio_error(in.get()));

  // Integer files are sRGB-encoded when they say so, and PNG/JPEG also when they say nothing
  // (the web's default); float formats are linear by definition.
  const std::string format = in->format_name();
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  const bool integer = !spec.format.is_floating_point();
  const bool srgb = integer && (is_srgb_name(cs) || (cs.empty() && (format == "png" || format == "jpeg")));
  in->close();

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

}  // namespace kiln
