// Image files: PNG through libpng (image_png.cpp), every other format through OpenImageIO in a
// module loaded on first use (image_module.h says why). Writes are atomic.
#include "kiln/raster/image.h"

#include <dlfcn.h>
#include <link.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <string>

#include "image_module.h"
#include "image_png.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

#ifndef KILN_IMAGE_MODULE_PATH
#define KILN_IMAGE_MODULE_PATH ""
#endif
#ifndef KILN_IMAGE_MODULE_SUBDIR
#define KILN_IMAGE_MODULE_SUBDIR "kiln"
#endif
#ifndef KILN_BIN_TO_LIBDIR
#define KILN_BIN_TO_LIBDIR "../lib"
#endif

namespace kiln {

namespace detail {

namespace {

constexpr const char* kModuleFile = "libkiln_image_oiio.so";

std::filesystem::path executable_dir() {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

// The directories of the file that holds this code, as the loader named it and with symlinks
// resolved: libkiln.so when kiln is linked as the shared library, the executable when it is
// linked statically, or whatever shared object (a Python extension) linked kiln_raster in.
std::vector<std::filesystem::path> code_dirs() {
  std::vector<std::filesystem::path> dirs;
  static const char anchor = 0;
  Dl_info info{};
  void* map = nullptr;
  if (!dladdr1(&anchor, &info, &map, RTLD_DL_LINKMAP)) return dirs;
  // The main program's link map has no name (dladdr then reports argv[0]): use /proc/self/exe.
  const auto* lm = static_cast<const struct link_map*>(map);
  std::filesystem::path file;
  if (lm && lm->l_name && *lm->l_name) file = lm->l_name;
  else if (auto dir = executable_dir(); !dir.empty()) return {dir};
  else return dirs;
  std::error_code ec;
  dirs.push_back(std::filesystem::absolute(file, ec).parent_path());
  std::filesystem::path real = std::filesystem::canonical(file, ec);
  if (!ec && real.parent_path() != dirs.front()) dirs.push_back(real.parent_path());
  return dirs;
}

// Where the module is looked for, in order:
//  1. $KILN_IMAGE_MODULE;
//  2. relative to the file holding this code (code_dirs), D: D/libkiln_image_oiio.so (a Python
//     extension or a program with the module beside it), D/kiln/ (installed libkiln.so:
//     <prefix>/lib/libkiln.so -> <prefix>/lib/kiln/), D/../lib/kiln/ (the installed kiln
//     executable, <prefix>/bin). Relative paths, so an install works wherever its prefix is;
//  3. beside the executable (kiln's build tree: build/bin/);
//  4. where the build put it (a program built against kiln's build tree);
//  5. the dynamic linker's search path (LD_LIBRARY_PATH, the caller's RUNPATH: static consumers
//     of the installed kiln::raster get <prefix>/lib/kiln there, see cmake/KilnPackage.cmake).
std::vector<std::string> module_candidates() {
  std::vector<std::string> c;
  auto add = [&](const std::filesystem::path& p) {
    std::string s = p.lexically_normal().string();
    for (const std::string& x : c)
      if (x == s) return;
    c.push_back(std::move(s));
  };
  if (const char* env = std::getenv("KILN_IMAGE_MODULE"); env && *env) c.push_back(env);
  for (const std::filesystem::path& d : code_dirs()) {
    add(d / kModuleFile);
    add(d / KILN_IMAGE_MODULE_SUBDIR / kModuleFile);
    add(d / KILN_BIN_TO_LIBDIR / KILN_IMAGE_MODULE_SUBDIR / kModuleFile);
  }
  if (auto dir = executable_dir(); !dir.empty()) add(dir / kModuleFile);
  if (*KILN_IMAGE_MODULE_PATH) add(KILN_IMAGE_MODULE_PATH);
  c.push_back(kModuleFile);
  return c;
}

}  // namespace

const ImageModuleApi& image_module() {
  static std::once_flag once;
  static const ImageModuleApi* api = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    std::string tried, absent;
    for (const std::string& path : module_candidates()) {
      if (path.find('/') != std::string::npos && access(path.c_str(), F_OK) != 0) {
        absent += (absent.empty() ? "" : ", ") + path;
        continue;
      }
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* e = dlerror();
        tried += (tried.empty() ? "" : "; ") + std::string(e ? e : path);
        continue;
      }
      auto entry = reinterpret_cast<const ImageModuleApi* (*)()>(dlsym(handle, "kiln_image_module_api"));
      const ImageModuleApi* a = entry ? entry() : nullptr;
      if (a && a->version == kImageModuleVersion) {
        api = a;
        return;
      }
      tried += (tried.empty() ? "" : "; ") + path + ": not a kiln image module of this version";
    }
    failure = "cannot load kiln's OpenImageIO module " + std::string(kModuleFile) +
              " (set KILN_IMAGE_MODULE to its path): " + (tried.empty() ? "not found" : tried) +
              (absent.empty() ? "" : " (not at " + absent + ")");
  });
  if (!api) throw Error(failure);
  return *api;
}

}  // namespace detail

namespace {

void check_readable(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path.string() + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw Error(path.string() + ": is a directory, not an image");
}

std::vector<Image> read_with_module(const std::filesystem::path& path, bool all_levels) {
  std::vector<Image> levels;
  const detail::ImageModuleApi& m = detail::image_module();
  std::string e = m.read(path.string(), all_levels, levels);
  if (!e.empty()) throw Error(e);
  return levels;
}

// PNG's tEXt keyword rule (1-79 printable Latin-1, no leading, trailing or double spaces; ASCII
// here), checked before anything is written so libpng never drops a pair with only a warning.
void check_metadata(const ImageMetadata& metadata, const std::string& name) {
  for (const auto& [key, value] : metadata) {
    bool ok = !key.empty() && key.size() <= 79 && key.front() != ' ' && key.back() != ' ' &&
              key.find("  ") == std::string::npos;
    for (char c : key) ok = ok && c >= 0x20 && c < 0x7f;
    if (!ok) throw Error(name + ": metadata key '" + key + "' is not 1-79 printable ASCII characters without outer spaces");
    if (value.find('\0') != std::string::npos) throw Error(name + ": metadata value of '" + key + "' holds a NUL byte");
  }
}

}  // namespace

void write_image(const Image& image, const std::filesystem::path& path, const ImageWriteOptions& options) {
  const std::string name = path.string();
  check_metadata(options.metadata, name);
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != size_t(image.width) * image.height * image.channels)
    throw Error(name + ": cannot write an empty or inconsistent image (" + std::to_string(image.width) + "x" +
                std::to_string(image.height) + "x" + std::to_string(image.channels) + ")");
  // Find the module before creating the temporary, so a missing module leaves nothing behind.
  const bool png = detail::has_png_extension(path);
  const detail::ImageModuleApi* module = png ? nullptr : &detail::image_module();
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    if (png) {
      // PNG has no float: float types are written as 16-bit.
      const PixelType type = options.type == PixelType::UInt8 ? PixelType::UInt8 : PixelType::UInt16;
      detail::write_png(image, tmp, name, type, options.metadata);
      return;
    }
    std::string e = module->write(image, tmp.string(), name, options.type, options.metadata);
    if (!e.empty()) throw Error(e);
  });
}

Image read_image(const std::filesystem::path& path) {
  check_readable(path);
  if (detail::has_png_signature(path)) return detail::read_png(path);
  return std::move(read_with_module(path, false).front());
}

Image decode_image(const std::vector<uint8_t>& bytes, const std::string& name, const std::string& format_hint) {
  if (bytes.empty()) throw Error(name + ": not a readable image: no bytes");
  static const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::equal(bytes.begin(), bytes.begin() + 8, kPngSignature))
    return detail::read_png(bytes.data(), bytes.size(), name);
  // OpenImageIO's format name: from the MIME type, a file name's extension, or JPEG's signature.
  std::string hint = format_hint;
  if (hint.rfind("image/", 0) == 0) hint = hint.substr(6);
  else if (auto dot = hint.rfind('.'); dot != std::string::npos) hint = hint.substr(dot + 1);
  if (hint.empty() && bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8) hint = "jpeg";
  if (hint == "jpg") hint = "jpeg";
  if (hint.empty()) throw Error(name + ": not a readable image: neither PNG nor JPEG, and its type is not given");
  Image image;
  std::string e = detail::image_module().read_memory(bytes.data(), bytes.size(), name, hint, image);
  if (!e.empty()) throw Error(e);
  return image;
}

std::vector<Image> read_image_levels(const std::filesystem::path& path) {
  check_readable(path);
  if (detail::has_png_signature(path)) return {detail::read_png(path)};
  return read_with_module(path, true);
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
  if (detail::has_png_extension(path))
    throw Error(name + ": the png format cannot hold tiled MIP levels (use .exr or .tif)");
  const detail::ImageModuleApi& module = detail::image_module();
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::string e = module.write_mipmapped(levels, tmp.string(), name, options.type);
    if (!e.empty()) throw Error(e);
  });
}

}  // namespace kiln
