// Image files: PNG through libpng (image_png.cpp), every other format through OpenImageIO in a
// module loaded on first use (image_module.h says why). Writes are atomic.
#include "kiln/raster/image.h"

#include <dlfcn.h>
#include <unistd.h>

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

namespace kiln {

namespace detail {

namespace {

constexpr const char* kModuleFile = "libkiln_image_oiio.so";

std::filesystem::path executable_dir() {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

// Where the module is looked for, in order: $KILN_IMAGE_MODULE, beside the executable, where the
// build put it, then the dynamic linker's search path.
std::vector<std::string> module_candidates() {
  std::vector<std::string> c;
  if (const char* env = std::getenv("KILN_IMAGE_MODULE"); env && *env) c.push_back(env);
  if (auto dir = executable_dir(); !dir.empty()) c.push_back((dir / kModuleFile).string());
  if (*KILN_IMAGE_MODULE_PATH) c.push_back(KILN_IMAGE_MODULE_PATH);
  c.push_back(kModuleFile);
  return c;
}

}  // namespace

const ImageModuleApi& image_module() {
  static std::once_flag once;
  static const ImageModuleApi* api = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : module_candidates()) {
      if (path.find('/') != std::string::npos && access(path.c_str(), F_OK) != 0) continue;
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
              " (set KILN_IMAGE_MODULE to its path): " + (tried.empty() ? "not found" : tried);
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

}  // namespace

void write_image(const Image& image, const std::filesystem::path& path, const ImageWriteOptions& options) {
  const std::string name = path.string();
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
      detail::write_png(image, tmp, name, type);
      return;
    }
    std::string e = module->write(image, tmp.string(), name, options.type);
    if (!e.empty()) throw Error(e);
  });
}

Image read_image(const std::filesystem::path& path) {
  check_readable(path);
  if (detail::has_png_signature(path)) return detail::read_png(path);
  return std::move(read_with_module(path, false).front());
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
