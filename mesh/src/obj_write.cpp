// Wavefront OBJ writer. Numbers are written with std::to_chars' shortest round-trip form, so
// load_mesh(save_obj(m)) reproduces positions, UVs and normals bit for bit.
#include <charconv>
#include <cstdio>
#include <string>

#include "formats.h"
#include "kiln/mesh/error.h"

namespace kiln::detail {

namespace {

void append_number(std::string& out, double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.push_back(' ');
  out.append(buffer, end);
}

void append_index(std::string& out, size_t value) {
  char buffer[24];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, end);
}

// OBJ vertex colors are per position: only written when every corner's color is its position's.
bool colors_per_position(const Object& o) {
  if (o.colors.empty() || o.colors.values.size() != o.positions.size()) return false;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      if (o.colors.index[3 * t + c] != o.triangles[t][c]) return false;
  return true;
}

// OBJ names end at the line; newlines inside a name would start a new statement.
std::string clean_name(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out.empty() ? "object" : out;
}

}  // namespace

void write_obj(const Model& model, const std::filesystem::path& path) {
  std::string out;
  out.reserve(1 << 20);
  out += "# written by kiln\n";
  size_t position_base = 1, uv_base = 1, normal_base = 1;
  for (const Object& o : model.objects) {
    out += "o " + clean_name(o.name) + "\n";
    const bool colors = colors_per_position(o);
    for (size_t i = 0; i < o.positions.size(); ++i) {
      // OBJ has no node transforms: bake the object's transform into what is written.
      Vec3 p = o.transform.is_identity() ? o.positions[i] : transform_point(o.transform, o.positions[i]);
      out += 'v';
      append_number(out, p.x);
      append_number(out, p.y);
      append_number(out, p.z);
      if (colors) {
        const Vec4& c = o.colors.values[i];
        append_number(out, linear_to_srgb(c.x));
        append_number(out, linear_to_srgb(c.y));
        append_number(out, linear_to_srgb(c.z));
      }
      out += '\n';
    }
    const bool uvs = o.has_uvs(0);
    if (uvs) {
      for (const Vec2& t : o.uvs[0].values) {
        out += "vt";
        append_number(out, t.x);
        append_number(out, t.y);
        out += '\n';
      }
    }
    const bool normals = !o.normals.empty();
    if (normals) {
      for (const Vec3& n0 : o.normals.values) {
        Vec3 n = o.transform.is_identity() ? n0 : normalize(transform_normal(o.transform, n0));
        out += "vn";
        append_number(out, n.x);
        append_number(out, n.y);
        append_number(out, n.z);
        out += '\n';
      }
    }
    int32_t material = kNoMaterial;
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      int32_t m = o.materials.empty() ? kNoMaterial : o.materials[t];
      if (m != material && m >= 0 && size_t(m) < model.materials.size()) {
        out += "usemtl " + clean_name(model.materials[size_t(m)].name) + "\n";
        material = m;
      }
      out += 'f';
      for (int c = 0; c < 3; ++c) {
        out += ' ';
        append_index(out, position_base + o.triangles[t][c]);
        if (uvs || normals) out += '/';
        if (uvs) append_index(out, uv_base + o.uvs[0].index[3 * t + c]);
        if (normals) {
          out += '/';
          append_index(out, normal_base + o.normals.index[3 * t + c]);
        }
      }
      out += '\n';
    }
    position_base += o.positions.size();
    if (uvs) uv_base += o.uvs[0].values.size();
    if (normals) normal_base += o.normals.values.size();
  }

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) throw Error(path.string() + ": cannot open for writing");
  bool ok = std::fwrite(out.data(), 1, out.size(), file) == out.size();
  ok = (std::fclose(file) == 0) && ok;
  if (!ok) throw Error(path.string() + ": write failed (disk full?)");
}

}  // namespace kiln::detail
