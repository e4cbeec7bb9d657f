#include "gltf_outputs.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>

#include "files.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "kiln/raster/image.h"
#include "kiln/raster/padding.h"
#include "kiln/raster/rasterize.h"
#include "kiln/raster/texture.h"
#include "model_parts.h"

namespace kiln::detail {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const BakedMap* find_map(const std::vector<BakedMap>& maps, const std::string& name) {
  for (const BakedMap& m : maps)
    if (m.name == name) return &m;
  return nullptr;
}

// Roughness (G) and metallic (B) of one material at texel (x, y) of a w x h map.
struct MaterialSource {
  double roughness = 1, metallic = 0;
  std::optional<Image> texture;  // the metallicRoughness image, texel for texel the map's
};

}  // namespace

GltfTextures gltf_textures(const std::map<std::string, std::filesystem::path>& maps, int uv_set,
                           bool high_texture_given) {
  GltfTextures t;
  t.uv_set = uv_set;
  auto png = [&](const char* name) -> std::filesystem::path {
    auto it = maps.find(name);
    if (it == maps.end() || lower(it->second.extension().string()) != ".png") return {};
    return it->second;
  };
  t.normal = png("normal");
  t.occlusion = png("ao");
  t.base_color = png("base-color");
  if (t.base_color.empty() && !high_texture_given) t.base_color = png("texture");
  if (t.base_color.empty()) t.base_color = png("color");
  t.emissive = png("emissive");
  if (std::filesystem::path orm = png("orm"); !orm.empty()) t.occlusion = t.metallic_roughness = orm;
  return t;
}

Model gltf_low(const Model& low, int uv_set, bool normal_mapped) {
  Model m = low;
  if (m.materials.empty()) {
    Material baked;
    baked.name = "baked";
    baked.metallic = 0;  // kiln's own material is dielectric (glTF's default is metal)
    m.materials.push_back(baked);
    for (Object& o : m.objects) o.materials.assign(o.triangles.size(), 0);
  }
  if (normal_mapped)
    for (Object& o : m.objects) {  // as bake.cpp's with_tangents, which the normal map was baked with
      if (!o.has_uvs(uv_set)) continue;
      if (o.normals.empty()) compute_vertex_normals(o);
      if (o.tangents.empty() || uv_set != 0) compute_tangents(o, uv_set);
    }
  return m;
}

BakedMap pack_orm(const Model& low, const BakeResult& result, const BakeSettings& settings, std::string* notes) {
  const BakedMap* ao = find_map(result.maps, "ao");
  if (result.maps.empty())
    throw Error("orm: a bake split into UDIM tiles or texture sets packs no ORM image yet (bake it unsplit)");
  if (!ao) throw Error("orm: packing occlusion, roughness and metallic needs the ao map (add ao to the maps)");
  const int w = ao->image.width, h = ao->image.height;
  const BakedMap* rough_map = find_map(result.maps, "roughness");
  const BakedMap* metal_map = find_map(result.maps, "metallic");
  BakedMap orm{"orm", Image(w, h, 3), PixelType::UInt16, ".png", false, {}};
  orm.image.color_space = ColorSpace::Linear;

  // Each material's values (index materials.size(): triangles without one, kiln's dielectric default).
  std::vector<MaterialSource> sources(low.materials.size() + 1);
  size_t textured = 0, by_factor = 0;
  for (size_t i = 0; i < low.materials.size(); ++i) {
    const Material& m = low.materials[i];
    MaterialSource& s = sources[i];
    s.roughness = std::clamp(m.roughness, 0.0, 1.0);
    s.metallic = std::clamp(m.metallic, 0.0, 1.0);
    const TextureSlot& slot = m.metallic_roughness_texture;
    if (slot.empty() || (rough_map && metal_map)) continue;
    if (slot.uv_set == settings.uv_set && !slot.has_transform()) {
      Image image = read_texture(low, m, slot, "metallicRoughness");
      if (image.width == w && image.height == h) {
        s.texture = std::move(image);
        ++textured;
        continue;
      }
    }
    ++by_factor;
  }
  const bool per_texel = !rough_map || !metal_map;
  std::vector<uint8_t> filled(size_t(w) * h, 0);
  if (per_texel) {
    // The material at each texel centre (conservative: small triangles keep their texels).
    RasterOptions ro;
    ro.width = w, ro.height = h, ro.supersample = 1, ro.uv_set = settings.uv_set, ro.conservative = true;
    const GBuffer g = rasterize(low, ro);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const TexelSample& ts = g.sample(x, y, 0);
        if (!ts.covered()) continue;
        const Object& o = low.objects[ts.object];
        int32_t mi = ts.triangle < o.materials.size() ? o.materials[ts.triangle] : kNoMaterial;
        const MaterialSource& s =
            sources[mi >= 0 && size_t(mi) < low.materials.size() ? size_t(mi) : low.materials.size()];
        float* px = orm.image.at(x, y);
        double r = s.roughness, mt = s.metallic;
        if (s.texture) {
          const float* t = s.texture->at(x, y);
          const int c = s.texture->channels;
          r *= t[std::min(1, c - 1)];
          mt *= t[std::min(2, c - 1)];
        }
        px[1] = float(std::clamp(r, 0.0, 1.0));
        px[2] = float(std::clamp(mt, 0.0, 1.0));
        filled[size_t(y) * w + x] = 1;
      }
    pad(orm.image, filled, settings.padding, settings.padding_mode);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* px = orm.image.at(x, y);
      px[0] = ao->image.at(x, y)[0];
      if (rough_map && rough_map->image.width == w && rough_map->image.height == h) px[1] = rough_map->image.at(x, y)[0];
      if (metal_map && metal_map->image.width == w && metal_map->image.height == h) px[2] = metal_map->image.at(x, y)[0];
    }
  if (notes) {
    std::string g = rough_map ? "the baked roughness map" : "", b = metal_map ? "the baked metallic map" : "";
    std::string own = textured && by_factor ? "the low's metallicRoughness textures and factors"
                      : textured            ? "the low's metallicRoughness textures (times the factors)"
                                            : "the low's material factors";
    *notes = "R ao, G roughness from " + (g.empty() ? own : g) + ", B metallic from " + (b.empty() ? own : b);
  }
  return orm;
}

void write_light_gltf(const LightBake& b, const OutputOptions& out, std::vector<WrittenFile>& written,
                      std::vector<std::string>& warnings) {
  const Scene& scene = *b.scene;
  const BakePlan& plan = b.result.plan;
  const bool irradiance = find_map(b.result.maps, plan.per_object && !plan.images.empty() ? plan.images[0] + "_irradiance" : "irradiance") != nullptr;
  const std::string source = irradiance ? "irradiance" : "lightmap";
  if (!irradiance)
    warnings.push_back(out.gltf.string() + ": MOZ_lightmap from the lightmap map, which holds E x albedo / pi: engines "
                       "multiply a light map by the base colour, so the albedo counts twice; bake irradiance too "
                       "(--maps irradiance,lightmap) for a light map they use as intended");

  // One light map image per atlas, or per receiver; its PNG and intensity.
  struct LightImage {
    std::filesystem::path png;
    double intensity = 1;
  };
  auto make_image = [&](const std::string& prefix) {
    const BakedMap* map = find_map(b.result.maps, prefix + source);
    if (!map) throw Error(out.gltf.string() + ": the bake has no map '" + prefix + source + "' for the light map");
    const Image& in = map->image;
    const double scale = irradiance ? 1.0 / M_PI : 1.0;  // irradiance E -> E / pi, a white surface's radiance
    double peak = 0;
    for (size_t i = 0; i < size_t(in.width) * in.height; ++i)
      for (int c = 0; c < std::min(3, in.channels); ++c) {
        const double v = in.pixels[i * in.channels + c] * scale;
        if (std::isfinite(v)) peak = std::max(peak, v);
      }
    LightImage li;
    li.intensity = peak > 0 ? peak : 1.0;
    Image png(in.width, in.height, 3);
    png.color_space = ColorSpace::sRGB;
    for (size_t i = 0; i < size_t(in.width) * in.height; ++i)
      for (int c = 0; c < 3; ++c) {
        const double v = in.pixels[i * in.channels + std::min(c, in.channels - 1)] * scale / li.intensity;
        png.pixels[i * 3 + c] = std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : 0.0f;
      }
    li.png = out.dir / (prefix + source + ".gltf.png");
    ImageWriteOptions wo;
    wo.type = PixelType::UInt8;
    write_image(png, li.png, wo);
    written.push_back({li.png, "the light map of the glTF: 8-bit sRGB, scaled by 1 / intensity"});
    return li;
  };

  // The receivers with their UV sets (lower sets filled from higher ones, as TEXCOORD_n must be
  // contiguous), colours, tangents and materials.
  Model m;
  m.source = scene.model.source;
  m.images = scene.model.images;
  GltfTextures textures;
  textures.lightmap_uv_set = b.settings.uv_set;
  if (!plan.per_object) {
    m.materials = scene.model.materials;
    const LightImage li = make_image("");
    textures.lightmap = li.png;
    textures.lightmap_intensity = li.intensity;
  }
  for (size_t k = 0; k < plan.receivers.size(); ++k) {
    const Object& src = scene.model.objects[plan.receivers[k]];
    Object c = geometry_of(src);
    c.uvs = src.uvs;
    c.tangents = src.tangents;
    c.colors = src.colors;
    c.source_faces = src.source_faces;
    for (size_t s = 1; s < c.uvs.size(); ++s)
      for (size_t j = 0; j < s; ++j)
        if (c.uvs[j].empty()) c.uvs[j] = c.uvs[s];
    c.materials = src.materials;
    if (plan.per_object) {
      // Its own image: its own copies of its materials, each with that light map.
      const LightImage li = make_image(k < plan.images.size() ? plan.images[k] + "_" : src.name + "_");
      GltfTextures own;
      own.lightmap = li.png;
      own.lightmap_intensity = li.intensity;
      own.lightmap_uv_set = b.settings.uv_set;
      std::map<int32_t, int32_t> copy_of;
      if (c.materials.empty()) c.materials.assign(c.triangles.size(), kNoMaterial);
      for (int32_t& mi : c.materials) {
        const bool valid = mi >= 0 && size_t(mi) < scene.model.materials.size();
        const int32_t key = valid ? mi : kNoMaterial;
        auto [it, fresh] = copy_of.try_emplace(key, int32_t(m.materials.size()));
        if (fresh) {
          Material copy;
          if (valid) {
            copy = scene.model.materials[size_t(mi)];
          } else {
            copy.name = src.name;
            copy.metallic = 0;  // kiln's own material is dielectric
          }
          m.materials.push_back(std::move(copy));
          if (textures.per_material.size() < m.materials.size()) textures.per_material.resize(m.materials.size());
          textures.per_material[size_t(it->second)] = own;
        }
        mi = it->second;
      }
    }
    m.objects.push_back(std::move(c));
  }
  save_gltf(m, out.gltf, textures);
  written.push_back({out.gltf, "the receivers with the light map attached as MOZ_lightmap, TEXCOORD_" +
                                   std::to_string(b.settings.uv_set)});
}

}  // namespace kiln::detail
