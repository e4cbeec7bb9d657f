// kiln's in-memory model, one for every file format.
//
// A Model holds objects; an Object is a triangle list whose corners carry their own attribute
// indices (OBJ-style), so a position can have several normals or UVs: UV seams and hard edges are
// representable without duplicating positions.
//
// Conventions (every loader converts to them, every writer converts back):
// - UVs are OBJ/OpenGL style: v points up, (0,0) is the bottom-left of the image. glTF's v points
//   down and is flipped on load and save (v_kiln = 1 - v_gltf).
// - Colors are linear RGBA in [0,1]. 8-bit sources (PLY uchar, OBJ colors) are taken as
//   sRGB-encoded and decoded on load.
// - Triangles are counter-clockwise seen from the side their normal points to.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln {

// One attribute stored per triangle corner: `index[3 * t + c]` selects the value of corner c of
// triangle t. Absent when `index` is empty.
template <class T>
struct CornerAttribute {
  std::vector<T> values;
  std::vector<uint32_t> index;

  bool empty() const { return index.empty(); }
  const T& at(size_t triangle, int corner) const { return values[index[3 * triangle + corner]]; }
  T& at(size_t triangle, int corner) { return values[index[3 * triangle + corner]]; }
};

inline constexpr int32_t kNoMaterial = -1;

// How a texture repeats outside [0,1] (glTF sampler wrapS / wrapT).
enum class TextureWrap : uint8_t { Repeat, ClampToEdge, MirroredRepeat };

// One texture a material reads: its image, the UV set, the sampler and KHR_texture_transform.
struct TextureSlot {
  std::string uri;    // path or URI as written in the source (relative to Model::source); "" if embedded
  int embedded = -1;  // index into Model::images when the image's bytes are in the file
  int uv_set = 0;     // texCoord (KHR_texture_transform's texCoord overrides the texture's)
  TextureWrap wrap_u = TextureWrap::Repeat, wrap_v = TextureWrap::Repeat;
  bool nearest = false;  // magFilter NEAREST; otherwise bilinear (kiln's transfer may use trilinear)
  // KHR_texture_transform in glTF's UV space (v down): uv' = translate(offset) rotate(rotation)
  // scale(scale) uv. Identity when the extension is absent.
  Vec2 offset{0, 0};
  double rotation = 0;  // radians
  Vec2 scale{1, 1};
  double strength = 1;  // normalTexture.scale or occlusionTexture.strength

  bool empty() const { return uri.empty() && embedded < 0; }
  bool has_transform() const { return offset.x != 0 || offset.y != 0 || rotation != 0 || scale.x != 1 || scale.y != 1; }
  // The image coordinate (kiln's convention, v up) at which mesh UV `uv` reads this texture.
  Vec2 transform_uv(Vec2 uv) const;
};

// An image whose bytes are stored in the mesh file (a GLB buffer view or a data: URI).
struct EmbeddedImage {
  std::string name;       // the glTF image's name, else "image N": for messages
  std::string mime_type;  // "image/png", "image/jpeg", ... ("" when the file does not say)
  std::vector<uint8_t> bytes;
};

// How a material's alpha is read (glTF alphaMode).
enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

struct Material {
  std::string name;
  bool double_sided = false;            // glTF doubleSided: lit and emitting on both sides
  AlphaMode alpha_mode = AlphaMode::Opaque;
  double alpha_cutoff = 0.5;            // Mask: alpha below it is cut out
  Vec4 base_color{1, 1, 1, 1};          // linear RGBA factor
  TextureSlot base_color_texture;       // sRGB
  double metallic = 1, roughness = 1;   // glTF's defaults
  TextureSlot metallic_roughness_texture;  // G roughness, B metallic (linear)
  Vec3 emissive{0, 0, 0};               // linear RGB factor
  TextureSlot emissive_texture;         // sRGB
  double emissive_strength = 1.0;       // KHR_materials_emissive_strength
  TextureSlot normal_texture;           // tangent space, OpenGL (green up) as glTF defines it
  TextureSlot occlusion_texture;        // R channel
};

struct Object {
  std::string name;
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into positions
  std::vector<int32_t> materials;                  // per triangle into Model::materials, or kNoMaterial; empty = none
  CornerAttribute<Vec3> normals;                   // unit length
  std::vector<CornerAttribute<Vec2>> uvs;          // UV sets: [0] = TEXCOORD_0 / OBJ vt, [1] = TEXCOORD_1
  CornerAttribute<Vec4> tangents;                  // xyz unit tangent, w = bitangent sign (+1/-1)
  CornerAttribute<Vec4> colors;                    // linear RGBA
  Mat4 transform;                                  // object to world (glTF node chain); identity elsewhere
  size_t source_faces = 0;                         // faces in the file before triangulation

  size_t triangle_count() const { return triangles.size(); }
  bool has_uvs(int set = 0) const { return set >= 0 && set < int(uvs.size()) && !uvs[set].empty(); }
  Vec3 corner_position(size_t t, int c) const { return positions[triangles[t][c]]; }
};

struct Model {
  std::vector<Object> objects;
  std::vector<Material> materials;
  std::vector<EmbeddedImage> images;  // referenced by TextureSlot::embedded
  std::filesystem::path source;  // the file it was loaded from, for messages and relative URIs
  size_t objects_with_computed_normals = 0;  // set by load_mesh (LoadOptions::compute_missing_normals)
  std::vector<std::string> warnings;         // non-fatal load problems ("x.obj: line 3: cannot read x.mtl")

  size_t triangle_count() const;
  size_t vertex_count() const;
  Bounds3 bounds() const;  // of object-space positions after each object's transform
};

}  // namespace kiln
