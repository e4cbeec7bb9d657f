// The high's own normal maps (its materials' glTF normalTexture), composited into the high's
// shading normal at each primary hit before the normal and normal-object maps read it, so a
// sculpt with a tiling detail normal map bakes its detail too (private to kiln_bake).
//
// As glTF viewers decode a normal texture (glTF 2.0, 3.9.3 and the MikkTSpace recommendation):
// the texel c is linear data (an sRGB-tagged file is taken back to its stored values), the
// tangent-space normal n = normalize((2c - 1) * (s, s, 1)) with s = normalTexture.scale
// (TextureSlot::strength), OpenGL convention (green up); the perturbed normal is
// normalize(T n.x + B n.y + N n.z) with T and N the hit's interpolated, unnormalised tangent and
// normal and B = w cross(N, T): the inverse of bake_tangent_normal's decode, so a high coincident
// with the low bakes its own normal texture back. The texture is read with its own sampler and
// KHR_texture_transform at the hit's UV (its UV set); the tangent frame is not rotated with the
// transform, as viewers do not. The frame is computed in the high object's space; a moved high
// object's perturbed normal goes to world space as a normal (inverse transpose).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "embree_scene.h"
#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"
#include "kiln/raster/sample.h"

namespace kiln::detail {

class HighNormalMap {
 public:
  // Decodes the normalTexture of every material that a triangle of `high` uses (read_texture's
  // kiln::Error for a missing or undecodable image; an image without RGB channels is refused
  // too), and per object and UV set the tangent frame those textures are in: the file's TANGENT
  // for UV set 0 when the object has it, else MikkTSpace (compute_tangents) on a copy of the
  // object (with vertex normals computed when it has none). Once per bake.
  explicit HighNormalMap(const Model& high);

  // No material of the high has a normal texture: nothing to composite.
  bool empty() const { return layers_.empty(); }
  // Some triangle of object `object` has a material with a normal texture it can read.
  bool applies(uint32_t object) const { return object < objects_.size() && !objects_[object].frames.empty(); }
  // The materials whose normal textures are composited, by name ("material N" when unnamed).
  const std::vector<std::string>& materials() const { return material_names_; }
  // Objects whose triangles name a normal texture in a UV set they lack (baked without it).
  const std::vector<std::string>& warnings() const { return warnings_; }

  // n: the high's shading normal at hit h in its object's space, of any length (the
  // interpolated vertex normal, or the face normal). The perturbed unit normal, or n itself
  // where the hit's material has no normal texture or the frame is degenerate.
  Vec3 perturb(const HitPoint& h, Vec3 n) const;

 private:
  struct Layer {
    std::shared_ptr<const std::vector<Image>> levels;
    SampleOptions options;
    int uv_set = 0;
    double strength = 1;
  };
  struct ObjectFrames {
    std::vector<std::pair<int, CornerAttribute<Vec4>>> frames;  // per UV set: per-corner tangents
    const CornerAttribute<Vec4>* frame(int uv_set) const {
      for (const auto& [set, t] : frames)
        if (set == uv_set) return &t;
      return nullptr;
    }
  };
  const Model& high_;
  std::vector<int> layer_of_material_;  // per material: index into layers_, -1 = none
  std::vector<Layer> layers_;
  std::vector<ObjectFrames> objects_;
  std::vector<std::string> material_names_, warnings_;
};

}  // namespace kiln::detail
