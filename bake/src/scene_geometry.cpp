// World-space object facts and surface materials for the lighting bakes (see scene_geometry.h).
#include "scene_geometry.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "kiln/raster/texture.h"

namespace kiln::detail {

namespace {

// Points within this fraction of the scene's size of a plane count as on it (float geometry
// and transforms move coplanar vertices by about that much).
constexpr double kPlaneTolerance = 1e-7;

const Material* material_of(const Scene& s, uint32_t object, uint32_t t) {
  const Object& o = s.model.objects[object];
  if (o.materials.empty() || t >= o.materials.size()) return nullptr;
  int32_t m = o.materials[t];
  return m >= 0 && size_t(m) < s.model.materials.size() ? &s.model.materials[size_t(m)] : nullptr;
}

// The slot's texture at the hit, sampled as glTF says (its UV set, sampler and transform); white
// when the texture is absent or unread (the factor alone then, as load_material_textures warned).
Vec3 texture_at(const Scene& s, const TextureSlot& slot, uint32_t object, uint32_t t, double b1, double b2) {
  if (slot.empty()) return {1, 1, 1};
  // Called per hit: a file's key is its URI, looked up without building a copy.
  auto it = slot.embedded >= 0 ? s.textures.find(texture_key(slot)) : s.textures.find(slot.uri);
  const Object& o = s.model.objects[object];
  if (it == s.textures.end() || !o.has_uvs(slot.uv_set)) return {1, 1, 1};
  const CornerAttribute<Vec2>& uvs = o.uvs[size_t(slot.uv_set)];
  Vec2 uv = uvs.at(t, 0) * (1 - b1 - b2) + uvs.at(t, 1) * b1 + uvs.at(t, 2) * b2;
  const Image& img = it->second;
  float v[4] = {1, 1, 1, 1};
  float* out = img.channels <= 4 ? v : nullptr;
  std::vector<float> wide;
  if (!out) wide.resize(size_t(img.channels)), out = wide.data();
  const SampleOptions so = sample_options(slot);
  uv = so.transform.apply(uv);
  if (so.filter == Filter::Nearest) sample_nearest(img, uv, so.wrap_u, so.wrap_v, out);
  else sample_bilinear(img, uv, so.wrap_u, so.wrap_v, out);
  return img.channels >= 3 ? Vec3{out[0], out[1], out[2]} : Vec3{out[0], out[0], out[0]};
}

}  // namespace

std::vector<ObjectGeometry> object_geometry(const Scene& scene) {
  const auto& objects = scene.model.objects;
  std::vector<ObjectGeometry> out(objects.size());
  tbb::parallel_for(size_t(0), objects.size(), [&](size_t i) {
    const Object& o = objects[i];
    ObjectGeometry& g = out[i];
    g.world.reserve(o.positions.size());
    for (Vec3 p : o.positions) {
      g.world.push_back(o.transform.is_identity() ? p : transform_point(o.transform, p));
      g.bounds.extend(g.world.back());
    }
    g.face_normal.reserve(o.triangles.size());
    for (const auto& t : o.triangles)
      g.face_normal.push_back(normalize(cross(g.world[t[1]] - g.world[t[0]], g.world[t[2]] - g.world[t[0]])));
    // Convexity: O(triangles × vertices), early exit at the first vertex in front. Very large
    // convex objects would cost too much to prove: past the budget they count as non-convex,
    // which only keeps shadow rays that could have been skipped.
    const double tol = kPlaneTolerance * std::max(g.bounds.diagonal(), 1e-30);
    const double budget = 2e8;
    g.convex = !o.triangles.empty() && double(o.triangles.size()) * double(g.world.size()) <= budget;
    for (size_t t = 0; g.convex && t < o.triangles.size(); ++t) {
      Vec3 n = g.face_normal[t];
      if (n == Vec3{}) continue;
      Vec3 a = g.world[o.triangles[t][0]];
      for (const Vec3& p : g.world)
        if (dot(p - a, n) > tol) {
          g.convex = false;
          break;
        }
    }
  });
  return out;
}

double texel_world_size(const Object& o, const ObjectGeometry& g, int set, size_t t, int width, int height) {
  return texel_world_size(o, g.world, set, t, width, height);
}

double texel_world_size(const Object& o, const std::vector<Vec3>& p, int set, size_t t, int width, int height) {
  const double a2 = uv_triangle_area(o, set, t);
  const auto& tri = o.triangles[t];
  const double a3 = length(cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]])) / 2;
  const double s = a2 > 0 ? std::sqrt(a3 / (a2 * double(width) * double(height))) : 0.0;
  return std::isfinite(s) ? s : 0.0;
}

bool faces_away_from_point(const ObjectGeometry& g, const Object& o, Vec3 p) {
  const double tol = kPlaneTolerance * std::max(g.bounds.diagonal(), 1e-30);
  for (size_t t = 0; t < o.triangles.size(); ++t) {
    Vec3 n = g.face_normal[t];
    if (n != Vec3{} && dot(p - g.world[o.triangles[t][0]], n) > tol) return false;
  }
  return true;
}

bool faces_away_from_direction(const ObjectGeometry& g, Vec3 to_light) {
  for (const Vec3& n : g.face_normal)
    if (dot(n, to_light) > 1e-12) return false;
  return true;
}

bool faces_away_from_box(const ObjectGeometry& g, const Object& o, const Bounds3& b) {
  if (b.empty()) return true;
  for (int c = 0; c < 8; ++c) {
    Vec3 p{c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z};
    if (!faces_away_from_point(g, o, p)) return false;
  }
  return true;
}

Vec3 surface_albedo(const Scene& s, uint32_t object, uint32_t t, double b1, double b2) {
  if (object < s.albedo_override.size() && !std::isnan(s.albedo_override[object].x)) return s.albedo_override[object];
  Vec3 a{1, 1, 1};
  if (const Material* m = material_of(s, object, t))
    a = mul(m->base_color.xyz(), texture_at(s, m->base_color_texture, object, t, b1, b2));
  const Object& o = s.model.objects[object];
  if (!o.colors.empty()) {
    Vec4 c = o.colors.at(t, 0);
    Vec4 c1 = o.colors.at(t, 1), c2 = o.colors.at(t, 2);
    double b0 = 1 - b1 - b2;
    a = mul(a, Vec3{c.x * b0 + c1.x * b1 + c2.x * b2, c.y * b0 + c1.y * b1 + c2.y * b2, c.z * b0 + c1.z * b1 + c2.z * b2});
  }
  // Albedo above 1 would create energy; clamp as any physically based renderer does.
  return {std::clamp(a.x, 0.0, 1.0), std::clamp(a.y, 0.0, 1.0), std::clamp(a.z, 0.0, 1.0)};
}

Vec3 surface_emission(const Scene& s, uint32_t object, uint32_t t, double b1, double b2) {
  if (object < s.emission_override.size() && !std::isnan(s.emission_override[object].x))
    return s.emission_override[object];
  const Material* m = material_of(s, object, t);
  if (!m || m->emissive == Vec3{} || m->emissive_strength == 0) return {};
  return mul(m->emissive, texture_at(s, m->emissive_texture, object, t, b1, b2)) * m->emissive_strength;
}

std::vector<Vec3> material_emission_bounds(const Scene& s) {
  std::vector<Vec3> out;
  for (const Material& m : s.model.materials) {
    if (m.emissive == Vec3{} || m.emissive_strength == 0) {
      out.push_back({});
      continue;
    }
    Vec3 tex{1, 1, 1};
    auto it = m.emissive_texture.empty() ? s.textures.end() : s.textures.find(texture_key(m.emissive_texture));
    if (it != s.textures.end()) {
      tex = {};
      const Image& img = it->second;
      for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
          const float* p = img.at(x, y);
          tex = max(tex, img.channels >= 3 ? Vec3{p[0], p[1], p[2]} : Vec3{p[0], p[0], p[0]});
        }
    }
    out.push_back(mul(m.emissive, tex) * m.emissive_strength);
  }
  return out;
}

Vec3 triangle_emission_bound(const Scene& s, const std::vector<Vec3>& bounds, uint32_t object, uint32_t t) {
  if (object < s.emission_override.size() && !std::isnan(s.emission_override[object].x))
    return s.emission_override[object];
  const Object& o = s.model.objects[object];
  if (o.materials.empty() || t >= o.materials.size()) return {};
  int32_t m = o.materials[t];
  return m >= 0 && size_t(m) < bounds.size() ? bounds[size_t(m)] : Vec3{};
}

bool triangle_double_sided(const Scene& s, uint32_t object, uint32_t t) {
  const Object& o = s.model.objects[object];
  if (o.materials.empty() || t >= o.materials.size()) return false;
  int32_t m = o.materials[t];
  return m >= 0 && size_t(m) < s.double_sided.size() && s.double_sided[size_t(m)];
}

bool object_reflects(const Scene& s, uint32_t object) {
  if (object < s.albedo_override.size() && !std::isnan(s.albedo_override[object].x))
    return max_component(s.albedo_override[object]) > 0;
  const Object& o = s.model.objects[object];
  if (o.materials.empty()) return true;
  for (int32_t m : o.materials) {
    if (m < 0 || size_t(m) >= s.model.materials.size()) return true;
    if (max_component(s.model.materials[size_t(m)].base_color.xyz()) > 0) return true;
  }
  return false;
}

}  // namespace kiln::detail
