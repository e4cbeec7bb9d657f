// PLY (Turk 1994, ascii + binary), OFF (Geomview) and STL (3D Systems, ascii + binary) through
// OpenMesh's format readers.
//
// The readers normally feed an OpenMesh halfedge kernel, which refuses non-manifold and
// duplicate faces (they would be silently dropped). kiln gives them a BaseImporter of its own
// that records every vertex and face as written, so inspect() can report those faces instead.
//
// OpenMesh's readers do not reliably report malformed input (a truncated binary PLY reads past
// the end, an OFF with a wrong count reads stale values), so the headers are pre-parsed here and
// the body sizes checked before OpenMesh sees the file; afterwards the counts read must match the
// counts declared. OpenMesh's own diagnostics (omerr/omlog) are silenced during the read.
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/Options.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>

#include "formats.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/weld.h"

namespace kiln::detail {

namespace {

using OpenMesh::EdgeHandle;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;

// Records what a reader delivers; the first problem (a bad face index) is kept as a message and
// the read is then refused, because throwing through OpenMesh's reader code is not safe.
class KilnImporter final : public OpenMesh::IO::BaseImporter {
 public:
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<Vec4> colors;
  std::vector<Vec2> texcoords;
  size_t normals_set = 0, colors_set = 0, texcoords_set = 0;
  std::vector<uint32_t> face_start{0};  // face f has corners [face_start[f], face_start[f + 1])
  std::vector<uint32_t> corners;
  std::vector<Vec4> face_colors;
  size_t face_colors_set = 0;
  std::vector<Vec2> face_texcoords;  // per corner, parallel to `corners`
  size_t face_texcoords_set = 0;
  std::string error;

  size_t faces() const { return face_start.size() - 1; }

  VertexHandle add_vertex(const OpenMesh::Vec3f& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex(const OpenMesh::Vec3d& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex() override { return push({}); }
  void set_point(VertexHandle v, const OpenMesh::Vec3f& p) override {
    if (valid(v)) positions[size_t(v.idx())] = {p[0], p[1], p[2]};
  }

  FaceHandle add_face(const VHandles& vs) override {
    if (vs.size() < 3 && error.empty())
      error = "face " + std::to_string(faces()) + " has " + std::to_string(vs.size()) + " vertices, needs at least 3";
    for (const VertexHandle& v : vs) {
      if (!valid(v)) {
        if (error.empty())
          error = "face " + std::to_string(faces()) + " uses vertex " + std::to_string(v.idx()) + " out of range (" +
                  std::to_string(positions.size()) + " vertices)";
        corners.push_back(0);
      } else {
        corners.push_back(uint32_t(v.idx()));
      }
    }
    face_start.push_back(uint32_t(corners.size()));
    face_colors.push_back(Vec4{1, 1, 1, 1});
    face_texcoords.resize(corners.size());
    return FaceHandle(int(faces() - 1));
  }

  void set_normal(VertexHandle v, const OpenMesh::Vec3f& n) override { set_normal_d(v, {n[0], n[1], n[2]}); }
  void set_normal(VertexHandle v, const OpenMesh::Vec3d& n) override { set_normal_d(v, {n[0], n[1], n[2]}); }
  // 8-bit colors are sRGB-encoded (model.h); float colors in these formats are display values
  // too, so both are decoded. Alpha is linear coverage and kept as is.
  void set_color(VertexHandle v, const OpenMesh::Vec3uc& c) override { set_vcolor(v, decode8(c[0], c[1], c[2], 255)); }
  void set_color(VertexHandle v, const OpenMesh::Vec4uc& c) override { set_vcolor(v, decode8(c[0], c[1], c[2], c[3])); }
  void set_color(VertexHandle v, const OpenMesh::Vec3f& c) override { set_vcolor(v, decodef(c[0], c[1], c[2], 1)); }
  void set_color(VertexHandle v, const OpenMesh::Vec4f& c) override { set_vcolor(v, decodef(c[0], c[1], c[2], c[3])); }
  void set_texcoord(VertexHandle v, const OpenMesh::Vec2f& t) override { set_vtex(v, {t[0], t[1]}); }
  void set_texcoord(VertexHandle v, const OpenMesh::Vec3f& t) override { set_vtex(v, {t[0], t[1]}); }

  void set_color(FaceHandle f, const OpenMesh::Vec3uc& c) override { set_fcolor(f, decode8(c[0], c[1], c[2], 255)); }
  void set_color(FaceHandle f, const OpenMesh::Vec4uc& c) override { set_fcolor(f, decode8(c[0], c[1], c[2], c[3])); }
  void set_color(FaceHandle f, const OpenMesh::Vec3f& c) override { set_fcolor(f, decodef(c[0], c[1], c[2], 1)); }
  void set_color(FaceHandle f, const OpenMesh::Vec4f& c) override { set_fcolor(f, decodef(c[0], c[1], c[2], c[3])); }
  void add_face_texcoords(FaceHandle f, VertexHandle first, const std::vector<OpenMesh::Vec2f>& t) override {
    add_ftex(f, first, t.size(), [&](size_t i) { return Vec2{t[i][0], t[i][1]}; });
  }
  void add_face_texcoords(FaceHandle f, VertexHandle first, const std::vector<OpenMesh::Vec3f>& t) override {
    add_ftex(f, first, t.size(), [&](size_t i) { return Vec2{t[i][0], t[i][1]}; });
  }

  // Halfedge-level and status calls: kiln keeps no halfedges; face normals are recomputed.
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void set_face_texindex(FaceHandle, int) override {}
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

  void reserve(unsigned int nv, unsigned int, unsigned int nf) override {
    // Header counts are untrusted until checked: cap what a lying header can allocate.
    positions.reserve(std::min(nv, 1u << 24));
    face_start.reserve(std::min(nf, 1u << 24) + 1);
  }
  size_t n_vertices() const override { return positions.size(); }
  size_t n_faces() const override { return faces(); }
  size_t n_edges() const override { return 0; }

 private:
  bool valid(VertexHandle v) const { return v.idx() >= 0 && size_t(v.idx()) < positions.size(); }
  bool valid(FaceHandle f) const { return f.idx() >= 0 && size_t(f.idx()) < faces(); }
  VertexHandle push(Vec3 p) {
    positions.push_back(p);
    normals.emplace_back();
    colors.push_back(Vec4{1, 1, 1, 1});
    texcoords.emplace_back();
    return VertexHandle(int(positions.size() - 1));
  }
  static Vec4 decode8(unsigned r, unsigned g, unsigned b, unsigned a) {
    return {srgb_to_linear(r / 255.0), srgb_to_linear(g / 255.0), srgb_to_linear(b / 255.0), a / 255.0};
  }
  static Vec4 decodef(double r, double g, double b, double a) {
    return {srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a};
  }
  void set_normal_d(VertexHandle v, Vec3 n) {
    if (!valid(v)) return;
    normals[size_t(v.idx())] = n;
    ++normals_set;
  }
  void set_vcolor(VertexHandle v, Vec4 c) {
    if (!valid(v)) return;
    colors[size_t(v.idx())] = c;
    ++colors_set;
  }
  void set_vtex(VertexHandle v, Vec2 t) {
    if (!valid(v)) return;
    texcoords[size_t(v.idx())] = t;
    ++texcoords_set;
  }
  void set_fcolor(FaceHandle f, Vec4 c) {
    if (!valid(f)) return;
    face_colors[size_t(f.idx())] = c;
    ++face_colors_set;
  }
  template <class Get>
  void add_ftex(FaceHandle f, VertexHandle first, size_t count, Get get) {
    if (!valid(f)) return;
    uint32_t begin = face_start[size_t(f.idx())], end = face_start[size_t(f.idx()) + 1];
    if (count != end - begin) return;
    // The list starts at corner `first` of the face.
    size_t offset = 0;
    for (uint32_t i = begin; i < end; ++i)
      if (int(corners[i]) == first.idx()) offset = i - begin;
    for (size_t i = 0; i < count; ++i) face_texcoords[begin + (offset + i) % count] = get(i);
    ++face_texcoords_set;
  }
};

struct Declared {
  size_t vertices = 0, faces = 0;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

// Splits off lines; `\r` is stripped.
class Lines {
 public:
  explicit Lines(std::string_view data, size_t offset = 0) : data_(data), pos_(offset) {}
  bool next(std::string_view& line) {
    if (pos_ >= data_.size()) return false;
    size_t eol = data_.find('\n', pos_);
    if (eol == std::string_view::npos) eol = data_.size();
    line = data_.substr(pos_, eol - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = eol + 1;
    return true;
  }
  size_t offset() const { return std::min(pos_, data_.size()); }

 private:
  std::string_view data_;
  size_t pos_;
};

bool blank(std::string_view line) {
  return std::all_of(line.begin(), line.end(), [](unsigned char c) { return std::isspace(c); });
}

std::string_view next_token(std::string_view& s) {
  size_t i = 0;
  while (i < s.size() && std::isspace((unsigned char)s[i])) ++i;
  size_t j = i;
  while (j < s.size() && !std::isspace((unsigned char)s[j])) ++j;
  std::string_view token = s.substr(i, j - i);
  s.remove_prefix(j);
  return token;
}

// The whole token as a number (from_chars: no locale); "nan"/"inf" parse and are left to callers.
bool parse_number(std::string_view t, double& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) v = INFINITY;
  return (ec == std::errc() || ec == std::errc::result_out_of_range) && end == t.data() + t.size();
}

// ---- PLY -------------------------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  bool list = false, count_signed = false;
  int size = 0, count_size = 0;  // bytes of the value type, and of a list's count type
};
struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool is_corner_list(const PlyElement& e, const PlyProperty& p) {
  return e.name == "face" && p.list && (p.name == "vertex_indices" || p.name == "vertex_index");
}

Declared check_ply(const std::string& data, const std::string& file) {
  auto fail = [&](const std::string& m) -> Error { return Error(file + ": " + m); };
  Lines lines(data);
  std::string_view line;
  if (!lines.next(line) || line != "ply") throw fail("not a PLY file (missing 'ply' magic)");
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  size_t number = 1;
  while (lines.next(line)) {
    ++number;
    std::istringstream in{std::string(line)};
    std::string key;
    in >> key;
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "format") {
      // PLY defines version 1.0 only; OpenMesh's header loop never ends on a version it cannot
      // parse (found by fuzzing: "format ascii !.0" hung the reader).
      std::string version;
      in >> format >> version;
      if (version != "1.0" && version != "1") throw fail("line " + std::to_string(number) + ": unsupported PLY version '" + version + "'");
    } else if (key == "element") {
      PlyElement e;
      long long count = -1;
      in >> e.name >> count;
      if (!in || count < 0) throw fail("header line " + std::to_string(number) + ": malformed element");
      e.count = size_t(count);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) throw fail("header line " + std::to_string(number) + ": property before any element");
      std::string type;
      in >> type;
      PlyProperty p;
      if (type == "list") {
        std::string count_type, value_type;
        in >> count_type >> value_type;
        p.list = true;
        p.count_size = ply_type_size(count_type);
        p.count_signed = count_type == "char" || count_type == "short" || count_type == "int" ||
                         count_type.rfind("int", 0) == 0;
        p.size = ply_type_size(value_type);
        if (!p.count_size || !p.size) throw fail("header line " + std::to_string(number) + ": unknown list type");
        in >> p.name;
      } else {
        p.size = ply_type_size(type);
        if (!p.size) throw fail("header line " + std::to_string(number) + ": unknown property type '" + type + "'");
        in >> p.name;
      }
      if (!in) throw fail("header line " + std::to_string(number) + ": property without a name");
      elements.back().properties.push_back(p);
    } else if (key != "comment" && key != "obj_info" && !blank(line)) {
      throw fail("header line " + std::to_string(number) + ": unknown keyword '" + key + "'");
    }
  }
  if (!ended) throw fail("truncated PLY header (no end_header)");
  // The layout OpenMesh's reader understands: scalar x, y, z per vertex, a vertex index list
  // per face. Anything else would be misread, so it is refused here.
  Declared d;
  bool has_vertex = false, has_face = false;
  for (const PlyElement& e : elements) {
    auto has = [&](const char* name, bool list) {
      return std::any_of(e.properties.begin(), e.properties.end(),
                         [&](const PlyProperty& p) { return p.name == name && p.list == list; });
    };
    if (e.name == "vertex") {
      has_vertex = true;
      d.vertices = e.count;
      if (!has("x", false) || !has("y", false) || !has("z", false))
        throw fail("vertex element lacks scalar x, y, z properties");
      if (std::any_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& p) { return p.list; }))
        throw fail("vertex element has a list property (not supported)");
    }
    if (e.name == "face") {
      has_face = true;
      d.faces = e.count;
      if (!has("vertex_indices", true) && !has("vertex_index", true))
        throw fail("face element lacks a vertex_indices list");
    }
  }
  if (!has_vertex || !has_face) throw fail("PLY file needs vertex and face elements");

  const size_t body = lines.offset();
  if (format == "ascii") {
    // Walk each line's tokens as the header lays them out (one element per line), so OpenMesh's
    // line-oriented reader only ever sees a well-formed body.
    double value = 0;
    for (const PlyElement& e : elements) {
      for (size_t i = 0; i < e.count; ++i) {
        std::string_view rest;
        do {
          if (!lines.next(rest))
            throw fail("truncated: header declares " + std::to_string(e.count) + " " + e.name + " elements, the body ends at " +
                       e.name + " " + std::to_string(i));
        } while (blank(rest));
        auto take = [&]() {
          std::string_view t = next_token(rest);
          if (t.empty()) throw fail(e.name + " " + std::to_string(i) + ": fewer values than the header declares");
          if (!parse_number(t, value)) throw fail(e.name + " " + std::to_string(i) + ": malformed number '" + std::string(t) + "'");
          if (!std::isfinite(value)) throw fail(e.name + " " + std::to_string(i) + " has a NaN or infinite value");
          return value;
        };
        for (const PlyProperty& p : e.properties) {
          if (!p.list) {
            take();
            continue;
          }
          double n = take();
          if (n < 0 || n != std::floor(n) || n > 1e6) throw fail(e.name + " " + std::to_string(i) + ": bad list length");
          if (is_corner_list(e, p) && n < 3)
            throw fail("face " + std::to_string(i) + " has " + std::to_string(size_t(n)) + " vertices, needs at least 3");
          for (size_t k = 0; k < size_t(n); ++k) take();
        }
        if (!next_token(rest).empty()) throw fail(e.name + " " + std::to_string(i) + ": more values than the header declares");
      }
    }
    return d;
  }
  const bool big = format == "binary_big_endian";
  if (!big && format != "binary_little_endian") throw fail("unknown PLY format '" + format + "'");
  // Walk the binary body: fixed-size elements in one step, lists item by item (each item has at
  // least its count byte, so the walk is bounded by the file size).
  size_t pos = body;
  const size_t size = data.size();
  auto truncated = [&](const PlyElement& e, size_t i) {
    return fail("truncated binary PLY: " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) +
                " runs past the end of the file");
  };
  for (const PlyElement& e : elements) {
    bool fixed = std::none_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& p) { return p.list; });
    if (fixed) {
      size_t item = 0;
      for (const PlyProperty& p : e.properties) item += size_t(p.size);
      if (item && e.count > (size - pos) / item) throw truncated(e, (size - pos) / item);
      pos += item * e.count;
      continue;
    }
    for (size_t i = 0; i < e.count; ++i) {
      for (const PlyProperty& p : e.properties) {
        if (!p.list) {
          if (size - pos < size_t(p.size)) throw truncated(e, i);
          pos += size_t(p.size);
          continue;
        }
        if (size - pos < size_t(p.count_size)) throw truncated(e, i);
        uint64_t n = 0;
        for (int b = 0; b < p.count_size; ++b) {
          uint64_t byte = uint8_t(data[pos + size_t(big ? b : p.count_size - 1 - b)]);
          n = n << 8 | byte;
        }
        // A negative count in a signed type is garbage, not a huge list.
        if (p.count_signed && n >> (8 * p.count_size - 1))
          throw fail(e.name + " " + std::to_string(i) + ": negative list length");
        if (is_corner_list(e, p) && n < 3)
          throw fail("face " + std::to_string(i) + " has " + std::to_string(n) + " vertices, needs at least 3");
        pos += size_t(p.count_size);
        if ((size - pos) / size_t(p.size) < n) throw truncated(e, i);
        pos += size_t(p.size) * size_t(n);
      }
    }
  }
  return d;
}

// ---- OFF -------------------------------------------------------------------------------------

// Validates an ascii OFF line by line and returns the same data without comments and blank
// lines in `clean` (OpenMesh's OFF reader misreads '#' comments and loops on garbage counts).
std::optional<Declared> check_off(const std::string& data, const std::string& file, std::string& clean) {
  auto fail = [&](const std::string& m) -> Error { return Error(file + ": " + m); };
  Lines lines(data);
  std::string_view line;
  size_t number = 0, data_line = 0;
  auto next_data_line = [&](std::string_view& out) {
    while (lines.next(out)) {
      ++number;
      if (size_t hash = out.find('#'); hash != std::string_view::npos) out = out.substr(0, hash);
      if (!blank(out)) {
        data_line = number;
        return true;
      }
    }
    return false;
  };
  if (!next_data_line(line)) throw fail("not an OFF file (no header)");
  std::string_view head = line;
  std::string magic(next_token(head));
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
    throw fail("not an OFF file (header '" + magic + "')");
  std::string_view counts = head;
  std::string_view first = next_token(counts);
  if (first == "BINARY") return std::nullopt;  // binary OFF: only the counts read are checked
  // The counts usually have a line of their own but may follow the keyword.
  if (first.empty() && !next_data_line(line)) throw fail("truncated OFF header");
  counts = first.empty() ? line : head;
  double nv = -1, nf = -1, ne = 0;
  if (!parse_number(next_token(counts), nv) || !parse_number(next_token(counts), nf) || nv < 0 || nf < 0 ||
      nv != std::floor(nv) || nf != std::floor(nf) || nv > 4e9 || nf > 4e9)
    throw fail("line " + std::to_string(data_line) + ": malformed OFF header, expected vertex and face counts");
  parse_number(next_token(counts), ne);
  const size_t vertices = size_t(nv), faces = size_t(nf);
  clean = magic + "\n" + std::to_string(vertices) + " " + std::to_string(faces) + " 0\n";

  size_t have = 0;
  while (next_data_line(line)) {
    const size_t index = have++;
    if (index >= vertices + faces) continue;  // counted for the message below
    std::string_view rest = line;
    double value = 0;
    if (index < vertices) {
      int count = 0;
      for (std::string_view t = next_token(rest); !t.empty(); t = next_token(rest), ++count) {
        if (!parse_number(t, value)) throw fail("line " + std::to_string(data_line) + ": malformed number '" + std::string(t) + "'");
        if (!std::isfinite(value))
          throw fail("line " + std::to_string(data_line) + ": vertex " + std::to_string(index) + " has a NaN or infinite value");
      }
      if (count < 3) throw fail("line " + std::to_string(data_line) + ": vertex " + std::to_string(index) + " has fewer than 3 coordinates");
    } else {
      const size_t face = index - vertices;
      double n = 0;
      if (!parse_number(next_token(rest), n) || n != std::floor(n) || n < 3 || n > 1e6)
        throw fail("line " + std::to_string(data_line) + ": face " + std::to_string(face) + " needs a corner count of at least 3");
      for (size_t k = 0; k < size_t(n); ++k) {
        std::string_view t = next_token(rest);
        if (t.empty()) throw fail("line " + std::to_string(data_line) + ": face " + std::to_string(face) + " has fewer than " + std::to_string(size_t(n)) + " indices");
        if (!parse_number(t, value) || value != std::floor(value))
          throw fail("line " + std::to_string(data_line) + ": malformed index '" + std::string(t) + "'");
        if (value < 0 || value >= double(vertices))
          throw fail("line " + std::to_string(data_line) + ": face " + std::to_string(face) + " uses vertex " + std::string(t) +
                     " out of range (" + std::to_string(vertices) + " vertices)");
      }
      for (std::string_view t = next_token(rest); !t.empty(); t = next_token(rest))  // optional face color
        if (!parse_number(t, value) || !std::isfinite(value))
          throw fail("line " + std::to_string(data_line) + ": malformed number '" + std::string(t) + "'");
    }
    clean.append(line);
    clean.push_back('\n');
  }
  const size_t needed = vertices + faces;
  if (have != needed)
    throw fail("header declares " + std::to_string(vertices) + " vertices and " + std::to_string(faces) + " faces (" +
               std::to_string(needed) + " lines) but the file has " + std::to_string(have) + " data lines");
  return Declared{vertices, faces};
}

// ---- STL -------------------------------------------------------------------------------------

// Binary when the size matches the triangle count at byte 80 (ascii files may start with "solid"
// too, and binary ones sometimes do); returns the declared triangles for either kind.
Declared check_stl(const std::string& data, const std::string& file, bool& binary) {
  auto fail = [&](const std::string& m) -> Error { return Error(file + ": " + m); };
  if (data.size() >= 84) {
    uint32_t n = 0;
    for (int b = 3; b >= 0; --b) n = n << 8 | uint8_t(data[80 + size_t(b)]);
    if (data.size() == 84 + 50 * uint64_t(n)) {
      binary = true;
      return {0, n};
    }
  }
  size_t start = data.find_first_not_of(" \t\r\n");
  if (start == std::string::npos || data.compare(start, 5, "solid") != 0) {
    if (data.size() < 84) throw fail("truncated binary STL (" + std::to_string(data.size()) + " bytes, header needs 84)");
    uint32_t n = 0;
    for (int b = 3; b >= 0; --b) n = n << 8 | uint8_t(data[80 + size_t(b)]);
    throw fail("truncated binary STL: header declares " + std::to_string(n) + " triangles (" +
               std::to_string(84 + 50 * uint64_t(n)) + " bytes) but the file has " + std::to_string(data.size()) +
               " bytes");
  }
  binary = false;
  // Count facets and vertices; a cut-off file has fewer vertices than 3 per facet.
  size_t facets = 0, vertices = 0, endfacets = 0;
  std::istringstream in(data);
  std::string token;
  while (in >> token) {
    token = lower(token);
    if (token == "facet") ++facets;
    else if (token == "vertex") ++vertices;
    else if (token == "endfacet") ++endfacets;
  }
  if (vertices != 3 * facets || endfacets != facets)
    throw fail("malformed or truncated ascii STL: " + std::to_string(facets) + " facets, " + std::to_string(endfacets) +
               " closed, with " + std::to_string(vertices) + " vertices");
  return {0, facets};
}

// ---- Model -----------------------------------------------------------------------------------

// Exactly equal positions become one vertex (STL stores every triangle's corners separately),
// by kiln/mesh/weld.h: each welded vertex keeps the first of its copies.
void weld(KilnImporter& im) {
  const std::vector<uint32_t> remap = weld_positions(im.positions);
  std::vector<Vec3> welded;
  for (size_t i = 0; i < im.positions.size(); ++i)
    if (remap[i] == welded.size()) welded.push_back(im.positions[i]);  // numbered by first appearance
  for (uint32_t& c : im.corners) c = remap[c];
  im.positions = std::move(welded);
  im.normals.assign(im.positions.size(), Vec3{});
  im.colors.assign(im.positions.size(), Vec4{1, 1, 1, 1});
  im.texcoords.assign(im.positions.size(), Vec2{});
  im.normals_set = im.colors_set = im.texcoords_set = 0;
}

Object build_object(const KilnImporter& im, const std::filesystem::path& path) {
  Object o;
  o.name = path.stem().string();
  o.positions = im.positions;
  o.source_faces = im.faces();
  std::vector<uint32_t> face_of;       // per triangle
  std::vector<uint32_t> corner_of;     // per triangle corner: index into im.corners
  std::vector<Vec3> polygon;
  std::vector<std::array<uint32_t, 3>> tris;
  for (size_t f = 0; f < im.faces(); ++f) {
    const uint32_t begin = im.face_start[f], end = im.face_start[f + 1];
    tris.clear();
    if (end - begin == 3) {
      tris.push_back({0, 1, 2});
    } else {
      polygon.clear();
      for (uint32_t i = begin; i < end; ++i) polygon.push_back(im.positions[im.corners[i]]);
      triangulate_polygon(polygon, tris);
    }
    for (const auto& t : tris) {
      o.triangles.push_back({im.corners[begin + t[0]], im.corners[begin + t[1]], im.corners[begin + t[2]]});
      face_of.push_back(uint32_t(f));
      for (uint32_t c : t) corner_of.push_back(begin + c);
    }
  }
  const size_t nv = im.positions.size();
  auto per_position = [&](auto& attribute, const auto& values) {
    attribute.values = values;
    attribute.index.reserve(3 * o.triangles.size());
    for (const auto& t : o.triangles) attribute.index.insert(attribute.index.end(), t.begin(), t.end());
  };
  if (im.normals_set >= nv && nv > 0) {
    per_position(o.normals, im.normals);
    for (Vec3& n : o.normals.values) {
      n = normalize(n);
      if (n == Vec3{}) n = {0, 0, 1};
    }
  }
  if (im.colors_set >= nv && nv > 0) {
    per_position(o.colors, im.colors);
  } else if (im.face_colors_set >= im.faces() && im.faces() > 0) {
    o.colors.values = im.face_colors;
    for (uint32_t f : face_of) o.colors.index.insert(o.colors.index.end(), {f, f, f});
  }
  if (im.texcoords_set >= nv && nv > 0) {
    o.uvs.emplace_back();
    per_position(o.uvs[0], im.texcoords);
  } else if (im.face_texcoords_set >= im.faces() && im.faces() > 0) {
    o.uvs.emplace_back();
    o.uvs[0].values = im.face_texcoords;
    o.uvs[0].index = corner_of;
  }
  return o;
}

// OpenMesh's readers keep state in singletons and print through global streams: one at a time.
std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

Model load_openmesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string ext = lower(path.extension().string());
  const std::string data = read_file(path);

  std::optional<Declared> declared;
  bool stl_binary = false;
  std::string clean_off;  // ascii OFF without comments, fed to OpenMesh instead of the file
  if (ext == ".ply") declared = check_ply(data, file);
  else if (ext == ".off") declared = check_off(data, file, clean_off);
  else if (ext == ".stl") declared = check_stl(data, file, stl_binary);
  else throw Error(file + ": not a PLY, OFF or STL file");

  KilnImporter importer;
  bool ok = false;
  {
    std::lock_guard lock(openmesh_mutex());
    OpenMesh::IO::Options options = OpenMesh::IO::Options::VertexNormal | OpenMesh::IO::Options::VertexColor |
                                    OpenMesh::IO::Options::VertexTexCoord | OpenMesh::IO::Options::FaceColor |
                                    OpenMesh::IO::Options::FaceTexCoord;
    if (stl_binary) options += OpenMesh::IO::Options::Binary;
    const bool err_on = omerr().is_enabled(), log_on = omlog().is_enabled(), out_on = omout().is_enabled();
    omerr().disable();
    omlog().disable();
    omout().disable();
    // The stream overload takes the format explicitly, so an upper-case extension works.
    if (!clean_off.empty()) {
      // OpenMesh detects OFF's attribute flags (COFF, NOFF, STOFF) only when reading by file
      // name, so the cleaned text goes through a temporary file.
      static std::atomic<unsigned> counter{0};
      const std::filesystem::path tmp = std::filesystem::temp_directory_path() /
                                        ("kiln-off-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ".off");
      {
        std::ofstream out(tmp, std::ios::binary);
        out << clean_off;
        if (!out) throw Error(file + ": cannot stage the file for reading in " + tmp.parent_path().string());
      }
      ok = OpenMesh::IO::IOManager().read(tmp.string(), importer, options);
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
    } else {
      std::ifstream in(path, std::ios::binary);
      ok = in && OpenMesh::IO::IOManager().read(in, ext.substr(1), importer, options);
    }
    if (err_on) omerr().enable();
    if (log_on) omlog().enable();
    if (out_on) omout().enable();
  }
  if (!importer.error.empty()) throw Error(file + ": " + importer.error);
  if (!ok) throw Error(file + ": cannot parse as " + lower(ext.substr(1)) + " (malformed file)");
  if (declared) {
    if (declared->vertices && importer.positions.size() != declared->vertices)
      throw Error(file + ": read " + std::to_string(importer.positions.size()) + " vertices, header declares " +
                  std::to_string(declared->vertices));
    if (importer.faces() != declared->faces)
      throw Error(file + ": read " + std::to_string(importer.faces()) + " faces, header declares " +
                  std::to_string(declared->faces));
  }
  if (importer.faces() == 0) throw Error(file + ": no faces");
  if (ext == ".stl") weld(importer);

  Model model;
  model.source = path;
  model.objects.push_back(build_object(importer, path));
  return model;
}

}  // namespace kiln::detail
