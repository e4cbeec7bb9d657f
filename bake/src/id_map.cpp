// The id map: one flat colour per object or material name, chosen by majority of a texel's
// samples (a vote, never an average), so supersampled edges hold one of the two colours and
// never a blend of them. The colours come from a fixed hash of the name (FNV-1a, Fowler, Noll &
// Vo; the 32-bit parameters of the IETF draft draft-eastlake-fnv), so the same object keeps its
// colour across runs and meshes.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "kiln/bake/geometry_maps.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace {

uint32_t fnv1a(const std::string& s) {
  uint32_t h = 2166136261u;
  for (unsigned char c : s) h = (h ^ c) * 16777619u;
  return h;
}

// HSV (h in degrees) to 8-bit RGB; these are the sRGB-encoded values written to the file.
std::array<uint8_t, 3> hsv_bytes(double h, double s, double v) {
  double c = v * s, hp = h / 60.0, x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (int(hp) % 6) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  auto byte = [&](double f) { return uint8_t(std::lround(std::clamp(f + m, 0.0, 1.0) * 255)); };
  return {byte(r), byte(g), byte(b)};
}

// The inverse of the image writer's sRGB encoding (IEC 61966-2-1), so the file holds the bytes.
float srgb_to_linear(uint8_t byte) {
  double e = byte / 255.0;
  return float(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
}

const std::string& id_name(const Model& m, const TexelSample& h, IdSource source) {
  static const std::string none;
  const Object& o = m.objects[h.object];
  if (source == IdSource::Object) return o.name;
  if (h.triangle >= o.materials.size()) return none;
  int32_t mat = o.materials[h.triangle];
  return mat >= 0 && size_t(mat) < m.materials.size() ? m.materials[mat].name : none;
}

}  // namespace

IdSource parse_id_source(const std::string& name) {
  if (name == "object") return IdSource::Object;
  if (name == "material") return IdSource::Material;
  throw Error("unknown id source '" + name + "' (object | material)");
}

std::array<uint8_t, 3> id_color(const std::string& name) {
  const uint32_t h = fnv1a(name);
  const double hue = double(h % 24) * 15.0;
  const double sat = (h / 24) % 2 ? 0.55 : 0.85;
  const double val = (h / 48) % 2 ? 0.7 : 0.95;
  return hsv_bytes(hue, sat, val);
}

SurfaceMap bake_id(const Model& surface, const GBuffer& g, const std::vector<TexelSample>& hits, IdSource source) {
  // Dense ids: every distinct name of the surface, in (object, material) order, so the vote is
  // over small integers.
  std::map<std::string, uint32_t> index;
  std::vector<std::string> names;
  auto add = [&](const std::string& n) {
    if (index.emplace(n, uint32_t(names.size())).second) names.push_back(n);
  };
  std::vector<std::vector<uint32_t>> object_ids(surface.objects.size());  // per object: id per triangle, or one
  for (size_t oi = 0; oi < surface.objects.size(); ++oi) {
    const Object& o = surface.objects[oi];
    if (source == IdSource::Object) {
      add(o.name);
      object_ids[oi] = {index[o.name]};
      continue;
    }
    object_ids[oi].resize(o.triangles.size());
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      TexelSample h;
      h.object = uint32_t(oi), h.triangle = uint32_t(t);
      const std::string& n = id_name(surface, h, source);
      add(n);
      object_ids[oi][t] = index[n];
    }
  }
  std::vector<std::array<float, 3>> linear(names.size());
  std::map<std::array<uint8_t, 3>, std::string> by_color;
  SurfaceMap sm;
  for (size_t i = 0; i < names.size(); ++i) {
    auto c = id_color(names[i]);
    linear[i] = {srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2])};
    auto [it, fresh] = by_color.emplace(c, names[i]);
    if (!fresh)
      sm.warnings.push_back("id: '" + names[i] + "' and '" + it->second + "' hash to the same colour");
  }

  const size_t texels = size_t(g.width) * g.height;
  sm.map = {"id", Image(g.width, g.height, 3), PixelType::UInt8, ".png", true, {}};
  sm.map.image.color_space = ColorSpace::sRGB;
  sm.filled.assign(texels, 0);
  std::vector<size_t> row_misses(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<std::pair<uint32_t, int>> votes;  // (id, count) in order of first appearance
    for (int x = 0; x < g.width; ++x) {
      const size_t t = size_t(y) * g.width + x, base = t * g.samples_per_texel;
      bool covered = false;
      votes.clear();
      for (int s = 0; s < g.samples_per_texel; ++s) {
        if (!g.samples[base + s].covered()) continue;
        covered = true;
        const TexelSample& h = hits[base + s];
        if (!h.covered()) continue;
        const auto& ids = object_ids[h.object];
        uint32_t id = ids.size() == 1 && source == IdSource::Object ? ids[0] : ids[h.triangle];
        auto it = std::find_if(votes.begin(), votes.end(), [&](const auto& v) { return v.first == id; });
        if (it == votes.end()) votes.push_back({id, 1});
        else ++it->second;
      }
      if (votes.empty()) {
        if (covered) ++row_misses[y];
        continue;
      }
      // max_element keeps the first of equal counts: ties go to the id met first.
      auto best = std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
      std::copy(linear[best->first].begin(), linear[best->first].end(), sm.map.image.at(x, y));
      sm.filled[t] = 1;
    }
  });
  for (size_t m : row_misses) sm.misses += m;
  return sm;
}

}  // namespace kiln
