// Per-format readers and writers behind io.h (private to kiln_mesh).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "kiln/mesh/io.h"

namespace kiln::detail {

// How the OBJ reader splits its work: files of at least `parallel_from` bytes have their plain
// `v` and `f` lines parsed on every core, in chunks of about `chunk` bytes, before the one
// ordered pass (obj_read.cpp). The result is the same either way; tests shrink both to test that.
struct ObjReadOptions {
  size_t parallel_from = size_t(4) << 20;
  size_t chunk = size_t(256) << 10;
};
Model load_obj(const std::filesystem::path& path, const ObjReadOptions& options = {});
Model load_openmesh(const std::filesystem::path& path);  // .ply .off .stl
Model load_gltf(const std::filesystem::path& path);      // .gltf .glb
void write_obj(const Model& model, const std::filesystem::path& path);
void write_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures);

// Shared checks every reader applies before returning: finite attributes, indices in range,
// at least one triangle. Throws kiln::Error naming `path` and the first bad element.
void check_model(const Model& model, const std::filesystem::path& path);

// Triangulates a simple polygon (3D, roughly planar) by ear clipping in its best-fit (Newell)
// plane; appends triangles of local corner indices (0..n-1) wound like the polygon. Degenerate
// polygons fall back to a fan, so n-2 triangles are always produced. (triangulate.cpp)
void triangulate_polygon(const std::vector<Vec3>& polygon, std::vector<std::array<uint32_t, 3>>& out);

// sRGB transfer function (IEC 61966-2-1), for 8-bit and OBJ colors.
inline double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
inline double linear_to_srgb(double c) {
  return c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

}  // namespace kiln::detail
