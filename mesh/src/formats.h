// Per-format readers and writers behind io.h (private to kiln_mesh).
#pragma once

#include "kiln/mesh/io.h"

namespace kiln::detail {

Model load_obj(const std::filesystem::path& path);
Model load_openmesh(const std::filesystem::path& path);  // .ply .off .stl
Model load_gltf(const std::filesystem::path& path);      // .gltf .glb
void write_obj(const Model& model, const std::filesystem::path& path);
void write_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures);

// Shared checks every reader applies before returning: finite attributes, indices in range,
// at least one triangle. Throws kiln::Error naming `path` and the first bad element.
void check_model(const Model& model, const std::filesystem::path& path);

}  // namespace kiln::detail
