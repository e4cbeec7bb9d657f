// The high's own normal maps composited into its shading normal (see high_normal_map.h).
#include "high_normal_map.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "kiln/mesh/error.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "kiln/raster/texture.h"

namespace kiln::detail {

namespace {

// The CLI says which flag this is (cli/terminal.cpp).
constexpr const char* kIgnore = "(bake without the high's normal maps to ignore it)";

std::string material_label(const Material& m, size_t index) {
  return m.name.empty() ? "material " + std::to_string(index) : m.name;
}

}  // namespace

HighNormalMap::HighNormalMap(const Model& high) : high_(high) {
  // The materials some triangle uses.
  std::vector<char> used(high.materials.size(), 0);
  for (const Object& o : high.objects)
    for (int32_t m : o.materials)
      if (m >= 0 && size_t(m) < used.size()) used[size_t(m)] = 1;

  // Each distinct image decoded once, whichever materials share it.
  std::map<std::pair<int, std::string>, std::shared_ptr<const std::vector<Image>>> images;
  layer_of_material_.assign(high.materials.size(), -1);
  for (size_t i = 0; i < high.materials.size(); ++i) {
    const Material& m = high.materials[i];
    const TextureSlot& slot = m.normal_texture;
    if (!used[i] || slot.empty()) continue;
    auto& levels = images[{slot.embedded, slot.uri}];
    if (!levels) {
      Image image;
      try {
        image = read_texture(high, m, slot, "normal");
      } catch (const Error& e) {
        throw Error(std::string(e.what()) + " " + kIgnore);
      }
      if (image.channels != 3 && image.channels != 4)
        throw Error(texture_name(high, m, slot, "normal") + ": a normal texture needs RGB channels, the image has " +
                    std::to_string(image.channels) + " (a height map?) " + kIgnore);
      // read_texture gives a normal texture's stored values (it is data), whatever its tag.
      levels = std::make_shared<const std::vector<Image>>(std::vector<Image>{std::move(image)});
    }
    Layer l;
    l.levels = levels;
    l.options = sample_options(slot, Filter::Bilinear);  // nearest when the sampler says so
    l.uv_set = slot.uv_set;
    l.strength = slot.strength;
    layer_of_material_[i] = int(layers_.size());
    layers_.push_back(std::move(l));
    material_names_.push_back(material_label(m, i));
  }
  if (layers_.empty()) return;

  // Per object, a tangent frame for each UV set its normal textures read.
  objects_.resize(high.objects.size());
  for (size_t k = 0; k < high.objects.size(); ++k) {
    const Object& o = high.objects[k];
    std::vector<int> sets;
    for (int32_t m : o.materials) {
      if (m < 0 || size_t(m) >= layer_of_material_.size() || layer_of_material_[size_t(m)] < 0) continue;
      const int set = layers_[size_t(layer_of_material_[size_t(m)])].uv_set;
      if (std::find(sets.begin(), sets.end(), set) == sets.end()) sets.push_back(set);
    }
    for (int set : sets) {
      if (!o.has_uvs(set)) {
        warnings_.push_back("high object '" + o.name + "' has no UV set " + std::to_string(set) +
                            " for its material's normal texture: its normals are baked without it");
        continue;
      }
      if (set == 0 && !o.tangents.empty()) {
        objects_[k].frames.emplace_back(set, o.tangents);
        continue;
      }
      Object copy;
      copy.name = o.name;
      copy.positions = o.positions;
      copy.triangles = o.triangles;
      copy.normals = o.normals;
      copy.uvs = {o.uvs[size_t(set)]};
      if (copy.normals.empty()) compute_vertex_normals(copy);
      compute_tangents(copy, 0);
      objects_[k].frames.emplace_back(set, std::move(copy.tangents));
    }
  }
}

Vec3 HighNormalMap::perturb(const HitPoint& h, Vec3 n) const {
  const Object& o = high_.objects[h.object];
  if (o.materials.empty()) return n;
  const int32_t m = o.materials[h.triangle];
  if (m < 0 || size_t(m) >= layer_of_material_.size() || layer_of_material_[size_t(m)] < 0) return n;
  const Layer& l = layers_[size_t(layer_of_material_[size_t(m)])];
  const CornerAttribute<Vec4>* frame = objects_[h.object].frame(l.uv_set);
  if (!frame) return n;
  const double b0 = h.b0(), b1 = h.b1, b2 = h.b2;
  const CornerAttribute<Vec2>& uvs = o.uvs[size_t(l.uv_set)];
  const Vec2 uv = uvs.at(h.triangle, 0) * b0 + uvs.at(h.triangle, 1) * b1 + uvs.at(h.triangle, 2) * b2;
  float c[4];
  sample(*l.levels, uv, {}, {}, l.options, c);
  // glTF: normalize((2c - 1) * (scale, scale, 1)).
  const Vec3 tn = normalize(Vec3{(2.0 * c[0] - 1) * l.strength, (2.0 * c[1] - 1) * l.strength, 2.0 * c[2] - 1});
  if (tn == Vec3{}) return n;
  const Vec4 &t0 = frame->at(h.triangle, 0), &t1 = frame->at(h.triangle, 1), &t2 = frame->at(h.triangle, 2);
  const Vec3 T = t0.xyz() * b0 + t1.xyz() * b1 + t2.xyz() * b2;
  const double w = (t0.w * b0 + t1.w * b1 + t2.w * b2) < 0 ? -1.0 : 1.0;
  const Vec3 B = cross(n, T) * w;
  const Vec3 p = normalize(T * tn.x + B * tn.y + n * tn.z);
  return p == Vec3{} ? n : p;
}

}  // namespace kiln::detail
