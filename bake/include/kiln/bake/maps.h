// The maps kiln bakes, typed: one enum and one table of what each map needs and how it is
// stored. The names ("ao", "normal-object", ...) are the interface of `kiln bake --maps` and of
// the Python module; they are converted to kinds here and nowhere else.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln {

enum class MapKind : uint8_t {
  Position,
  NormalObject,
  Coverage,
  Color,
  Normal,
  Height,
  Ao,
  BentNormal,
  Thickness,
  Miss,
  Texture,
  Curvature,
  Id,
  Solid,       // a solid texture at each sample's surface point (kiln/bake/solid.h)
  ReactionDiffusion,  // a Gray-Scott pattern simulated on the surface (kiln/bake/reaction_diffusion.h)
  BaseColor,   // material transfer: the high's material at each hit, factor x texture
  Roughness,
  Metallic,
  Emissive,
  Irradiance,  // lighting maps: a lit scene, bake_lighting (kiln/bake/lighting.h)
  Lightmap,
};

struct MapTraits {
  MapKind kind;
  const char* name;         // the --maps name
  bool needs_high;          // only defined with a high mesh to trace rays to
  bool traces_rays;         // traces rays of its own (beyond the primary rays a high mesh needs)
  bool reads_hits;          // with a high mesh, read off the primary rays' hit points
  bool padded;              // padding grows it into empty texels
  bool stitchable;          // seam stitching may blend its two sides (not frame-dependent, not a label)
  bool lighting;            // a lit-scene map (bake_lighting), not a geometry map (bake)
  PixelType type;           // default file pixel type
  const char* extension;    // default file extension, with the dot
};

// Every kind, in the order `kiln bake --help` lists them.
const std::vector<MapTraits>& map_table();
const MapTraits& traits(MapKind kind);
inline const char* map_name(MapKind kind) { return traits(kind).name; }
std::optional<MapKind> find_map(std::string_view name);
// The kind of `name`; throws kiln::Error "unknown map 'x' (known: ...)" otherwise.
MapKind parse_map(std::string_view name);
// "ao,normal" -> {Ao, Normal}; empty items dropped; throws for unknown names.
std::vector<MapKind> parse_maps(std::string_view comma_list);
// The geometry (non-lighting) map names, comma-separated, for messages and help.
std::string geometry_map_names(const char* separator = ", ");

}  // namespace kiln
