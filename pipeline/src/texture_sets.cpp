#include "kiln/pipeline/texture_sets.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace kiln {

namespace {

bool usable(const Object& o, int uv_set) {
  return o.has_uvs(uv_set) && o.uvs[uv_set].index.size() >= 3 * o.triangles.size();
}

// The tile index along one axis of a UV extent [lo, hi], or nullopt when it crosses an integer.
// An extent of zero width on an integer line n >= 1 (a degenerate triangle on a tile's right or
// top border) counts as in the lower tile, so a layout inside [0,1]^2 occupies tile 1001 only.
std::optional<double> axis_tile(double lo, double hi) {
  double k = std::floor(lo);
  if (hi == lo && lo == k && k >= 1) k -= 1;
  if (hi > k + 1) return std::nullopt;
  return k;
}

void count_object(std::vector<ObjectTriangles>& list, const std::string& name, size_t object, size_t& last_object) {
  if (list.empty() || last_object != object) list.push_back({name, 0});
  last_object = object;
  ++list.back().triangles;
}

std::string object_list(const std::vector<ObjectTriangles>& objects) {
  std::string out;
  const size_t shown = std::min<size_t>(objects.size(), 5);
  for (size_t i = 0; i < shown; ++i)
    out += (i ? ", " : "") + std::string("object '") + objects[i].object + "': " + std::to_string(objects[i].triangles);
  if (objects.size() > shown) out += ", and " + std::to_string(objects.size() - shown) + " more objects";
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_device_name(const std::string& base) {
  static const std::set<std::string> kDevices = {"con", "prn", "aux", "nul"};
  const std::string b = lower(base);
  if (kDevices.count(b)) return true;
  return b.size() == 4 && (b.rfind("com", 0) == 0 || b.rfind("lpt", 0) == 0) && b[3] >= '1' && b[3] <= '9';
}

}  // namespace

TriangleTile triangle_tile(const CornerAttribute<Vec2>& uv, size_t triangle) {
  Vec2 lo = uv.at(triangle, 0), hi = lo;
  for (int c = 0; c < 3; ++c) {
    const Vec2 p = uv.at(triangle, c);
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return {TriangleTile::NonFinite, 0, 0};
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  const std::optional<double> u = axis_tile(lo.x, hi.x), v = axis_tile(lo.y, hi.y);
  if (!u || !v) return {TriangleTile::Crossing, 0, 0};
  // Far-away tiles are outside the range anyway; clamped so that they convert to int.
  const int iu = int(std::clamp(*u, -1e6, 1e6)), iv = int(std::clamp(*v, -1e6, 1e6));
  const bool in_range = iu >= 0 && iu < kUdimColumns && iv >= 0 && iv < kUdimRows;
  return {in_range ? TriangleTile::Inside : TriangleTile::Outside, iu, iv};
}

UdimLayout udim_layout(const Model& model, int uv_set) {
  UdimLayout layout;
  layout.uv_set = uv_set;
  std::map<int, TileTriangles> tiles;
  size_t last_crossing = SIZE_MAX, last_outside = SIZE_MAX;
  for (size_t oi = 0; oi < model.objects.size(); ++oi) {
    const Object& o = model.objects[oi];
    if (!usable(o, uv_set)) continue;
    const CornerAttribute<Vec2>& uv = o.uvs[uv_set];
    layout.triangles += o.triangles.size();
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      for (int c = 0; c < 3; ++c) {
        const Vec2 p = uv.at(t, c);
        if (std::isfinite(p.x) && std::isfinite(p.y) && !(p.x >= 0 && p.x <= 1 && p.y >= 0 && p.y <= 1))
          layout.inside_unit_square = false;
      }
      const TriangleTile tt = triangle_tile(uv, t);
      switch (tt.kind) {
        case TriangleTile::Inside: {
          TileTriangles& e = tiles[udim_tile(tt.u, tt.v)];
          e.tile = udim_tile(tt.u, tt.v), e.u = tt.u, e.v = tt.v;
          ++e.triangles;
          break;
        }
        case TriangleTile::Outside:
          if (!layout.outside) layout.first_outside = uv.at(t, 0);
          ++layout.outside;
          count_object(layout.outside_objects, o.name, oi, last_outside);
          break;
        case TriangleTile::Crossing:
          ++layout.crossing;
          count_object(layout.crossing_objects, o.name, oi, last_crossing);
          break;
        case TriangleTile::NonFinite: break;
      }
    }
  }
  for (const auto& [tile, e] : tiles) layout.tiles.push_back(e);
  return layout;
}

std::string udim_problem(const UdimLayout& layout, const std::string& what) {
  const std::string set = what + ": UV set " + std::to_string(layout.uv_set) + ": ";
  auto triangles = [](size_t n) { return std::to_string(n) + (n == 1 ? " triangle" : " triangles"); };
  if (layout.crossing)
    return set + triangles(layout.crossing) + (layout.crossing == 1 ? " crosses" : " cross") +
           " a UDIM tile border (" + object_list(layout.crossing_objects) +
           "); a UDIM bake needs every triangle inside one tile: cut the charts at the tile borders";
  if (layout.outside) {
    char uv[96];
    std::snprintf(uv, sizeof uv, "first at UV (%g, %g)", layout.first_outside.x, layout.first_outside.y);
    return set + triangles(layout.outside) + (layout.outside == 1 ? " lies" : " lie") +
           " outside the UDIM tiles 1001..2000 (U within 0..10, V within 0..100; " + object_list(layout.outside_objects) +
           "; " + uv + ")";
  }
  return "";
}

const char* split_by_name(SplitBy s) { return s == SplitBy::Material ? "material" : "none"; }

std::optional<SplitBy> find_split_by(const std::string& name) {
  if (name == "none") return SplitBy::None;
  if (name == "material") return SplitBy::Material;
  return std::nullopt;
}

int triangle_material(const Model& model, const Object& o, size_t t) {
  if (t >= o.materials.size()) return kNoMaterial;
  const int32_t m = o.materials[t];
  return m >= 0 && size_t(m) < model.materials.size() ? m : kNoMaterial;
}

std::vector<TextureSet> material_sets(const Model& model, int uv_set) {
  std::vector<size_t> count(model.materials.size() + 1, 0);  // the last: no material
  for (const Object& o : model.objects) {
    if (!usable(o, uv_set)) continue;
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      const int m = triangle_material(model, o, t);
      ++count[m == kNoMaterial ? model.materials.size() : size_t(m)];
    }
  }
  std::vector<TextureSet> sets;
  std::vector<std::string> names;
  for (size_t m = 0; m <= model.materials.size(); ++m) {
    if (!count[m]) continue;
    const bool none = m == model.materials.size();
    sets.push_back({"", none ? kNoMaterial : int(m), count[m]});
    names.push_back(none ? "default" : model.materials[m].name);
  }
  names = set_directory_names(names);
  for (size_t i = 0; i < sets.size(); ++i) sets[i].name = names[i];
  return sets;
}

std::string sanitize_set_name(const std::string& name) {
  std::string s = name.substr(0, 64);
  for (char& c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (!(std::isalnum(u) && u < 0x80) && c != '-' && c != '_' && c != '.') c = '_';
  }
  if (s.empty()) return "material";
  if (s[0] == '.') s[0] = '_';
  const size_t dot = std::min(s.find('.'), s.size());
  if (is_device_name(s.substr(0, dot))) return s.substr(0, dot) + "_" + s.substr(dot);
  return s;
}

std::vector<std::string> set_directory_names(const std::vector<std::string>& names) {
  std::set<std::string> taken;
  std::vector<std::string> out;
  for (const std::string& n : names) {
    const std::string base = sanitize_set_name(n);
    std::string s = base;
    for (int k = 2; taken.count(lower(s)); ++k) s = base + "_" + std::to_string(k);
    taken.insert(lower(s));
    out.push_back(s);
  }
  return out;
}

}  // namespace kiln
