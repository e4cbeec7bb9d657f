#include "kiln/bake/bake.h"

#include <algorithm>
#include <chrono>

#include "kiln/mesh/error.h"
#include "kiln/raster/dilate.h"

namespace kiln {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Texels with at least one covered sample hold a value; padding grows from them.
std::vector<uint8_t> covered_mask(const GBuffer& g) {
  std::vector<uint8_t> mask(size_t(g.width) * g.height, 0);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      for (int s = 0; s < g.samples_per_texel; ++s)
        if (g.sample(x, y, s).covered()) {
          mask[size_t(y) * g.width + x] = 1;
          break;
        }
  return mask;
}
}  // namespace

const std::vector<std::string>& known_maps() {
  static const std::vector<std::string> names{"position", "normal-object", "coverage", "color"};
  return names;
}

bool is_known_map(const std::string& name) {
  const auto& k = known_maps();
  return std::find(k.begin(), k.end(), name) != k.end();
}

BakeResult bake(const Model& low, const BakeSettings& settings) {
  for (const std::string& m : settings.maps)
    if (!is_known_map(m)) throw Error("unknown map '" + m + "'");
  BakeResult result;
  for (const Object& o : low.objects)
    if (!o.has_uvs(settings.uv_set)) ++result.objects_without_uvs;
  if (result.objects_without_uvs == low.objects.size())
    throw Error(low.source.string() + ": no UV set " + std::to_string(settings.uv_set) +
                " to bake into (give the mesh UVs first, e.g. kiln param --method spherical)");

  auto t0 = std::chrono::steady_clock::now();
  RasterOptions ro;
  ro.width = settings.width;
  ro.height = settings.height;
  ro.supersample = settings.supersample;
  ro.uv_set = settings.uv_set;
  GBuffer g = rasterize(low, ro, settings.progress);
  result.raster = g.stats;
  result.seconds_raster = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<uint8_t> mask = settings.padding > 0 ? covered_mask(g) : std::vector<uint8_t>{};
  for (size_t i = 0; i < settings.maps.size(); ++i) {
    const std::string& name = settings.maps[i];
    if (settings.progress) settings.progress("bake " + name, double(i) / settings.maps.size());
    BakedMap map = name == "position"        ? bake_position(low, g)
                   : name == "normal-object" ? bake_normal_object(low, g)
                   : name == "coverage"      ? bake_coverage(g)
                                             : bake_vertex_color(low, g);
    if (map.pad && settings.padding > 0) {
      std::vector<uint8_t> filled = mask;
      dilate(map.image, filled, settings.padding);
    }
    result.maps.push_back(std::move(map));
  }
  if (settings.progress) settings.progress("bake", 1.0);
  result.seconds_maps = seconds_since(t0);
  return result;
}

std::filesystem::path write_map(const BakedMap& map, const std::filesystem::path& dir,
                                const std::optional<std::string>& format) {
  std::string ext = format ? "." + *format : map.extension;
  ImageWriteOptions options;
  options.type = map.type;
  // A data map forced into an integer format keeps 16 bits; a float map into EXR/TIFF stays float.
  if (format) {
    bool integer_format = ext == ".png";
    if (integer_format && (options.type == PixelType::Float || options.type == PixelType::Half))
      options.type = PixelType::UInt16;
    if (ext == ".exr" && (options.type == PixelType::UInt8 || options.type == PixelType::UInt16))
      options.type = PixelType::Float;
  }
  std::filesystem::path path = dir / (map.name + ext);
  write_image(map.image, path, options);
  return path;
}

}  // namespace kiln
