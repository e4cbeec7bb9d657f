// Wavefront OBJ reader (format: Wavefront "Advanced Visualizer" manual, appendix B1, and the MTL
// appendix B2).
//
// kiln parses OBJ itself instead of using OpenMesh's reader: OpenMesh builds one halfedge mesh,
// so it drops `o`/`g` groups, ignores `usemtl` without a readable .mtl, keeps only one vt/vn per
// position (losing UV seams) and rejects non-manifold faces. Here every corner keeps its own
// position/vt/vn indices, so seams and hard edges survive exactly.
//
// One ordered pass over the file held in memory; numbers go through std::from_chars (no
// iostreams, no locale), so a 2.4 MB scan loads in a few tens of milliseconds. In a large file
// the plain vertex and triangle lines (most of a scan) are parsed on every core first, chunk by
// chunk (PlainLines); the ordered pass then takes their values, resolving the face indices
// against what has been declared so far, and parses every other line itself, so the model and
// every error message are the ones the ordered pass alone gives.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <string>
#include <string_view>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "formats.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/memory.h"

namespace kiln::detail {

namespace {

constexpr uint32_t kNone = UINT32_MAX;

struct Corner {
  uint32_t p = kNone, t = kNone, n = kNone;
};

// An object while parsing: corners index the file-global v/vt/vn arrays.
struct ObjectBuild {
  std::string name;
  std::vector<Corner> corners;     // 3 per triangle
  std::vector<int32_t> materials;  // per triangle
  size_t faces = 0;
  bool any_material = false;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// The line without its trailing carriage return, spaces and tabs: what a continuation
// backslash must end.
std::string_view without_line_end(std::string_view line) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  return line;
}

// Next whitespace-separated token of s (consumed), or empty at the end.
std::string_view next_token(std::string_view& s) {
  size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  size_t j = i;
  while (j < s.size() && !is_space(s[j])) ++j;
  std::string_view token = s.substr(i, j - i);
  s.remove_prefix(j);
  return token;
}

bool parse_double(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);  // from_chars rejects '+'
  if (token.empty()) return false;
  auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  if (ec == std::errc::result_out_of_range) {
    out = INFINITY;  // reported as an infinite value by the caller
    return end == token.data() + token.size();
  }
  return ec == std::errc() && end == token.data() + token.size();
}

// MTL library: the fields kiln's Material carries. Kd is taken as linear (it is what Blender
// writes from its linear base color and what glTF's baseColorFactor expects).
// An OBJ material before its MTL lines: dielectric, as Phong materials are (Material's defaults
// are glTF's, which say metal); MTL's PBR extension (Pm, Pr) may say otherwise.
Material obj_material(const std::string& name) {
  Material m;
  m.name = name;
  m.metallic = 0;
  return m;
}

void read_mtl(const std::filesystem::path& mtl_path, std::unordered_map<std::string, Material>& library) {
  std::string data = read_file(mtl_path);
  std::string_view rest(data);
  Material* current = nullptr;
  auto texture_name = [](std::string_view args) {
    // Options (-s 1 1 1, -bm 0.5, ...) precede the file name; the name is the last token
    // unless there are no options, in which case it may contain spaces.
    args = trim(args);
    if (!args.empty() && args.front() == '-') {
      size_t last = args.find_last_of(" \t");
      return std::string(last == std::string_view::npos ? args : args.substr(last + 1));
    }
    return std::string(args);
  };
  while (!rest.empty()) {
    size_t eol = rest.find('\n');
    std::string_view line = rest.substr(0, eol);
    rest.remove_prefix(eol == std::string_view::npos ? rest.size() : eol + 1);
    if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    std::string_view args = line;
    std::string_view key = next_token(args);
    if (key == "newmtl") {
      std::string name(trim(args));
      current = &library[name];
      *current = obj_material(name);
      continue;
    }
    if (!current) continue;
    auto read3 = [&](Vec3& v) {
      std::string_view a = args;
      double x = 0, y = 0, z = 0;
      if (!parse_double(next_token(a), x)) return false;
      // "Kd 0.5" is a grey (one value stands for all three).
      std::string_view ty = next_token(a), tz = next_token(a);
      if (ty.empty()) y = z = x;
      else if (!parse_double(ty, y) || !parse_double(tz, z)) return false;
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return false;
      v = {x, y, z};
      return true;
    };
    Vec3 c;
    double d = 0;
    if (key == "Kd" && read3(c)) {
      current->base_color = {c.x, c.y, c.z, current->base_color.w};
    } else if (key == "Ke" && read3(c)) {
      current->emissive = c;
    } else if (key == "d" && parse_double(next_token(args), d) && std::isfinite(d)) {
      current->base_color.w = std::clamp(d, 0.0, 1.0);
    } else if (key == "Pr" && parse_double(next_token(args), d) && std::isfinite(d)) {
      current->roughness = std::clamp(d, 0.0, 1.0);  // the PBR extension of MTL (Blender, exporters)
    } else if (key == "Pm" && parse_double(next_token(args), d) && std::isfinite(d)) {
      current->metallic = std::clamp(d, 0.0, 1.0);
    } else if (key == "map_Kd") {
      current->base_color_texture.uri = texture_name(args);
    } else if (key == "map_Ke") {
      current->emissive_texture.uri = texture_name(args);
    } else if (key == "norm" || key == "map_Bump" || key == "map_bump" || key == "bump") {
      current->normal_texture.uri = texture_name(args);
    }
  }
}

// A chunk of whole lines, parsed ahead of the ordered pass: each line's kind and, in order, the
// values of its plain lines. Plain: `v x y z` (three finite numbers) and `f a b c` whose three
// corners have the same form (p, p/t, p//n or p/t/n) with positive indices, nothing else on the
// line (no comment, no continuation). Anything else is left to the ordered pass.
struct PlainLines {
  enum Kind : uint8_t { kOther, kVertex, kFace, kFaceT, kFaceN, kFaceTN };
  std::vector<uint8_t> kinds;      // per line
  std::vector<Vec3> vertices;      // per kVertex line
  std::vector<uint32_t> indices;   // per face line: 3 p, then 3 t, then 3 n as its kind has them, 0-based
};

bool plain_index(std::string_view digits, uint32_t& out) {
  if (digits.empty() || digits.size() > 10 || digits.front() < '1' || digits.front() > '9') return false;
  uint64_t v = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + uint64_t(c - '0');
  }
  if (v > UINT32_MAX) return false;
  out = uint32_t(v - 1);
  return true;
}

// One corner token as p, p/t, p//n or p/t/n; `kind` its form (kFace..kFaceTN).
bool plain_corner(std::string_view token, uint8_t& kind, uint32_t* pi) {
  const size_t s1 = token.find('/');
  if (s1 == std::string_view::npos) return kind = PlainLines::kFace, plain_index(token, pi[0]);
  const std::string_view rest = token.substr(s1 + 1);
  const size_t s2 = rest.find('/');
  if (!plain_index(token.substr(0, s1), pi[0])) return false;
  if (s2 == std::string_view::npos) return kind = PlainLines::kFaceT, plain_index(rest, pi[1]);
  const std::string_view t = rest.substr(0, s2);
  kind = t.empty() ? PlainLines::kFaceN : PlainLines::kFaceTN;
  return (t.empty() || plain_index(t, pi[1])) && plain_index(rest.substr(s2 + 1), pi[2]);
}

uint8_t plain_line(std::string_view line, PlainLines& out) {
  if (line.size() < 2 || (line[0] != 'v' && line[0] != 'f') || !is_space(line[1])) return PlainLines::kOther;
  if (line.find('#') != std::string_view::npos) return PlainLines::kOther;
  if (const std::string_view stripped = without_line_end(line); !stripped.empty() && stripped.back() == '\\')
    return PlainLines::kOther;  // continued
  std::string_view args = line.substr(1);
  std::string_view tokens[3];
  for (std::string_view& t : tokens)
    if ((t = next_token(args)).empty()) return PlainLines::kOther;
  if (!next_token(args).empty()) return PlainLines::kOther;
  if (line[0] == 'v') {
    double x[3];
    for (int i = 0; i < 3; ++i)
      if (!parse_double(tokens[i], x[i]) || !std::isfinite(x[i])) return PlainLines::kOther;
    out.vertices.push_back({x[0], x[1], x[2]});
    return PlainLines::kVertex;
  }
  uint8_t kinds[3];
  uint32_t c[3][3];
  for (int i = 0; i < 3; ++i)
    if (!plain_corner(tokens[i], kinds[i], c[i])) return PlainLines::kOther;
  if (kinds[1] != kinds[0] || kinds[2] != kinds[0]) return PlainLines::kOther;
  for (int i = 0; i < 3; ++i) out.indices.push_back(c[i][0]);
  if (kinds[0] == PlainLines::kFaceT || kinds[0] == PlainLines::kFaceTN)
    for (int i = 0; i < 3; ++i) out.indices.push_back(c[i][1]);
  if (kinds[0] == PlainLines::kFaceN || kinds[0] == PlainLines::kFaceTN)
    for (int i = 0; i < 3; ++i) out.indices.push_back(c[i][2]);
  return kinds[0];
}

// The file's lines (as the ordered pass splits them) in chunks of about `chunk` bytes, each
// parsed on whichever core is free.
std::vector<PlainLines> parse_plain_lines(std::string_view data, size_t chunk) {
  std::vector<size_t> starts{0};
  while (starts.back() < data.size()) {
    size_t end = std::min(data.size(), starts.back() + std::max<size_t>(chunk, 1));
    if (end < data.size()) {
      const size_t eol = data.find('\n', end - 1);
      end = eol == std::string_view::npos ? data.size() : eol + 1;
    }
    starts.push_back(end);
  }
  std::vector<PlainLines> chunks(starts.size() - 1);
  tbb::parallel_for(size_t(0), chunks.size(), [&](size_t k) {
    std::string_view rest = data.substr(starts[k], starts[k + 1] - starts[k]);
    PlainLines& out = chunks[k];
    while (!rest.empty()) {
      const size_t eol = rest.find('\n');
      out.kinds.push_back(plain_line(rest.substr(0, eol), out));
      rest.remove_prefix(eol == std::string_view::npos ? rest.size() : eol + 1);
    }
  });
  return chunks;
}

class ObjParser {
 public:
  ObjParser(const std::filesystem::path& path, const ObjReadOptions& options)
      : path_(path), file_(path.string()), options_(options) {}

  Model parse();

 private:
  [[noreturn]] void fail(const std::string& message) const {
    std::string hint = at_last_line_ && !ends_with_newline_ ? " (file truncated?)" : "";
    throw Error(file_ + ": line " + std::to_string(line_number_) + ": " + message + hint);
  }
  void parse_line(std::string_view line);
  // The next line's values from the chunks parsed ahead, if it was plain; `use` false: the line
  // is part of a continued line, whose parse_line takes its text instead.
  bool take_plain(bool use);
  bool add_plain_face(uint8_t kind, const uint32_t* indices);
  void parse_vertex(std::string_view args);
  void parse_texcoord(std::string_view args);
  void parse_normal(std::string_view args);
  void parse_face(std::string_view args);
  Corner parse_corner(std::string_view token) const;
  uint32_t resolve(std::string_view digits, size_t count, const char* what, const char* plural,
                   std::string_view token) const;
  void begin_object(std::string name);
  void use_material(const std::string& name);
  void read_library(std::string_view args);
  Model build();

  std::filesystem::path path_;
  std::string file_;
  ObjReadOptions options_;
  std::vector<PlainLines> plain_;  // empty: every line goes through parse_line
  size_t chunk_ = 0, line_in_chunk_ = 0, vertex_in_chunk_ = 0, index_in_chunk_ = 0;
  size_t line_number_ = 0;
  bool at_last_line_ = false;
  bool ends_with_newline_ = true;

  std::vector<Vec3> positions_;
  std::vector<Vec4> colors_;  // per position once any `v` carries a color
  std::vector<uint32_t> declared_in_;  // object current when each position was declared
  std::vector<Vec2> texcoords_;
  std::vector<Vec3> normals_;
  std::vector<ObjectBuild> objects_;
  size_t current_ = 0;
  int32_t material_ = kNoMaterial;
  std::vector<Material> materials_;
  std::unordered_map<std::string, int32_t> material_index_;
  std::unordered_map<std::string, Material> library_;
  std::vector<std::string> warnings_;
  // Scratch for n-gons.
  std::vector<Corner> face_;
  std::vector<Vec3> polygon_;
  std::vector<std::array<uint32_t, 3>> fan_;
};

// Lines that start with `v `, `vt`, `vn` and `f ` (a lower bound where lines are continued or
// keys indented), for reserving the parser's arrays: grown by doubling, a 2.4 MB file's arrays
// were reallocated into fresh memory over and over, and page faults were a quarter of its
// loading time.
struct LineCounts {
  size_t v = 0, vt = 0, vn = 0, f = 0;
};
LineCounts count_lines(std::string_view data) {
  LineCounts c;
  for (size_t at = 0; at + 1 < data.size();) {
    const char a = data[at], b = data[at + 1];
    if (a == 'v') c.v += b == ' ' || b == '\t', c.vt += b == 't', c.vn += b == 'n';
    else if (a == 'f') c.f += b == ' ' || b == '\t';
    const size_t eol = data.find('\n', at);
    if (eol == std::string_view::npos) break;
    at = eol + 1;
  }
  return c;
}

Model ObjParser::parse() {
  std::string data = read_file(path_);
  ends_with_newline_ = data.empty() || data.back() == '\n';
  objects_.push_back({path_.stem().string(), {}, {}, 0, false});
  const LineCounts lines = count_lines(data);
  reserve_touched(positions_, lines.v);
  reserve_touched(declared_in_, lines.v);
  reserve_touched(texcoords_, lines.vt);
  reserve_touched(normals_, lines.vn);
  reserve_touched(objects_.back().corners, 3 * lines.f);  // triangles; polygons grow it
  reserve_touched(objects_.back().materials, lines.f);

  if (data.size() >= options_.parallel_from) plain_ = parse_plain_lines(data, options_.chunk);

  std::string_view rest(data);
  std::string joined;  // a logical line continued with '\' over several physical lines
  size_t physical = 0;
  while (!rest.empty()) {
    size_t eol = rest.find('\n');
    std::string_view line = rest.substr(0, eol);
    rest.remove_prefix(eol == std::string_view::npos ? rest.size() : eol + 1);
    ++physical;
    if (joined.empty()) line_number_ = physical;
    std::string_view stripped = without_line_end(line);
    if (!stripped.empty() && stripped.back() == '\\' && !rest.empty()) {
      take_plain(false);
      stripped.remove_suffix(1);
      joined.append(stripped);
      joined.push_back(' ');
      continue;
    }
    at_last_line_ = rest.empty();
    if (!joined.empty()) {
      take_plain(false);
      joined.append(line);
      parse_line(joined);
      joined.clear();
    } else if (!take_plain(true)) {
      parse_line(line);
    }
  }
  std::vector<PlainLines>().swap(plain_);  // about the size of the parsed arrays: not kept for build()
  return build();
}

bool ObjParser::take_plain(bool use) {
  if (plain_.empty()) return false;
  while (chunk_ < plain_.size() && line_in_chunk_ == plain_[chunk_].kinds.size())
    ++chunk_, line_in_chunk_ = vertex_in_chunk_ = index_in_chunk_ = 0;
  if (chunk_ == plain_.size()) return false;  // both passes split the same lines: not reached
  const PlainLines& c = plain_[chunk_];
  const uint8_t kind = c.kinds[line_in_chunk_++];
  if (kind == PlainLines::kOther) return false;
  if (kind == PlainLines::kVertex) {
    const Vec3& v = c.vertices[vertex_in_chunk_++];
    if (!use) return false;
    positions_.push_back(v);
    declared_in_.push_back(uint32_t(current_));
    if (!colors_.empty()) colors_.push_back({1, 1, 1, 1});
    return true;
  }
  const uint32_t* indices = c.indices.data() + index_in_chunk_;
  index_in_chunk_ += kind == PlainLines::kFace ? 3 : kind == PlainLines::kFaceTN ? 9 : 6;
  return use && add_plain_face(kind, indices);
}

// A plain triangle whose indices are all in range, as parse_face adds it; false (nothing added)
// for one out of range, which parse_line then reports.
bool ObjParser::add_plain_face(uint8_t kind, const uint32_t* indices) {
  const bool has_t = kind == PlainLines::kFaceT || kind == PlainLines::kFaceTN;
  const bool has_n = kind == PlainLines::kFaceN || kind == PlainLines::kFaceTN;
  const uint32_t* t = indices + 3;
  const uint32_t* n = indices + (has_t ? 6 : 3);
  Corner corners[3];
  for (int i = 0; i < 3; ++i) {
    if (indices[i] >= positions_.size() || (has_t && t[i] >= texcoords_.size()) || (has_n && n[i] >= normals_.size()))
      return false;
    corners[i] = {indices[i], has_t ? t[i] : kNone, has_n ? n[i] : kNone};
  }
  ObjectBuild& object = objects_[current_];
  ++object.faces;
  if (material_ != kNoMaterial) object.any_material = true;
  object.corners.insert(object.corners.end(), corners, corners + 3);
  object.materials.push_back(material_);
  return true;
}

void ObjParser::parse_line(std::string_view line) {
  if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
  std::string_view args = line;
  std::string_view key = next_token(args);
  if (key.empty()) return;
  if (key == "v") parse_vertex(args);
  else if (key == "vt") parse_texcoord(args);
  else if (key == "vn") parse_normal(args);
  else if (key == "f" || key == "fo") parse_face(args);
  else if (key == "o" || key == "g") begin_object(std::string(trim(args)));
  else if (key == "usemtl") use_material(std::string(trim(args)));
  else if (key == "mtllib") read_library(args);
  // Everything else (s, l, p, vp, curves, cstype, ...) carries nothing kiln bakes.
}

void ObjParser::parse_vertex(std::string_view args) {
  double values[7];
  int count = 0;
  for (std::string_view token = next_token(args); !token.empty(); token = next_token(args)) {
    if (count == 7) fail("vertex has more than 7 values");
    if (!parse_double(token, values[count])) fail("malformed number '" + std::string(token) + "' in vertex");
    ++count;
  }
  if (count < 3) fail("vertex has " + std::to_string(count) + " coordinates, expected 3");
  for (int i = 0; i < count; ++i) {
    if (std::isnan(values[i])) fail("vertex " + std::to_string(positions_.size() + 1) + " has a NaN value");
    if (std::isinf(values[i])) fail("vertex " + std::to_string(positions_.size() + 1) + " has an infinite value");
  }
  positions_.push_back({values[0], values[1], values[2]});
  declared_in_.push_back(uint32_t(current_));
  // 4 values: x y z w (rational weight, ignored); 6 or 7: x y z r g b [a], a common extension.
  if (count >= 6) {
    if (colors_.empty()) colors_.assign(positions_.size() - 1, Vec4{1, 1, 1, 1});
    colors_.push_back({srgb_to_linear(values[3]), srgb_to_linear(values[4]), srgb_to_linear(values[5]),
                       count == 7 ? values[6] : 1.0});
  } else if (!colors_.empty()) {
    colors_.push_back({1, 1, 1, 1});
  }
}

void ObjParser::parse_texcoord(std::string_view args) {
  double values[3] = {0, 0, 0};
  int count = 0;
  for (std::string_view token = next_token(args); !token.empty(); token = next_token(args)) {
    if (count == 3) fail("texture coordinate has more than 3 values");
    if (!parse_double(token, values[count])) fail("malformed number '" + std::string(token) + "' in texture coordinate");
    ++count;
  }
  if (count < 1) fail("texture coordinate has no values");
  for (int i = 0; i < count; ++i)
    if (!std::isfinite(values[i]))
      fail("texture coordinate " + std::to_string(texcoords_.size() + 1) + " has a NaN or infinite value");
  texcoords_.push_back({values[0], values[1]});
}

void ObjParser::parse_normal(std::string_view args) {
  double values[3];
  int count = 0;
  for (std::string_view token = next_token(args); !token.empty(); token = next_token(args)) {
    if (count == 3) fail("normal has more than 3 values");
    if (!parse_double(token, values[count])) fail("malformed number '" + std::string(token) + "' in normal");
    ++count;
  }
  if (count != 3) fail("normal has " + std::to_string(count) + " values, expected 3");
  Vec3 n{values[0], values[1], values[2]};
  if (!isfinite(n)) fail("normal " + std::to_string(normals_.size() + 1) + " has a NaN or infinite value");
  // Files round normals to a few digits; renormalize those, but leave unit vectors bit-exact so
  // save_obj/load_mesh round trips.
  double l2 = dot(n, n);
  if (std::fabs(l2 - 1.0) > 1e-12) n = normalize(n);
  normals_.push_back(n);
}

uint32_t ObjParser::resolve(std::string_view digits, size_t count, const char* what, const char* plural,
                            std::string_view token) const {
  long long index = 0;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
  auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
    fail("malformed face vertex '" + std::string(token) + "'");
  if (index == 0) fail(std::string("face ") + what + " index 0 (OBJ indices start at 1)");
  // Negative indices count back from the last element defined so far.
  long long resolved = index > 0 ? index - 1 : (long long)count + index;
  if (resolved < 0 || resolved >= (long long)count)
    fail(std::string("face ") + what + " index " + std::to_string(index) + " out of range (" + std::to_string(count) +
         " " + plural + ")");
  return uint32_t(resolved);
}

// "p", "p/t", "p//n" or "p/t/n".
Corner ObjParser::parse_corner(std::string_view token) const {
  Corner c;
  size_t s1 = token.find('/');
  c.p = resolve(token.substr(0, s1), positions_.size(), "vertex", "vertices", token);
  if (s1 == std::string_view::npos) return c;
  std::string_view rest = token.substr(s1 + 1);
  size_t s2 = rest.find('/');
  std::string_view t = rest.substr(0, s2);
  if (s2 == std::string_view::npos) {
    c.t = resolve(t, texcoords_.size(), "texture coordinate", "texture coordinates", token);
    return c;
  }
  if (!t.empty()) c.t = resolve(t, texcoords_.size(), "texture coordinate", "texture coordinates", token);
  std::string_view n = rest.substr(s2 + 1);
  if (n.find('/') != std::string_view::npos) fail("malformed face vertex '" + std::string(token) + "'");
  c.n = resolve(n, normals_.size(), "normal", "normals", token);
  return c;
}

void ObjParser::parse_face(std::string_view args) {
  face_.clear();
  for (std::string_view token = next_token(args); !token.empty(); token = next_token(args))
    face_.push_back(parse_corner(token));
  if (face_.size() < 3) fail("face has " + std::to_string(face_.size()) + " vertices, needs at least 3");
  ObjectBuild& object = objects_[current_];
  ++object.faces;
  if (material_ != kNoMaterial) object.any_material = true;
  if (face_.size() == 3) {
    object.corners.insert(object.corners.end(), face_.begin(), face_.end());
    object.materials.push_back(material_);
    return;
  }
  polygon_.clear();
  for (const Corner& c : face_) polygon_.push_back(positions_[c.p]);
  fan_.clear();
  triangulate_polygon(polygon_, fan_);
  for (const auto& tri : fan_) {
    for (uint32_t i : tri) object.corners.push_back(face_[i]);
    object.materials.push_back(material_);
  }
}

void ObjParser::begin_object(std::string name) {
  if (name.empty()) name = path_.stem().string();
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i].name == name) {  // a group named again continues (OBJ groups may interleave)
      current_ = i;
      return;
    }
  }
  if (objects_[current_].faces == 0 && current_ == objects_.size() - 1) {
    objects_[current_].name = std::move(name);  // "o name" before its vertices: rename, no empty object
    return;
  }
  objects_.push_back({std::move(name), {}, {}, 0, false});
  current_ = objects_.size() - 1;
}

void ObjParser::use_material(const std::string& name) {
  auto [it, inserted] = material_index_.try_emplace(name, int32_t(materials_.size()));
  if (inserted) {
    materials_.push_back(obj_material(name));
  }
  material_ = it->second;
}

void ObjParser::read_library(std::string_view args) {
  args = trim(args);
  std::vector<std::filesystem::path> files;
  std::filesystem::path dir = path_.parent_path();
  // Names may be several space-separated files or one name containing spaces.
  if (std::filesystem::exists(dir / std::string(args))) {
    files.push_back(dir / std::string(args));
  } else {
    for (std::string_view token = next_token(args); !token.empty(); token = next_token(args))
      files.push_back(dir / std::string(token));
  }
  for (const auto& file : files) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      warnings_.push_back(file_ + ": line " + std::to_string(line_number_) + ": material library " + file.string() +
                          " not found; materials keep default values");
      continue;
    }
    try {
      read_mtl(file, library_);
    } catch (const Error& e) {
      warnings_.push_back(e.what());
    }
  }
}

Model ObjParser::build() {
  Model model;
  model.source = path_;
  model.warnings = std::move(warnings_);
  for (Material& m : materials_) {
    if (auto it = library_.find(m.name); it != library_.end()) m = it->second;
  }
  model.materials = std::move(materials_);

  size_t first_with_faces = kNone;
  for (size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].faces > 0 && first_with_faces == kNone) first_with_faces = i;
  if (first_with_faces == kNone) throw Error(file_ + ": no faces");

  // Positions no face uses stay with the object they were declared in (so inspect() can report
  // them), or the first object if that one has no faces.
  std::vector<uint8_t> used(positions_.size(), 0);
  for (const ObjectBuild& ob : objects_)
    for (const Corner& c : ob.corners) used[c.p] = 1;
  std::vector<std::vector<uint32_t>> extra(objects_.size());
  for (size_t v = 0; v < positions_.size(); ++v) {
    if (used[v]) continue;
    size_t owner = declared_in_[v];
    if (objects_[owner].faces == 0) owner = first_with_faces;
    extra[owner].push_back(uint32_t(v));
  }

  // Global -> local index maps, reset after each object (objects can be many).
  std::vector<uint32_t> pos_map, uv_map, normal_map;
  assign_large(pos_map, positions_.size(), kNone);
  assign_large(uv_map, texcoords_.size(), kNone);
  assign_large(normal_map, normals_.size(), kNone);
  // Collects the distinct global indices `get` yields, and `globals` (indices no corner uses),
  // sorted (file order), and numbers them. An object using much of the file's range (a scan:
  // one object, every position) reads the marks in order instead of sorting them.
  auto local_indices = [](const std::vector<Corner>& corners, auto get, std::vector<uint32_t>& map,
                          std::vector<uint32_t> globals) {
    for (uint32_t g : globals) map[g] = 0;
    for (const Corner& c : corners) {
      uint32_t g = get(c);
      if (g != kNone && map[g] == kNone) {
        map[g] = 0;
        globals.push_back(g);
      }
    }
    if (globals.size() * 8 >= map.size()) {
      globals.clear();
      for (uint32_t g = 0; g < map.size(); ++g)
        if (map[g] == 0) globals.push_back(g);
    } else {
      std::sort(globals.begin(), globals.end());
    }
    for (size_t i = 0; i < globals.size(); ++i) map[globals[i]] = uint32_t(i);
    return globals;
  };

  for (size_t oi = 0; oi < objects_.size(); ++oi) {
    ObjectBuild& ob = objects_[oi];
    if (ob.faces == 0) continue;
    Object o;
    o.name = ob.name;
    o.source_faces = ob.faces;
    const size_t tris = ob.corners.size() / 3;

    std::vector<uint32_t> pos = local_indices(ob.corners, [](const Corner& c) { return c.p; }, pos_map, extra[oi]);
    reserve_touched(o.positions, pos.size());
    for (uint32_t g : pos) o.positions.push_back(positions_[g]);
    assign_large(o.triangles, tris);
    for (size_t t = 0; t < tris; ++t)
      for (int k = 0; k < 3; ++k) o.triangles[t][k] = pos_map[ob.corners[3 * t + k].p];
    if (!colors_.empty()) {
      for (uint32_t g : pos) o.colors.values.push_back(colors_[g]);
      o.colors.index.reserve(3 * tris);
      for (const auto& tri : o.triangles) o.colors.index.insert(o.colors.index.end(), tri.begin(), tri.end());
    }

    std::vector<uint32_t> uvs = local_indices(ob.corners, [](const Corner& c) { return c.t; }, uv_map, {});
    if (!uvs.empty()) {
      CornerAttribute<Vec2> set;
      for (uint32_t g : uvs) set.values.push_back(texcoords_[g]);
      assign_large(set.index, 3 * tris);
      uint32_t filler = kNone;  // corners without vt in an object that has them
      for (size_t i = 0; i < ob.corners.size(); ++i) {
        uint32_t g = ob.corners[i].t;
        if (g == kNone) {
          if (filler == kNone) {
            filler = uint32_t(set.values.size());
            set.values.push_back({0, 0});
          }
          set.index[i] = filler;
        } else {
          set.index[i] = uv_map[g];
        }
      }
      o.uvs.push_back(std::move(set));
    }

    std::vector<uint32_t> nrm = local_indices(ob.corners, [](const Corner& c) { return c.n; }, normal_map, {});
    if (!nrm.empty()) {
      for (uint32_t g : nrm) o.normals.values.push_back(normals_[g]);
      assign_large(o.normals.index, 3 * tris);
      for (size_t i = 0; i < ob.corners.size(); ++i) {
        uint32_t g = ob.corners[i].n;
        if (g != kNone) {
          o.normals.index[i] = normal_map[g];
          continue;
        }
        // A corner without vn in an object that has them gets its triangle's geometric normal.
        size_t t = i / 3;
        Vec3 n = normalize(cross(o.corner_position(t, 1) - o.corner_position(t, 0),
                                 o.corner_position(t, 2) - o.corner_position(t, 0)));
        o.normals.index[i] = uint32_t(o.normals.values.size());
        o.normals.values.push_back(n == Vec3{} ? Vec3{0, 0, 1} : n);
      }
    }

    if (ob.any_material) o.materials = std::move(ob.materials);

    for (uint32_t g : pos) pos_map[g] = kNone;
    for (uint32_t g : uvs) uv_map[g] = kNone;
    for (uint32_t g : nrm) normal_map[g] = kNone;
    ob.corners = {};
    model.objects.push_back(std::move(o));
  }
  return model;
}

}  // namespace

Model load_obj(const std::filesystem::path& path, const ObjReadOptions& options) {
  return ObjParser(path, options).parse();
}

}  // namespace kiln::detail
