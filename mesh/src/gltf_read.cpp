// glTF 2.0 reader (.gltf with external or data: buffers, .glb), after the Khronos glTF 2.0
// specification, sections 3.6 (buffers, accessors, sparse accessors), 3.7 (meshes), 3.5 (nodes)
// and 3.9 (materials).
//
// tinygltf parses the JSON and loads buffers; everything it hands over is treated as untrusted:
// every accessor is checked against its bufferView and buffer (offset + stride * (count - 1) +
// element size <= length) before a byte is read, every index into a glTF array is range-checked,
// and index values are checked against the vertex count. Images are never decoded here (only
// raster/ knows images): a custom image callback accepts them untouched, so materials keep URIs.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>

#include "formats.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/trs.h"

namespace kiln::detail {
namespace {

// Accessors with no bufferView are all zeros (plus sparse values); their size is bounded by no
// buffer, so cap them to keep a hostile "count" from exhausting memory.
constexpr size_t kMaxUnbackedCount = size_t(1) << 26;
// Extensions that change how geometry is stored; kiln cannot read such files correctly.
constexpr const char* kUnsupportedGeometryExtensions[] = {"KHR_draco_mesh_compression",
                                                          "EXT_meshopt_compression", "KHR_mesh_quantization"};

// Images are kept as URIs: accept the bytes tinygltf found without decoding them.
// Images stay encoded: kiln decodes them where it samples them (raster/, which alone knows image
// formats). Embedded ones (a buffer view, a data: URI; tinygltf leaves their uri empty) keep
// their bytes in image->image; external files are read again, by path, when used.
bool keep_image_undecoded(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                          const unsigned char* bytes, int size, void*) {
  if (image->uri.empty() && bytes && size > 0) image->image.assign(bytes, bytes + size);
  return true;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  for (char& c : s)
    if (c == '\n') c = ';';
  return s;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// URIs in glTF are percent-encoded (the writer encodes spaces etc.); materials keep file paths.
std::string percent_decode(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && hex_value(uri[i + 1]) >= 0 && hex_value(uri[i + 2]) >= 0) {
      out += char(hex_value(uri[i + 1]) * 16 + hex_value(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

const char* component_name(int component) {
  switch (component) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "byte";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "unsigned byte";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "short";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "unsigned short";
    case TINYGLTF_COMPONENT_TYPE_INT: return "int";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "unsigned int";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "float";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "double";
    default: return "unknown component type";
  }
}

size_t component_size(int component) {
  switch (component) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;  // double is not a glTF 2.0 accessor component type
  }
}

size_t component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

// One component as a double, normalized integers mapped per glTF 2.0 section 3.11.
double read_component(const unsigned char* p, int component, bool normalized) {
  switch (component) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: return 0;
  }
}

// Which accessor layouts an attribute accepts.
struct Layout {
  std::vector<int> types;                   // TINYGLTF_TYPE_*
  std::vector<int> float_or_normalized;     // component types; integers must be normalized
  std::vector<int> integers;                // component types read as plain integers (indices)
};

class Reader {
 public:
  Reader(const tinygltf::Model& gltf, const std::filesystem::path& path)
      : gltf_(gltf), path_(path), file_(path.string()) {}

  Model read() {
    check_required_extensions();
    Model model;
    model.source = path_;
    for (size_t i = 0; i < gltf_.materials.size(); ++i) model.materials.push_back(material(int(i)));
    model.images = std::move(images_);

    std::vector<int> roots = scene_roots();
    std::vector<char> visited(gltf_.nodes.size(), 0);
    for (int root : roots) visit(root, Mat4::identity(), visited, model, 0);

    if (model.triangle_count() == 0) {
      std::string why = gltf_.meshes.empty() ? "no meshes" : "no triangles in the scene's mesh nodes";
      if (skipped_primitives_ > 0)
        why += " (" + std::to_string(skipped_primitives_) + " point/line primitives skipped)";
      throw Error(file_ + ": " + why);
    }
    if (empty_primitives_ > 0)
      model.warnings.push_back(file_ + ": " + std::to_string(empty_primitives_) + " primitives without triangles skipped");
    if (skipped_primitives_ > 0)
      model.warnings.push_back(file_ + ": " + std::to_string(skipped_primitives_) +
                               " point/line primitives skipped (kiln reads triangles only)");
    return model;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error(file_ + ": " + what); }

  template <class Vec>
  void check_index(int index, const Vec& array, const std::string& what) const {
    if (index < 0 || size_t(index) >= array.size())
      fail(what + " " + std::to_string(index) + " out of range (" + std::to_string(array.size()) + " in file)");
  }

  void check_required_extensions() const {
    for (const std::string& ext : gltf_.extensionsRequired)
      for (const char* bad : kUnsupportedGeometryExtensions)
        if (ext == bad) fail("requires extension " + ext + ", which kiln does not support");
  }

  // Default scene, else scene 0, else every node that is nobody's child.
  std::vector<int> scene_roots() const {
    if (!gltf_.scenes.empty()) {
      int s = gltf_.defaultScene >= 0 ? gltf_.defaultScene : 0;
      check_index(s, gltf_.scenes, "scene");
      return gltf_.scenes[size_t(s)].nodes;
    }
    std::vector<char> is_child(gltf_.nodes.size(), 0);
    for (const tinygltf::Node& n : gltf_.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = 1;
    std::vector<int> roots;
    for (size_t i = 0; i < gltf_.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(int(i));
    return roots;
  }

  Mat4 local_transform(const tinygltf::Node& node, int index) const {
    std::string where = "node " + std::to_string(index);
    Mat4 m;
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) fail(where + ": matrix has " + std::to_string(node.matrix.size()) + " values, not 16");
      for (int i = 0; i < 16; ++i) m.m[size_t(i)] = node.matrix[size_t(i)];
      for (double v : m.m)
        if (!std::isfinite(v)) fail(where + ": matrix is not finite");
      return m;
    }
    // M = T * R * S (glTF 2.0 section 3.5.3); rotation is a unit quaternion (x, y, z, w).
    auto need = [&](const std::vector<double>& v, size_t n, const char* what) {
      if (!v.empty() && v.size() != n) fail(where + ": " + what + " needs " + std::to_string(n) + " values");
      for (double x : v)
        if (!std::isfinite(x)) fail(where + ": " + what + " is not finite");
    };
    need(node.translation, 3, "translation");
    need(node.rotation, 4, "rotation");
    need(node.scale, 3, "scale");
    double t[3] = {0, 0, 0}, r[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    std::copy(node.translation.begin(), node.translation.end(), t);
    std::copy(node.rotation.begin(), node.rotation.end(), r);
    std::copy(node.scale.begin(), node.scale.end(), s);
    if (!trs_matrix(t, r, s, m)) fail(where + ": rotation is a zero quaternion");
    return m;
  }

  void visit(int index, const Mat4& parent, std::vector<char>& visited, Model& model, int depth) {
    check_index(index, gltf_.nodes, "node");
    // The node hierarchy must be a forest (section 3.5.1); a cycle would recurse forever.
    if (visited[size_t(index)]) fail("node " + std::to_string(index) + " appears twice in the scene hierarchy");
    if (depth > 1000) fail("node hierarchy deeper than 1000 levels");
    visited[size_t(index)] = 1;
    const tinygltf::Node& node = gltf_.nodes[size_t(index)];
    Mat4 world = parent * local_transform(node, index);
    if (node.mesh >= 0) {
      check_index(node.mesh, gltf_.meshes, "node " + std::to_string(index) + ": mesh");
      add_mesh(node, world, model);
    }
    for (int child : node.children) visit(child, world, visited, model, depth + 1);
  }

  void add_mesh(const tinygltf::Node& node, const Mat4& world, Model& model) {
    const tinygltf::Mesh& mesh = gltf_.meshes[size_t(node.mesh)];
    std::string name = !node.name.empty() ? node.name : !mesh.name.empty() ? mesh.name : "mesh" + std::to_string(node.mesh);
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      std::string where = "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(p);
      const tinygltf::Primitive& prim = mesh.primitives[p];
      int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
          mode == TINYGLTF_MODE_LINE_STRIP) {
        ++skipped_primitives_;
        continue;
      }
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
        fail(where + ": unknown primitive mode " + std::to_string(mode));
      for (const char* bad : kUnsupportedGeometryExtensions)
        if (prim.extensions.count(bad)) fail(where + ": uses " + std::string(bad) + ", which kiln does not support");
      Object object = primitive(prim, mode, where);
      if (object.triangles.empty()) {
        ++empty_primitives_;  // e.g. a strip of two indices: nothing to bake, no empty object
        continue;
      }
      object.name = mesh.primitives.size() > 1 ? name + "." + std::to_string(p) : name;
      object.transform = world;
      model.objects.push_back(std::move(object));
    }
  }

  Object primitive(const tinygltf::Primitive& prim, int mode, const std::string& where) {
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) fail(where + ": no POSITION attribute");
    static const Layout kVec3Float{{TINYGLTF_TYPE_VEC3}, {TINYGLTF_COMPONENT_TYPE_FLOAT}, {}};
    static const Layout kVec4Float{{TINYGLTF_TYPE_VEC4}, {TINYGLTF_COMPONENT_TYPE_FLOAT}, {}};
    static const Layout kTexcoord{{TINYGLTF_TYPE_VEC2},
                                  {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                                  {}};
    static const Layout kColor{{TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4},
                               {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                               {}};
    static const Layout kIndices{{TINYGLTF_TYPE_SCALAR},
                                 {},
                                 {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT}};

    Object o;
    size_t comps = 0;
    std::vector<double> pos = read_accessor(pos_it->second, "POSITION", kVec3Float, where, comps);
    size_t n = pos.size() / 3;
    o.positions.resize(n);
    for (size_t i = 0; i < n; ++i) o.positions[i] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};

    // Per-vertex attributes become corner attributes whose index is the vertex index.
    auto attribute = [&](const std::string& semantic, const Layout& layout, size_t& got) -> std::vector<double> {
      auto it = prim.attributes.find(semantic);
      if (it == prim.attributes.end()) return {};
      std::vector<double> v = read_accessor(it->second, semantic, layout, where, got);
      if (v.size() / got != n)
        fail(where + ": " + semantic + " accessor " + std::to_string(it->second) + " has " +
             std::to_string(v.size() / got) + " elements but POSITION has " + std::to_string(n));
      return v;
    };
    std::vector<double> v = attribute("NORMAL", kVec3Float, comps);
    if (!v.empty()) {
      o.normals.values.resize(n);
      for (size_t i = 0; i < n; ++i) {
        Vec3 nrm{v[3 * i], v[3 * i + 1], v[3 * i + 2]};
        // The spec requires unit normals; renormalize what float storage rounded (zero stays zero).
        Vec3 unit = normalize(nrm);
        o.normals.values[i] = (unit == Vec3{}) ? nrm : unit;
      }
    }
    v = attribute("TANGENT", kVec4Float, comps);
    if (!v.empty()) {
      o.tangents.values.resize(n);
      for (size_t i = 0; i < n; ++i) o.tangents.values[i] = {v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]};
    }
    for (int set = 0; set < 8; ++set) {
      v = attribute("TEXCOORD_" + std::to_string(set), kTexcoord, comps);
      if (v.empty()) break;
      CornerAttribute<Vec2> uv;
      uv.values.resize(n);
      for (size_t i = 0; i < n; ++i) uv.values[i] = {v[2 * i], 1.0 - v[2 * i + 1]};  // glTF v points down
      o.uvs.push_back(std::move(uv));
    }
    v = attribute("COLOR_0", kColor, comps);
    if (!v.empty()) {
      o.colors.values.resize(n);
      for (size_t i = 0; i < n; ++i)
        o.colors.values[i] = {v[comps * i], v[comps * i + 1], v[comps * i + 2], comps == 4 ? v[comps * i + 3] : 1.0};
    }

    // Vertex indices: the index accessor, or 0..n-1 for non-indexed primitives.
    std::vector<uint32_t> idx;
    std::string idx_name = "vertex";
    if (prim.indices >= 0) {
      std::vector<double> raw = read_accessor(prim.indices, "indices", kIndices, where, comps);
      idx_name = "indices accessor " + std::to_string(prim.indices);
      idx.resize(raw.size());
      for (size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] >= double(n))
          fail(where + ": " + idx_name + ": index " + std::to_string(uint64_t(raw[i])) + " at position " +
               std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)");
        idx[i] = uint32_t(raw[i]);
      }
    } else {
      if (n > std::numeric_limits<uint32_t>::max()) fail(where + ": too many vertices");
      idx.resize(n);
      for (size_t i = 0; i < n; ++i) idx[i] = uint32_t(i);
    }

    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3 != 0)
        fail(where + ": " + std::to_string(idx.size()) + " " + idx_name +
             " indices do not make whole triangles (not a multiple of 3)");
      for (size_t i = 0; i + 2 < idx.size(); i += 3) o.triangles.push_back({idx[i], idx[i + 1], idx[i + 2]});
    } else {
      // Strips and fans (section 3.7.2.1); the repeated-vertex triangles strips use for restarts
      // carry no surface and are dropped.
      for (size_t i = 0; i + 2 < idx.size(); ++i) {
        std::array<uint32_t, 3> t = mode == TINYGLTF_MODE_TRIANGLE_STRIP
                                        ? std::array<uint32_t, 3>{idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]}
                                        : std::array<uint32_t, 3>{idx[i + 1], idx[i + 2], idx[0]};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        o.triangles.push_back(t);
      }
    }
    o.source_faces = o.triangles.size();

    std::vector<uint32_t> corners;
    corners.reserve(3 * o.triangles.size());
    for (const auto& t : o.triangles) corners.insert(corners.end(), t.begin(), t.end());
    if (!o.normals.values.empty()) o.normals.index = corners;
    if (!o.tangents.values.empty()) o.tangents.index = corners;
    if (!o.colors.values.empty()) o.colors.index = corners;
    for (auto& uv : o.uvs) uv.index = corners;

    if (prim.material >= 0) {
      check_index(prim.material, gltf_.materials, where + ": material");
      o.materials.assign(o.triangles.size(), prim.material);
    }
    return o;
  }

  // Reads accessor `index` as doubles (components interleaved), validating its layout and every
  // byte range before reading. `components` returns the element's component count.
  std::vector<double> read_accessor(int index, const std::string& semantic, const Layout& layout,
                                    const std::string& where, size_t& components) const {
    std::string name = where + ": " + semantic + " accessor " + std::to_string(index);
    check_index(index, gltf_.accessors, where + ": " + semantic + " accessor");
    const tinygltf::Accessor& a = gltf_.accessors[size_t(index)];

    bool type_ok = std::find(layout.types.begin(), layout.types.end(), a.type) != layout.types.end();
    bool is_float_or_norm = std::find(layout.float_or_normalized.begin(), layout.float_or_normalized.end(),
                                      a.componentType) != layout.float_or_normalized.end() &&
                            (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT || a.normalized);
    bool is_int = std::find(layout.integers.begin(), layout.integers.end(), a.componentType) != layout.integers.end();
    if (!type_ok || !(is_float_or_norm || is_int)) {
      std::string want;
      for (int t : layout.types) want += std::string(want.empty() ? "" : "/") + type_name(t);
      std::string comp;
      for (int c : layout.float_or_normalized)
        comp += std::string(comp.empty() ? "" : "/") + (c == TINYGLTF_COMPONENT_TYPE_FLOAT ? "" : "normalized ") +
                component_name(c);
      for (int c : layout.integers) comp += std::string(comp.empty() ? "" : "/") + component_name(c);
      fail(name + " is " + type_name(a.type) + " of " + (a.normalized ? "normalized " : "") +
           component_name(a.componentType) + ", expected " + want + " of " + comp);
    }

    size_t ncomp = component_count(a.type);
    size_t csize = component_size(a.componentType);
    size_t elem = ncomp * csize;
    bool normalized = is_float_or_norm && a.normalized;  // indices never are
    components = ncomp;
    std::vector<double> out;

    if (a.bufferView >= 0) {
      const unsigned char* base = nullptr;
      size_t stride = 0;
      view_range(a.bufferView, a.byteOffset, a.count, elem, 0, name, base, stride);
      out.resize(a.count * ncomp);
      for (size_t i = 0; i < a.count; ++i)
        for (size_t c = 0; c < ncomp; ++c)
          out[i * ncomp + c] = read_component(base + i * stride + c * csize, a.componentType, normalized);
    } else {
      if (a.count > kMaxUnbackedCount) fail(name + ": count " + std::to_string(a.count) + " without a bufferView");
      out.assign(a.count * ncomp, 0.0);
    }

    if (a.sparse.isSparse) {
      // Sparse substitution (section 3.6.2.3): `count` (index, value) pairs replace elements.
      const auto& s = a.sparse;
      if (s.count < 0 || size_t(s.count) > a.count)
        fail(name + ": sparse count " + std::to_string(s.count) + " exceeds accessor count " + std::to_string(a.count));
      int ict = s.indices.componentType;
      if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(name + ": sparse indices must be unsigned byte/short/int, not " + component_name(ict));
      if (s.indices.byteOffset < 0 || s.values.byteOffset < 0) fail(name + ": negative sparse byteOffset");
      size_t count = size_t(s.count);
      const unsigned char* ibase = nullptr;
      const unsigned char* vbase = nullptr;
      size_t istride = 0, vstride = 0;
      view_range(s.indices.bufferView, size_t(s.indices.byteOffset), count, component_size(ict), component_size(ict),
                 name + " sparse indices", ibase, istride);
      view_range(s.values.bufferView, size_t(s.values.byteOffset), count, elem, elem, name + " sparse values", vbase,
                 vstride);
      for (size_t k = 0; k < count; ++k) {
        double target = read_component(ibase + k * istride, ict, false);
        if (target >= double(a.count))
          fail(name + ": sparse index " + std::to_string(uint64_t(target)) + " out of range (" +
               std::to_string(a.count) + " elements)");
        size_t t = size_t(target);
        for (size_t c = 0; c < ncomp; ++c)
          out[t * ncomp + c] = read_component(vbase + k * vstride + c * csize, a.componentType, normalized);
      }
    }

    for (size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i]))
        fail(name + ": element " + std::to_string(i / ncomp) + " is not finite (" + std::to_string(out[i]) + ")");
    return out;
  }

  // Validates that `count` elements of `elem` bytes, starting `offset` bytes into bufferView
  // `view` and spaced by its byteStride (or `forced_stride` when nonzero, for sparse data that is
  // always tightly packed), lie inside the view and the view inside its buffer. Returns the
  // address of the first element and the stride.
  void view_range(int view, size_t offset, size_t count, size_t elem, size_t forced_stride, const std::string& name,
                  const unsigned char*& base, size_t& stride) const {
    check_index(view, gltf_.bufferViews, name + ": bufferView");
    const tinygltf::BufferView& bv = gltf_.bufferViews[size_t(view)];
    std::string vname = name + ": bufferView " + std::to_string(view);
    check_index(bv.buffer, gltf_.buffers, vname + ": buffer");
    const tinygltf::Buffer& buf = gltf_.buffers[size_t(bv.buffer)];
    size_t buffer_len = buf.data.size();
    if (bv.byteOffset > buffer_len || bv.byteLength > buffer_len - bv.byteOffset)
      fail(vname + " (offset " + std::to_string(bv.byteOffset) + ", length " + std::to_string(bv.byteLength) +
           ") runs past buffer " + std::to_string(bv.buffer) + " (" + std::to_string(buffer_len) + " bytes)");
    stride = forced_stride ? forced_stride : (bv.byteStride ? bv.byteStride : elem);
    if (!forced_stride && bv.byteStride && bv.byteStride < elem)
      fail(vname + ": byteStride " + std::to_string(bv.byteStride) + " is smaller than the element (" +
           std::to_string(elem) + " bytes)");
    if (count > 0) {
      size_t len = bv.byteLength;
      // offset + stride * (count - 1) + elem <= len, evaluated without overflow.
      bool fits = offset <= len && elem <= len - offset && (count - 1) <= (len - offset - elem) / stride;
      if (!fits)
        fail(name + " (offset " + std::to_string(offset) + ", " + std::to_string(count) + " elements of " +
             std::to_string(elem) + " bytes, stride " + std::to_string(stride) + ") runs past bufferView " +
             std::to_string(view) + " (" + std::to_string(len) + " bytes)");
    }
    base = buf.data.data() + bv.byteOffset + offset;
  }

  // The texture slot of a material's textureInfo: image, sampler, texCoord and
  // KHR_texture_transform. Embedded images are copied into images_ once each.
  TextureSlot texture_slot(int texture, int tex_coord, const tinygltf::ExtensionMap& extensions,
                           const std::string& what) {
    TextureSlot slot;
    if (texture < 0) return slot;
    check_index(texture, gltf_.textures, what + " texture");
    const tinygltf::Texture& tex = gltf_.textures[size_t(texture)];
    if (tex.source < 0) return slot;  // e.g. only an extension source (KTX2, WebP) that kiln ignores
    check_index(tex.source, gltf_.images, what + " texture image");
    const tinygltf::Image& image = gltf_.images[size_t(tex.source)];
    if (!image.uri.empty()) slot.uri = percent_decode(image.uri);
    else slot.embedded = embedded_image(tex.source);
    if (tex_coord < 0 || tex_coord > 7) fail(what + " texture: texCoord " + std::to_string(tex_coord) + " is out of range");
    slot.uv_set = tex_coord;
    if (tex.sampler >= 0) {
      check_index(tex.sampler, gltf_.samplers, what + " texture sampler");
      const tinygltf::Sampler& s = gltf_.samplers[size_t(tex.sampler)];
      slot.wrap_u = wrap_mode(s.wrapS);
      slot.wrap_v = wrap_mode(s.wrapT);
      slot.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
    }
    auto ext = extensions.find("KHR_texture_transform");
    if (ext != extensions.end()) read_texture_transform(ext->second, slot, what);
    return slot;
  }

  static TextureWrap wrap_mode(int gl) {
    if (gl == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return TextureWrap::ClampToEdge;
    if (gl == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return TextureWrap::MirroredRepeat;
    return TextureWrap::Repeat;
  }

  void read_texture_transform(const tinygltf::Value& t, TextureSlot& slot, const std::string& what) const {
    auto number = [&](const tinygltf::Value& v, const char* field) {
      if (!v.IsNumber()) fail(what + " texture: KHR_texture_transform " + field + " is not a number");
      double x = v.GetNumberAsDouble();
      if (!std::isfinite(x)) fail(what + " texture: KHR_texture_transform " + field + " is not finite");
      return x;
    };
    auto pair = [&](const char* field, Vec2& out) {
      if (!t.Has(field)) return;
      const tinygltf::Value& v = t.Get(field);
      if (!v.IsArray() || v.ArrayLen() != 2) fail(what + " texture: KHR_texture_transform " + field + " is not two numbers");
      out = {number(v.Get(0), field), number(v.Get(1), field)};
    };
    pair("offset", slot.offset);
    pair("scale", slot.scale);
    if (t.Has("rotation")) slot.rotation = number(t.Get("rotation"), "rotation");
    if (t.Has("texCoord")) {
      double c = number(t.Get("texCoord"), "texCoord");
      if (c < 0 || c > 7 || c != std::floor(c)) fail(what + " texture: KHR_texture_transform texCoord is out of range");
      slot.uv_set = int(c);
    }
  }

  int embedded_image(int source) {
    auto [it, added] = embedded_.try_emplace(source, int(images_.size()));
    if (!added) return it->second;
    const tinygltf::Image& image = gltf_.images[size_t(source)];
    EmbeddedImage out;
    out.name = image.name.empty() ? "image " + std::to_string(source) : image.name;
    out.mime_type = image.mimeType;
    out.bytes.assign(image.image.begin(), image.image.end());
    images_.push_back(std::move(out));
    return it->second;
  }

  Material material(int index) {
    const tinygltf::Material& m = gltf_.materials[size_t(index)];
    std::string where = "material " + std::to_string(index);
    Material out;
    out.name = m.name;
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      out.base_color = {pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2], pbr.baseColorFactor[3]};
    if (m.emissiveFactor.size() == 3) out.emissive = {m.emissiveFactor[0], m.emissiveFactor[1], m.emissiveFactor[2]};
    out.double_sided = m.doubleSided;
    out.alpha_mode = m.alphaMode == "MASK" ? AlphaMode::Mask : m.alphaMode == "BLEND" ? AlphaMode::Blend : AlphaMode::Opaque;
    out.alpha_cutoff = m.alphaCutoff;
    out.metallic = pbr.metallicFactor;
    out.roughness = pbr.roughnessFactor;
    out.base_color_texture = texture_slot(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                                          pbr.baseColorTexture.extensions, where + ": baseColor");
    out.metallic_roughness_texture =
        texture_slot(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                     pbr.metallicRoughnessTexture.extensions, where + ": metallicRoughness");
    out.emissive_texture =
        texture_slot(m.emissiveTexture.index, m.emissiveTexture.texCoord, m.emissiveTexture.extensions, where + ": emissive");
    out.normal_texture =
        texture_slot(m.normalTexture.index, m.normalTexture.texCoord, m.normalTexture.extensions, where + ": normal");
    out.normal_texture.strength = m.normalTexture.scale;
    out.occlusion_texture = texture_slot(m.occlusionTexture.index, m.occlusionTexture.texCoord,
                                         m.occlusionTexture.extensions, where + ": occlusion");
    out.occlusion_texture.strength = m.occlusionTexture.strength;
    auto ext = m.extensions.find("KHR_materials_emissive_strength");
    if (ext != m.extensions.end() && ext->second.Has("emissiveStrength")) {
      const tinygltf::Value& s = ext->second.Get("emissiveStrength");
      if (s.IsNumber()) out.emissive_strength = s.GetNumberAsDouble();
    }
    if (!isfinite(out.base_color) || !isfinite(out.emissive) || !std::isfinite(out.emissive_strength) ||
        !std::isfinite(out.metallic) || !std::isfinite(out.roughness) || !std::isfinite(out.alpha_cutoff) || !std::isfinite(out.normal_texture.strength) ||
        !std::isfinite(out.occlusion_texture.strength))
      fail(where + ": factor is not finite");
    return out;
  }

  const tinygltf::Model& gltf_;
  std::filesystem::path path_;
  std::string file_;
  size_t skipped_primitives_ = 0;
  size_t empty_primitives_ = 0;
  std::vector<EmbeddedImage> images_;
  std::map<int, int> embedded_;  // glTF image -> index in images_
};

}  // namespace

Model load_gltf(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(file + ": is a directory");
  std::string bytes;
  ReadStatus read = read_file(path, bytes);
  if (read == ReadStatus::CannotOpen) throw Error(file + ": cannot open file");
  if (read == ReadStatus::ReadError) throw Error(file + ": read error");
  if (bytes.empty()) throw Error(file + ": empty file");
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) throw Error(file + ": larger than 4 GB");

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_undecoded, nullptr);
  tinygltf::Model gltf;
  std::string err, warn;
  std::string base_dir = path.parent_path().string();
  if (base_dir.empty()) base_dir = ".";
  // Decide by content, not extension: a .glb starts with the magic "glTF".
  bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  bool ok = false;
  try {
    if (binary)
      ok = loader.LoadBinaryFromMemory(&gltf, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                       unsigned(bytes.size()), base_dir);
    else
      ok = loader.LoadASCIIFromString(&gltf, &err, &warn, bytes.data(), unsigned(bytes.size()), base_dir);
  } catch (const std::exception& e) {
    err += e.what();
    ok = false;
  }
  if (!ok) {
    std::string msg = file + ": invalid " + (binary ? "glTF binary" : "glTF") + ": " + trim(err);
    if (!warn.empty()) msg += " (" + trim(warn) + ")";
    throw Error(msg);
  }
  Model model = Reader(gltf, path).read();
  // tinygltf's warnings are non-fatal (e.g. an external image that is missing).
  std::istringstream lines(warn);
  for (std::string line; std::getline(lines, line);)
    if (!trim(line).empty()) model.warnings.push_back(file + ": " + trim(line));
  check_model(model, path);
  return model;
}

}  // namespace kiln::detail
