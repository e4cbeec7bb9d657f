// Mesh files in and out. Every function throws kiln::Error naming the file and the element at
// fault; none crashes or hangs on malformed input.
//
// Readers: .obj (own parser: OpenMesh's OBJ reader drops groups, usemtl without an .mtl file and
// several vt/vn per position), .ply/.off/.stl (OpenMesh readers feeding kiln's model directly,
// so non-manifold and duplicate faces are kept and reported instead of dropped), .gltf/.glb
// (tinygltf: every primitive of every mesh node in the default scene, with node transforms).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln {

struct LoadOptions {
  // Angle-weighted vertex normals for objects that have none (most scans, STL, OFF).
  bool compute_missing_normals = true;
};

// Loads by extension (case-insensitive). Refuses (throws) on: missing/unreadable file, a
// directory, empty or truncated file, NaN/Inf attribute values, out-of-range indices, glTF
// accessors that run past their buffers, a file with no triangles.
Model load_mesh(const std::filesystem::path& path, const LoadOptions& options = {});

// Writes positions, all UV sets (vt of set 0 only: OBJ has one), normals, groups per object and
// usemtl per material. Atomic (see atomic_file.h).
void save_obj(const Model& model, const std::filesystem::path& path);

// Images kiln attaches to the materials of a written glTF (file paths; "" = none, and then the
// material's own texture of that slot, if any, is written). In .gltf they are referenced by a URI
// relative to the .gltf; in .glb their bytes are embedded (PNG or JPEG only: glTF's image types).
//
// A material's own textures (Model::materials' TextureSlots) are carried over with their UV set,
// sampler (wrap, nearest) and KHR_texture_transform: a file by URI (.gltf) or embedded (.glb); an
// embedded image (Model::images) embedded again in .glb, or beside a .gltf as
// <image name>.png/.jpg (sanitized, made unique; written atomically). Images that are neither
// PNG nor JPEG are dropped.
struct GltfTextures {
  std::filesystem::path base_color;          // baseColorTexture (sRGB); baseColorFactor becomes 1
  std::filesystem::path normal;              // normalTexture (tangent space, OpenGL green up)
  std::filesystem::path occlusion;           // occlusionTexture (R channel)
  // metallicRoughnessTexture (G roughness, B metallic; a packed ORM image is also given as
  // `occlusion`); metallicFactor and roughnessFactor become 1.
  std::filesystem::path metallic_roughness;
  std::filesystem::path emissive;            // emissiveTexture; emissiveFactor becomes 1
  int uv_set = 0;                            // texCoord of the images above (the UV set they were baked in)

  // A light map (8-bit sRGB PNG: linear radiance / lightmap_intensity, sRGB-encoded) as the
  // MOZ_lightmap material extension that three.js and Hubs read:
  // {"MOZ_lightmap": {"index": texture, "texCoord": lightmap_uv_set, "intensity": lightmap_intensity}},
  // listed in extensionsUsed (never extensionsRequired: the asset renders without it).
  std::filesystem::path lightmap;
  int lightmap_uv_set = 1;
  double lightmap_intensity = 1;

  // Per-material sets: when material i of the model has an entry here (i < per_material.size()),
  // that entry's fields are its set instead of the fields above (all of them: an empty path there
  // means no image of that slot from kiln, whatever the top-level fields say). The entry at index
  // model.materials.size(), if present, is the set of the default material the writer adds for
  // triangles without one. Entries' own per_material lists are ignored. Used to attach each
  // texture set of a split-by-material bake to its material.
  std::vector<GltfTextures> per_material;

  // The set for material `material` (an index into Model::materials, or materials.size() for the
  // writer's default material): per_material[material] when present, else *this.
  const GltfTextures& for_material(size_t material) const {
    return material < per_material.size() ? per_material[material] : *this;
  }
};

// .gltf or .glb by extension. Writes POSITION, NORMAL, TANGENT, TEXCOORD_n, COLOR_0 (corners
// unwelded where attributes differ), materials, node transforms. Atomic.
//
// TANGENT: the object's own tangents when it has them; otherwise, for an object whose triangles
// use a material with a normal map, MikkTSpace tangents (compute_tangents, kiln/mesh/tangents.h)
// of the normal map's UV set, as kiln bakes normal maps and as glTF specifies for missing tangents.
// Materials: the factors and textures of Model::materials (see GltfTextures above); a material of
// a model read from a format without PBR materials (.obj, .ply, .off, .stl) and the default
// material added for triangles without one are dielectric (metallicFactor 0).
void save_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures = {});

// Chooses by extension: .obj, .gltf, .glb. Others throw.
void save_mesh(const Model& model, const std::filesystem::path& path, const GltfTextures& textures = {});

}  // namespace kiln
