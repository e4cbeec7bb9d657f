#include "kiln/bake/maps.h"

#include "kiln/mesh/error.h"

namespace kiln {

namespace {
using P = PixelType;
// kind, name, needs_high, traces_rays, reads_hits, padded, stitchable, lighting, type, extension
const std::vector<MapTraits> kTable{
    {MapKind::Position, "position", false, false, true, true, true, false, P::Float, ".exr"},
    {MapKind::NormalObject, "normal-object", false, false, true, true, true, false, P::UInt16, ".png"},
    {MapKind::Coverage, "coverage", false, false, false, false, false, false, P::Float, ".exr"},
    {MapKind::Color, "color", false, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Normal, "normal", true, false, true, true, false, false, P::UInt16, ".png"},
    {MapKind::Height, "height", true, false, true, true, true, false, P::UInt16, ".png"},
    {MapKind::Ao, "ao", false, true, true, true, true, false, P::UInt16, ".png"},
    {MapKind::BentNormal, "bent-normal", false, true, true, true, true, false, P::UInt16, ".png"},
    {MapKind::Thickness, "thickness", false, true, true, true, true, false, P::UInt16, ".png"},
    {MapKind::Miss, "miss", true, false, true, false, false, false, P::Float, ".exr"},
    {MapKind::Texture, "texture", true, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Curvature, "curvature", false, false, true, true, true, false, P::UInt16, ".png"},
    {MapKind::Id, "id", false, false, true, true, false, false, P::UInt8, ".png"},
    {MapKind::Solid, "solid", false, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::ReactionDiffusion, "reaction-diffusion", false, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::BaseColor, "base-color", true, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Roughness, "roughness", true, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Metallic, "metallic", true, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Emissive, "emissive", true, false, true, true, true, false, P::UInt8, ".png"},
    {MapKind::Irradiance, "irradiance", false, true, false, true, true, true, P::Float, ".exr"},
    {MapKind::Lightmap, "lightmap", false, true, false, true, true, true, P::Float, ".exr"},
};
}  // namespace

const std::vector<MapTraits>& map_table() { return kTable; }

const MapTraits& traits(MapKind kind) { return kTable[size_t(kind)]; }

std::optional<MapKind> find_map(std::string_view name) {
  for (const MapTraits& t : kTable)
    if (name == t.name) return t.kind;
  return std::nullopt;
}

std::string geometry_map_names(const char* separator) {
  std::string out;
  for (const MapTraits& t : kTable)
    if (!t.lighting) out += (out.empty() ? "" : separator) + std::string(t.name);
  return out;
}

MapKind parse_map(std::string_view name) {
  if (auto k = find_map(name)) return *k;
  throw Error("unknown map '" + std::string(name) + "' (known: " + geometry_map_names() +
              "; lighting: irradiance, lightmap)");
}

std::vector<MapKind> parse_maps(std::string_view list) {
  std::vector<MapKind> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t comma = list.find(',', start);
    if (comma == std::string_view::npos) comma = list.size();
    std::string_view item = list.substr(start, comma - start);
    if (!item.empty()) out.push_back(parse_map(item));
    start = comma + 1;
  }
  return out;
}

}  // namespace kiln
