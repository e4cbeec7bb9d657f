// Image files through OpenImageIO, for every format but PNG (see raster/src/image_module.h for
// why this is a module loaded on first use). Pixels are linear floats in memory; integer files
// are quantized and sRGB-encoded by raster/src/pixel_encoding.h, not by OpenImageIO.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <exception>
#include <memory>
#include <string>

#include "image_module.h"
#include "pixel_encoding.h"

namespace {

namespace OIIO = OIIO_NAMESPACE;
using namespace kiln;
using namespace kiln::detail;

template <class IO>
std::string oiio_error(const IO* io) {
  std::string e = io ? io->geterror() : std::string();
  std::string global = OIIO::geterror();
  if (e.empty()) e = global;
  return e.empty() ? "unknown OpenImageIO error" : e;
}

bool is_srgb_name(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  return s == "srgb" || s.rfind("srgb_", 0) == 0 || s == "srgb_texture";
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

OIIO::TypeDesc type_desc(PixelType type) {
  return type == PixelType::UInt8    ? OIIO::TypeDesc::UINT8
         : type == PixelType::UInt16 ? OIIO::TypeDesc::UINT16
         : type == PixelType::Half   ? OIIO::TypeDesc::HALF
                                     : OIIO::TypeDesc::FLOAT;
}

// Integer types quantized (sRGB-encoded when asked), float as is (OpenImageIO converts to half
// where the spec says so).
bool write_pixels(OIIO::ImageOutput* out, const Image& image, PixelType type, bool srgb_file) {
  if (type == PixelType::UInt8) return out->write_image(OIIO::TypeDesc::UINT8, quantize<uint8_t>(image, srgb_file).data());
  if (type == PixelType::UInt16) return out->write_image(OIIO::TypeDesc::UINT16, quantize<uint16_t>(image, srgb_file).data());
  return out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
}

std::string write(const Image& image, const std::string& tmp, const std::string& name, PixelType requested,
                  const ImageMetadata& metadata) try {
  auto out = OIIO::ImageOutput::create(name);  // the format comes from the real name's extension
  if (!out) return name + ": cannot write image: " + oiio_error(static_cast<OIIO::ImageOutput*>(nullptr));
  const PixelType type = file_type(out->format_name(), requested);
  const bool integer = type == PixelType::UInt8 || type == PixelType::UInt16;
  const bool srgb_file = integer && image.color_space == ColorSpace::sRGB;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type_desc(type));
  spec.attribute("oiio:ColorSpace", srgb_file ? "sRGB" : "Linear");
  spec.attribute("oiio:UnassociatedAlpha", 1);
  // OpenEXR output stamps the current time unless DateTime is set; empty writes none, so the
  // same bake gives byte-identical files.
  spec.attribute("DateTime", "");
  for (const auto& [key, value] : metadata) spec.attribute(key, value);
  if (!out->open(tmp, spec)) return name + ": cannot write image: " + oiio_error(out.get());
  if (!write_pixels(out.get(), image, type, srgb_file)) {
    std::string e = oiio_error(out.get());
    out->close();
    return name + ": cannot write image: " + e;
  }
  if (!out->close()) return name + ": cannot write image: " + oiio_error(out.get());
  return "";
} catch (const std::exception& e) {
  return name + ": cannot write image: " + e.what();
}

// The current subimage/MIP level of `in` as linear floats.
std::string read_level(OIIO::ImageInput& in, const std::string& name, int level, Image& image) {
  const OIIO::ImageSpec& spec = in.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    return name + ": unsupported image layout (" + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
           "x" + std::to_string(spec.nchannels) + ")";
  image = Image(spec.width, spec.height, spec.nchannels);
  if (!in.read_image(0, level, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    return name + ": cannot read image: " + oiio_error(&in);
  // Integer files are sRGB-encoded when they say so, and JPEG also when it says nothing (the
  // web's default); float formats are linear by definition.
  const std::string format = in.format_name();
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  const bool integer = !spec.format.is_floating_point();
  finish_decoded(image, integer && (is_srgb_name(cs) || (cs.empty() && (format == "png" || format == "jpeg"))));
  return "";
}

std::string read(const std::string& name, bool all_levels, std::vector<Image>& levels) try {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(name, &config);
  if (!in) return name + ": not a readable image: " + oiio_error(static_cast<OIIO::ImageInput*>(nullptr));
  levels.clear();
  for (int level = 0; level == 0 || (all_levels && in->seek_subimage(0, level)); ++level) {
    levels.emplace_back();
    std::string e = read_level(*in, name, level, levels.back());
    if (!e.empty()) return e;
  }
  in->close();
  return "";
} catch (const std::exception& e) {
  return name + ": cannot read image: " + e.what();
}

// Readers that take an IOProxy read the bytes in place; others (Debian's OpenImageIO 2.4 JPEG
// reader among them) read a private temporary copy, removed at once.
std::string read_memory(const unsigned char* data, size_t size, const std::string& name, const std::string& format_hint,
                        Image& image) try {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  // `format_hint` is a format name ("jpeg"): create() by file name would try to open the file.
  {
    auto in = OIIO::ImageInput::create(format_hint);
    if (!in) return name + ": not a readable image: no " + format_hint + " reader";
    if (in->supports("ioproxy")) {
      OIIO::Filesystem::IOMemReader proxy(const_cast<unsigned char*>(data), size);
      OIIO::ImageSpec spec;
      if (!in->set_ioproxy(&proxy) || !in->open("memory." + format_hint, spec, config))
        return name + ": not a readable image: " + oiio_error(in.get());
      std::string e = read_level(*in, name, 0, image);
      in->close();
      return e;
    }
  }
  const char* tmpdir = std::getenv("TMPDIR");
  std::string ext = "." + format_hint;
  std::string tmp = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/kiln-image-XXXXXX" + ext;
  int fd = mkstemps(tmp.data(), int(ext.size()));
  if (fd < 0) return name + ": cannot read image: no temporary file: " + std::strerror(errno);
  bool written = ::write(fd, data, size) == ssize_t(size);
  ::close(fd);
  std::string e;
  if (!written) {
    e = name + ": cannot read image: cannot write a temporary file";
  } else {
    auto in = OIIO::ImageInput::open(tmp, &config);
    e = in ? read_level(*in, name, 0, image)
           : name + ": not a readable image: " + oiio_error(static_cast<OIIO::ImageInput*>(nullptr));
    if (in) in->close();
  }
  std::remove(tmp.c_str());
  return e;
} catch (const std::exception& e) {
  return name + ": cannot read image: " + e.what();
}

std::string write_mipmapped(const std::vector<Image>& levels, const std::string& tmp, const std::string& name,
                            PixelType requested) try {
  auto out = OIIO::ImageOutput::create(name);
  if (!out) return name + ": cannot write image: " + oiio_error(static_cast<OIIO::ImageOutput*>(nullptr));
  // OpenEXR has MIP levels proper; TIFF stores them as reduced-resolution subimages of a file
  // tagged as a texture, which OpenImageIO reads back as MIP levels.
  const bool mip_levels = out->supports("mipmap");
  if (!out->supports("tiles") || !(mip_levels || out->supports("multiimage")))
    return name + ": the " + std::string(out->format_name()) + " format cannot hold tiled MIP levels (use .exr or .tif)";
  const auto append = mip_levels ? OIIO::ImageOutput::AppendMIPLevel : OIIO::ImageOutput::AppendSubimage;
  const PixelType type = file_type(out->format_name(), requested);
  const bool integer = type == PixelType::UInt8 || type == PixelType::UInt16;
  const bool srgb_file = integer && levels[0].color_space == ColorSpace::sRGB;
  for (size_t k = 0; k < levels.size(); ++k) {
    const Image& image = levels[k];
    OIIO::ImageSpec spec(image.width, image.height, image.channels, type_desc(type));
    spec.tile_width = spec.tile_height = 64;
    spec.attribute("oiio:ColorSpace", srgb_file ? "sRGB" : "Linear");
    spec.attribute("oiio:UnassociatedAlpha", 1);
    spec.attribute("textureformat", "Plain Texture");
    spec.attribute("DateTime", "");
    if (!out->open(tmp, spec, k == 0 ? OIIO::ImageOutput::Create : append))
      return name + ": cannot write MIP level " + std::to_string(k) + ": " + oiio_error(out.get());
    // libtiff reports a harmless EXIF directory failure on appended subimages; do not let it
    // linger into the next error message.
    (void)out->geterror();
    if (!write_pixels(out.get(), image, type, srgb_file)) {
      std::string e = oiio_error(out.get());
      out->close();
      return name + ": cannot write MIP level " + std::to_string(k) + ": " + e;
    }
  }
  if (!out->close()) return name + ": cannot write image: " + oiio_error(out.get());
  return "";
} catch (const std::exception& e) {
  return name + ": cannot write image: " + e.what();
}

const ImageModuleApi kApi{kImageModuleVersion, write, read, read_memory, write_mipmapped};

}  // namespace

extern "C" __attribute__((visibility("default"))) const kiln::detail::ImageModuleApi* kiln_image_module_api() {
  return &kApi;
}
