#include "part_model.h"

#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"

namespace kiln::detail {

namespace {

// The corners of triangles `tris` of an attribute (values shared); empty when the attribute is
// (or its index is too short for `triangles` triangles).
template <class T>
CornerAttribute<T> corners_of(const CornerAttribute<T>& a, const std::vector<uint32_t>& tris, size_t triangles) {
  CornerAttribute<T> c;
  if (a.empty() || a.index.size() < 3 * triangles) return c;
  c.values = a.values;
  c.index.reserve(3 * tris.size());
  for (uint32_t t : tris)
    for (int k = 0; k < 3; ++k) c.index.push_back(a.index[3 * size_t(t) + k]);
  return c;
}

// Object `o` with only triangles `tris`. Copied whole first, so that fields without a value per
// triangle or corner come along.
Object piece(const Object& o, const std::vector<uint32_t>& tris) {
  Object p = o;
  const size_t n = o.triangles.size();
  p.triangles.resize(tris.size());
  for (size_t i = 0; i < tris.size(); ++i) p.triangles[i] = o.triangles[tris[i]];
  if (!o.materials.empty()) {
    p.materials.assign(tris.size(), kNoMaterial);
    for (size_t i = 0; i < tris.size(); ++i)
      if (tris[i] < o.materials.size()) p.materials[i] = o.materials[tris[i]];
  }
  p.normals = corners_of(o.normals, tris, n);
  p.tangents = corners_of(o.tangents, tris, n);
  p.colors = corners_of(o.colors, tris, n);
  for (size_t s = 0; s < o.uvs.size(); ++s) p.uvs[s] = corners_of(o.uvs[s], tris, n);
  return p;
}

void shift_uvs(Object& o, int uv_set, Vec2 shift) {
  if (!o.has_uvs(uv_set) || (shift.x == 0 && shift.y == 0)) return;
  for (Vec2& v : o.uvs[uv_set].values) v = {v.x - shift.x, v.y - shift.y};
}

void drop_uvs(Object& o, int uv_set) {
  if (o.has_uvs(uv_set)) o.uvs[uv_set] = {};
}

}  // namespace

PartModel part_model(const Model& src, const TriangleMask& mask, int uv_set, Vec2 shift) {
  PartModel out;
  Model& m = out.model;
  // Everything but the objects (the bake reads the objects and the materials).
  m.materials = src.materials;
  m.source = src.source;
  m.objects_with_computed_normals = src.objects_with_computed_normals;
  std::vector<Object> rest;
  for (size_t oi = 0; oi < src.objects.size(); ++oi) {
    const Object& o = src.objects[oi];
    std::vector<uint32_t> kept, others;
    for (size_t t = 0; t < o.triangles.size(); ++t)
      (oi < mask.size() && t < mask[oi].size() && mask[oi][t] ? kept : others).push_back(uint32_t(t));
    const bool had_uvs = o.has_uvs(uv_set);
    if (others.empty()) {
      m.objects.push_back(o);
      shift_uvs(m.objects.back(), uv_set, shift);
    } else if (kept.empty()) {
      m.objects.push_back(o);
      drop_uvs(m.objects.back(), uv_set);
      out.hidden_objects += had_uvs;
    } else {
      m.objects.push_back(piece(o, kept));
      shift_uvs(m.objects.back(), uv_set, shift);
      rest.push_back(piece(o, others));
      drop_uvs(rest.back(), uv_set);
      out.hidden_objects += had_uvs;
    }
  }
  for (Object& o : rest) m.objects.push_back(std::move(o));
  return out;
}

Model with_object_tangents(const Model& low) {
  Model m = low;
  for (Object& o : m.objects) {
    if (!o.tangents.empty() || !o.has_uvs(0) || o.uvs[0].index.size() < 3 * o.triangles.size()) continue;
    if (o.normals.empty()) {
      Object framed = o;
      compute_vertex_normals(framed);
      compute_tangents(framed, 0);
      o.tangents = std::move(framed.tangents);
    } else {
      compute_tangents(o, 0);
    }
  }
  return m;
}

}  // namespace kiln::detail
