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

// Images attached to every material of the written glTF (file paths; "" = none). In .gltf they
// are referenced by a URI relative to the .gltf; in .glb their bytes are embedded.
struct GltfTextures {
  std::filesystem::path base_color;  // baseColorTexture (sRGB)
  std::filesystem::path normal;      // normalTexture (tangent space, OpenGL green up)
  std::filesystem::path occlusion;   // occlusionTexture (R channel)
  std::filesystem::path emissive;    // emissiveTexture
};

// .gltf or .glb by extension. Writes POSITION, NORMAL, TANGENT, TEXCOORD_n, COLOR_0 (corners
// unwelded where attributes differ), materials, node transforms. Atomic.
void save_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures = {});

// Chooses by extension: .obj, .gltf, .glb. Others throw.
void save_mesh(const Model& model, const std::filesystem::path& path, const GltfTextures& textures = {});

}  // namespace kiln
