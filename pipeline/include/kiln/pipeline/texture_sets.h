// UDIM tiles and texture sets: how one geometry bake becomes several images (issue 14).
//
// UDIM tiles. kiln's UVs are v-up (mesh/model.h), and tiles are counted as Mari, Substance and
// Blender count them: the UV square [u, u+1] x [v, v+1] (u = floor U in 0..9, v = floor V in
// 0..99) is tile 1001 + u + 10 v, so 1001 is the unit square, 1002 the one to its right, 1011
// the one above. A triangle lies in the tile of its UV bounding box's lower-left corner when the
// box fits inside that tile (corners on the tile's border included); otherwise it crosses a tile
// border. A tile is baked as the unit square shifted by (u, v): texel (x, y) of tile (u, v) has its
// centre at U = u + (x + 1/2) / W, V = v + 1 - (y + 1/2) / H.
//
// Texture sets (split by material, as Substance's texture sets): one set per material that has
// triangles (in objects with the UV set baked into), in the model's material order, then the set
// `default` of the triangles without a material. A set's name is its directory under the output
// directory (set_directory_names).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln {

inline constexpr int kUdimColumns = 10;  // u in 0..9
inline constexpr int kUdimRows = 100;    // v in 0..99: tiles 1001..2000
constexpr int udim_tile(int u, int v) { return 1001 + u + 10 * v; }

// Where a triangle's UVs lie.
struct TriangleTile {
  enum Kind {
    Inside,     // inside tile (u, v), which is in the UDIM range
    Outside,    // inside tile (u, v), but u is outside 0..9 or v outside 0..99
    Crossing,   // across a tile border
    NonFinite,  // a UV is NaN or infinite (the rasterizer skips it as degenerate)
  };
  Kind kind = Inside;
  int u = 0, v = 0;  // Inside, Outside
};
TriangleTile triangle_tile(const CornerAttribute<Vec2>& uv, size_t triangle);

struct TileTriangles {
  int tile = 0;  // udim_tile(u, v)
  int u = 0, v = 0;
  size_t triangles = 0;
};

struct ObjectTriangles {
  std::string object;  // the object's name
  size_t triangles = 0;
};

// The UDIM tiles one UV set occupies, over the objects that have it.
struct UdimLayout {
  int uv_set = 0;
  size_t triangles = 0;            // triangles of the objects with the UV set
  bool inside_unit_square = true;  // every finite corner UV within [0,1]^2 (tile 1001 only)
  std::vector<TileTriangles> tiles;  // occupied tiles of the UDIM range, in tile order
  size_t crossing = 0;             // triangles across a tile border
  std::vector<ObjectTriangles> crossing_objects;  // per object with any, in object order
  size_t outside = 0;              // triangles in tiles outside the UDIM range
  std::vector<ObjectTriangles> outside_objects;
  Vec2 first_outside{0, 0};        // a UV corner of the first of those, for messages
};
UdimLayout udim_layout(const Model& model, int uv_set = 0);

// The error a UDIM bake of `layout` gives (crossing triangles, tiles outside the range), naming
// the model (`what`), the counts and the objects; "" when it can be baked.
std::string udim_problem(const UdimLayout& layout, const std::string& what);

enum class SplitBy {
  None,
  Material,  // one texture set per material (Substance's texture sets)
};
const char* split_by_name(SplitBy s);  // "none", "material"
std::optional<SplitBy> find_split_by(const std::string& name);

// How a geometry bake's images are laid out.
struct BakeLayout {
  bool udim = false;                  // one image per occupied UDIM tile: <map>.<tile>.<ext>
  SplitBy split_by = SplitBy::None;   // Material: one set of maps per material: <set>/<map>.<ext>
  bool split() const { return udim || split_by != SplitBy::None; }
};

struct TextureSet {
  std::string name;            // its directory: see set_directory_names
  int material = kNoMaterial;  // index into Model::materials; kNoMaterial: the `default` set
  size_t triangles = 0;
};

// The material of triangle t of `o`: its index into `model.materials`, or kNoMaterial when it has
// none (or an index past the materials).
int triangle_material(const Model& model, const Object& o, size_t t);

// The texture sets of split by material, over the objects that have UV set `uv_set`: each
// material with triangles in model order, then `default` when some triangle has no material.
std::vector<TextureSet> material_sets(const Model& model, int uv_set = 0);

// A name as a directory name: ASCII letters, digits, '-', '_' and '.' are kept, every other
// byte (space, '/', '\\', ':', non-ASCII, ...) becomes '_', a leading '.' becomes '_', at most 64
// bytes are kept, an empty name becomes "material", and a Windows device name (CON, NUL, COM1,
// ...) gets a '_' appended.
std::string sanitize_set_name(const std::string& name);

// Unique directory names for `names` in order: each sanitized; a name already taken (compared
// case-insensitively, as macOS and Windows file systems do) gets "_2", "_3", ... (the first
// free one). So two materials "Wood" and "wood" give "Wood" and "wood_2", two unnamed ones
// "material" and "material_2", and a material named "default" keeps the name before the
// `default` set, which becomes "default_2".
std::vector<std::string> set_directory_names(const std::vector<std::string>& names);

}  // namespace kiln
