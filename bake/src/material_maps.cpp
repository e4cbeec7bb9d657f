// Material transfer from the high (see material_maps.h).
#include "material_maps.h"

#include <map>
#include <utility>

#include "kiln/mesh/error.h"
#include "kiln/raster/mip.h"
#include "kiln/raster/texture.h"
#include "kiln/raster/transfer.h"

namespace kiln::detail {

namespace {

std::string name_of(const Model& m) { return m.source.empty() ? std::string("high mesh") : m.source.string(); }

// Decodes each distinct image once per map, whichever materials share it.
class TextureCache {
 public:
  TextureCache(const Model& model, Filter filter) : model_(model), filter_(filter) {}

  const std::vector<Image>& levels(const Material& m, const TextureSlot& slot, const std::string& role) {
    auto key = std::pair{slot.embedded, slot.uri};
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    Image image = read_texture(model_, m, slot, role);
    std::vector<Image> chain = filter_ == Filter::Trilinear ? build_mip_chain(image) : std::vector<Image>{std::move(image)};
    return cache_.emplace(key, std::move(chain)).first->second;
  }

 private:
  const Model& model_;
  Filter filter_;
  std::map<std::pair<int, std::string>, std::vector<Image>> cache_;
};

RayMap as_ray_map(const char* name, TransferResult r) {
  RayMap rm;
  rm.map = {name, std::move(r.image), PixelType::UInt8, ".png", true, {}};
  rm.filled = std::move(r.filled);
  rm.stats.misses = r.missed_samples;
  return rm;
}

// The layer of material `m` for `kind`.
MaterialLayer layer_for(MapKind kind, const Material& m, TextureCache& cache, Filter filter) {
  MaterialLayer l;
  const TextureSlot* slot = nullptr;
  const char* role = "";
  switch (kind) {
    case MapKind::BaseColor:
      l.factor = {m.base_color.x, m.base_color.y, m.base_color.z, m.base_color.w};
      slot = &m.base_color_texture, role = "baseColor";
      break;
    case MapKind::Roughness:
      l.factor = {m.roughness, 1, 1, 1};
      l.swizzle = {1, -1, -1, -1};  // glTF: roughness in G
      slot = &m.metallic_roughness_texture, role = "metallicRoughness";
      break;
    case MapKind::Metallic:
      l.factor = {m.metallic, 1, 1, 1};
      l.swizzle = {2, -1, -1, -1};  // glTF: metalness in B
      slot = &m.metallic_roughness_texture, role = "metallicRoughness";
      break;
    case MapKind::Emissive: {
      const Vec3 e = m.emissive * m.emissive_strength;
      l.factor = {e.x, e.y, e.z, 1};
      slot = &m.emissive_texture, role = "emissive";
      break;
    }
    default: throw Error("internal: not a material map");
  }
  if (slot && !slot->empty()) {
    l.levels = cache.levels(m, *slot, role);
    l.options = sample_options(*slot, filter);
    l.uv_set = slot->uv_set;
  }
  return l;
}

}  // namespace

RayMap transfer_high_texture(const GBuffer& g, const PrimaryTrace& trace, const Model& high, const BakeSettings& settings) {
  const std::vector<SurfaceHit> hits = trace.hits.as_samples();
  if (!settings.high_texture.empty()) {
    Image texture = read_image(settings.high_texture);
    std::vector<Image> levels =
        settings.texture_filter == Filter::Trilinear ? build_mip_chain(texture) : std::vector<Image>{texture};
    SampleOptions options;
    options.filter = settings.texture_filter;
    RayMap rm = as_ray_map("texture", transfer_texture(g, hits, high, 0, levels, options));
    if (rm.map.image.color_space == ColorSpace::Linear) rm.map.type = PixelType::UInt16;
    return rm;
  }
  // Each material's baseColor image; the map keeps the channels and color space of the first.
  TextureCache cache(high, settings.texture_filter);
  MaterialChannel channel;
  channel.channels = 0;
  for (const Material& m : high.materials) {
    MaterialLayer l;
    if (!m.base_color_texture.empty()) {
      l.levels = cache.levels(m, m.base_color_texture, "baseColor");
      l.options = sample_options(m.base_color_texture, settings.texture_filter);
      l.uv_set = m.base_color_texture.uv_set;
      if (channel.channels == 0) {
        channel.channels = l.levels[0].channels;
        channel.color_space = l.levels[0].color_space;
      }
    }
    channel.layers.push_back(std::move(l));
  }
  if (channel.channels == 0) throw Error(name_of(high) + ": no baseColor texture to transfer (set the high texture)");
  // Materials without a texture have no value for this map: their hits are left for padding.
  for (MaterialLayer& l : channel.layers) l.defined = !l.levels.empty();
  channel.fallback.defined = false;
  RayMap rm = as_ray_map("texture", transfer_material(g, hits, high, channel));
  if (rm.map.image.color_space == ColorSpace::Linear) rm.map.type = PixelType::UInt16;
  return rm;
}

RayMap transfer_high_material(MapKind kind, const GBuffer& g, const PrimaryTrace& trace, const Model& high,
                              const BakeSettings& settings) {
  TextureCache cache(high, settings.texture_filter);
  MaterialChannel channel;
  for (const Material& m : high.materials) channel.layers.push_back(layer_for(kind, m, cache, settings.texture_filter));
  channel.fallback = layer_for(kind, Material{}, cache, settings.texture_filter);
  channel.channels = kind == MapKind::BaseColor ? 4 : kind == MapKind::Emissive ? 3 : 1;
  channel.color_space = kind == MapKind::BaseColor || kind == MapKind::Emissive ? ColorSpace::sRGB : ColorSpace::Linear;
  return as_ray_map(traits(kind).name, transfer_material(g, trace.hits.as_samples(), high, channel));
}

}  // namespace kiln::detail
