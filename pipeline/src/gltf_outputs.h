// The glTF assets the pipeline writes beside the maps: the low mesh of a geometry bake with its
// maps attached (and the packed ORM image), and the receivers of a light bake with their light
// map (MOZ_lightmap).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/model.h"
#include "kiln/pipeline/light_bake.h"
#include "kiln/pipeline/outputs.h"

namespace kiln::detail {

// The glTF slots of one set of maps (map name -> written file; files that are not PNG are not
// attached): normal -> normalTexture; ao -> occlusionTexture; base-color, else texture (the
// high's baseColor, not a --high-texture), else color -> baseColorTexture; emissive ->
// emissiveTexture; orm -> occlusionTexture and metallicRoughnessTexture. `uv_set`: the set
// they were baked in.
GltfTextures gltf_textures(const std::map<std::string, std::filesystem::path>& maps, int uv_set,
                           bool high_texture_given);

// The low as a geometry bake's glTF holds it: a material ("baked", dielectric) on every triangle
// when it has none, and, with `normal_mapped`, the tangent frame the normal map was baked in
// (bake.cpp: MikkTSpace of the baked UV set, vertex normals where an object has none; an
// object's own tangents kept when the set is 0).
Model gltf_low(const Model& low, int uv_set, bool normal_mapped);

// The occlusion-roughness-metallic image of a bake with an `ao` map: R = ao; G = roughness,
// B = metallic from the baked roughness/metallic maps when the bake has them, else per texel
// from the low's material there (the triangle at the texel centre): its metallicRoughness
// texture (times the factors) when it is in the baked UV set, without a transform and of the
// map's size, else its factors; materials of formats without PBR are dielectric. Padded as the
// bake's maps; 0 beyond. `notes` gets one line saying where G and B came from. Throws
// kiln::Error when the bake has no ao map, or no maps at all (a split bake: its maps are in
// its parts, which this does not pack yet).
BakedMap pack_orm(const Model& low, const BakeResult& result, const BakeSettings& settings, std::string* notes);

// Writes out.gltf: the receivers of the light bake with the UV sets the maps were baked in and
// their materials, each material given the light map as MOZ_lightmap (see README, light maps in
// glTF). The light map image is an 8-bit sRGB PNG DIR/<map>.gltf.png (per object:
// DIR/<object>_<map>.gltf.png) of the `irradiance` map / pi (the radiance of a white diffuse
// surface, which engines multiply by the base colour), else of the `lightmap` map (then with
// a warning: it holds the albedo already), scaled by 1 / intensity so its largest channel is 1;
// the intensity goes into the extension. Appends the files to `written`.
void write_light_gltf(const LightBake& bake, const OutputOptions& out, std::vector<WrittenFile>& written,
                      std::vector<std::string>& warnings);

}  // namespace kiln::detail
