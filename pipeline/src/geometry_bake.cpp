#include "kiln/pipeline/geometry_bake.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <future>
#include <map>
#include <optional>
#include <string_view>
#include <thread>

#include "bake_warnings.h"
#include "files.h"
#include "gltf_outputs.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "part_model.h"

namespace kiln {

namespace {

void add_load_warnings(const std::shared_ptr<const Model>& m, std::vector<std::string>& out) {
  if (m) out.insert(out.end(), m->warnings.begin(), m->warnings.end());  // each names its file
}

void add_unique(std::vector<std::string>& out, std::string line) {
  if (std::find(out.begin(), out.end(), line) == out.end()) out.push_back(std::move(line));
}

// What a finished bake (or part: `where` is " (set wood, tile 1002)") should warn about, each
// line naming the low mesh; a line already there is not repeated. The counts of a part name it;
// what the maps say about the mesh (an object without colours) is said once for all parts.
void add_bake_warnings(const std::string& low, const std::string& where, const BakeResult& r, const BakeSettings& s,
                       std::vector<std::string>& out) {
  for (const std::string& w : r.warnings) add_unique(out, w);
  if (r.objects_without_uvs)
    add_unique(out, low + ": " + std::to_string(r.objects_without_uvs) + " objects have no UV set " +
                        std::to_string(s.uv_set) + " and were not baked");
  for (const BakedMap& map : r.maps)
    for (const std::string& w : map.warnings) add_unique(out, low + ": " + w);
  if (r.raster.overlapping_samples)
    add_unique(out, low + where + ": overlapping UVs: " + std::to_string(r.raster.overlapping_samples) +
                        " samples claimed by more than one triangle");
  if (r.missed_texels)
    add_unique(out, low + where + ": " + std::to_string(r.missed_texels) +
                        " covered texels found no high surface (filled by padding)");
}


// What a part holds before it is baked: its set and tile, and which triangles are its own.
struct PartPlan {
  BakePart part;
  int u = 0, v = 0;  // the tile's offset in UV space
  detail::TriangleMask mask;
};

// The parts of a split bake of `low`, in set then tile order, each with its triangles. Throws
// kiln::Error for a UDIM layout that cannot be baked.
std::vector<PartPlan> plan_parts(const Model& low, const BakeSettings& settings, const BakeLayout& layout) {
  const int uv_set = settings.uv_set;
  const std::string what = detail::source_name(low.source, "low mesh");
  if (layout.udim) {
    const std::string problem = udim_problem(udim_layout(low, uv_set), what);
    if (!problem.empty()) throw Error(problem);
  }
  std::vector<TextureSet> sets;
  std::vector<int> set_of_material(low.materials.size() + 1, 0);  // the last: no material
  if (layout.split_by == SplitBy::Material) {
    sets = material_sets(low, uv_set);
    for (size_t i = 0; i < sets.size(); ++i)
      set_of_material[sets[i].material == kNoMaterial ? low.materials.size() : size_t(sets[i].material)] = int(i);
  } else {
    sets.push_back({"", kNoMaterial, 0});
  }
  // Each triangle's part key (set, tile), -1 for triangles in no part (non-finite UVs in a UDIM bake).
  auto usable = [&](const Object& o) {
    return o.has_uvs(uv_set) && o.uvs[uv_set].index.size() >= 3 * o.triangles.size();
  };
  std::vector<std::vector<int64_t>> keys(low.objects.size());
  std::map<int64_t, size_t> count;
  for (size_t oi = 0; oi < low.objects.size(); ++oi) {
    const Object& o = low.objects[oi];
    if (!usable(o)) continue;
    keys[oi].assign(o.triangles.size(), -1);
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      int64_t tile = 0;
      if (layout.udim) {
        const TriangleTile tt = triangle_tile(o.uvs[uv_set], t);
        if (tt.kind != TriangleTile::Inside) continue;  // non-finite: covers nothing in any tile
        tile = udim_tile(tt.u, tt.v);
      }
      int64_t set = 0;
      if (layout.split_by == SplitBy::Material) {
        const int m = triangle_material(low, o, t);
        set = set_of_material[m == kNoMaterial ? low.materials.size() : size_t(m)];
      }
      keys[oi][t] = set * 100000 + tile;
      ++count[keys[oi][t]];
    }
  }
  if (count.empty())  // as bake() says it
    throw Error(what + ": no UV set " + std::to_string(uv_set) +
                " to bake into (give the mesh UVs first, e.g. kiln param --method spherical)");
  std::vector<PartPlan> plans;
  for (const auto& [key, n] : count) {
    PartPlan p;
    const TextureSet& set = sets[size_t(key / 100000)];
    p.part.set = set.name;
    p.part.material = set.material;
    p.part.tile = int(key % 100000);
    p.part.triangles = n;
    if (layout.udim) p.u = (p.part.tile - 1001) % 10, p.v = (p.part.tile - 1001) / 10;
    p.mask.resize(low.objects.size());
    for (size_t oi = 0; oi < low.objects.size(); ++oi) {
      const Object& o = low.objects[oi];
      if (!usable(o)) {
        p.mask[oi].assign(o.triangles.size(), 1);  // unchanged: the bake skips it as it would
        continue;
      }
      p.mask[oi].resize(o.triangles.size());
      for (size_t t = 0; t < o.triangles.size(); ++t) p.mask[oi][t] = keys[oi][t] == key;
    }
    plans.push_back(std::move(p));
  }
  return plans;
}

// Bakes each part from its copy of the low (and cage): see part_model.h.
std::vector<BakePart> bake_parts(const Model& whole, const BakeSettings& settings, const BakeLayout& layout) {
  std::vector<BakePart> parts;
  std::vector<PartPlan> plans = plan_parts(whole, settings, layout);
  const bool normal_map = std::find(settings.maps.begin(), settings.maps.end(), MapKind::Normal) != settings.maps.end();
  std::optional<Model> framed;
  if (normal_map && settings.uv_set == 0) framed = detail::with_object_tangents(whole);
  const Model& low = framed ? *framed : whole;
  for (PartPlan& plan : plans) {
    const Vec2 shift{double(plan.u), double(plan.v)};
    detail::PartModel part_low = detail::part_model(low, plan.mask, settings.uv_set, shift);
    std::unique_ptr<detail::PartModel> part_cage;
    BakeSettings s = settings;
    if (settings.cage) {
      part_cage = std::make_unique<detail::PartModel>(detail::part_model(*settings.cage, plan.mask, settings.uv_set, shift));
      s.cage = &part_cage->model;
    }
    if (settings.progress)
      s.progress = [f = settings.progress, label = plan.part.label()](std::string_view stage, double fraction) {
        f(label + ": " + std::string(stage), fraction);
      };
    BakePart part = std::move(plan.part);
    plan.mask.clear();
    part.result = bake(part_low.model, s);
    part.result.objects_without_uvs -= std::min(part.result.objects_without_uvs, part_low.hidden_objects);
    parts.push_back(std::move(part));
  }
  return parts;
}

}  // namespace

void detail::add_geometry_bake_warnings(const GeometryBake& b, std::vector<std::string>& out) {
  const std::string low = detail::source_name(b.low->source, "low mesh");
  if (b.parts.empty()) add_bake_warnings(low, "", b.result, b.settings, out);
  for (const BakePart& p : b.parts) add_bake_warnings(low, " (" + p.label() + ")", p.result, b.settings, out);
}

std::string BakePart::file_stem(const std::string& map) const {
  std::string stem = set.empty() ? map : set + "/" + map;
  if (tile) stem += '.', stem += std::to_string(tile);
  return stem;
}

std::string BakePart::label() const {
  std::string out = set.empty() ? "" : "set " + set;
  if (tile) out += (out.empty() ? "" : ", ") + std::string("tile ") + std::to_string(tile);
  return out;
}

namespace {

// bake_geometry, with the high mesh either given or still loading (`pending`, valid: then
// `high` is null, and bake() waits for it after rasterizing the low).
GeometryBake bake_geometry_with(std::shared_ptr<const Model> low, std::shared_ptr<const Model> high,
                                std::future<std::shared_ptr<const Model>> pending, std::shared_ptr<const Model> cage,
                                BakeSettings settings, const BakeLayout& layout) {
  if (!low) throw Error("no low mesh to bake into");
  GeometryBake b;
  b.low = std::move(low);
  b.high = std::move(high);
  b.cage = std::move(cage);
  settings.high = b.high.get();
  settings.cage = b.cage.get();
  b.layout = layout;
  if (pending.valid())
    settings.await_high = [&] {
      b.high = pending.get();
      return b.high.get();
    };
  try {
    if (layout.split())
      b.parts = bake_parts(*b.low, settings, layout);
    else
      b.result = bake(*b.low, settings);
  } catch (...) {
    // A high that failed to load is the first error, as when it was read before the bake.
    if (pending.valid()) pending.get();
    throw;
  }
  settings.high = b.high.get();
  settings.await_high = nullptr;
  b.settings = std::move(settings);
  add_load_warnings(b.low, b.warnings);
  add_load_warnings(b.high, b.warnings);
  add_load_warnings(b.cage, b.warnings);
  detail::add_geometry_bake_warnings(b, b.warnings);
  return b;
}

}  // namespace

GeometryBake bake_geometry(std::shared_ptr<const Model> low, std::shared_ptr<const Model> high,
                           std::shared_ptr<const Model> cage, BakeSettings settings, const BakeLayout& layout) {
  return bake_geometry_with(std::move(low), std::move(high), {}, std::move(cage), std::move(settings), layout);
}

GeometryBake bake_geometry_files(const std::filesystem::path& low, const std::filesystem::path& high,
                                 const std::filesystem::path& cage, BakeSettings settings,
                                 const BakeLayout& layout) {
  auto load = [](const std::filesystem::path& p) {
    return p.empty() ? nullptr : std::make_shared<const Model>(load_mesh(p));
  };
  // The high mesh is read on a thread of its own while the low rasterizes (loading is mostly
  // one thread's work). On the golden low's 2048² normal map from a 1.1M-triangle high (a 41 MB
  // OBJ) the whole process went from 1.95 to 1.78 s; from the 69k-triangle bunny it moved by
  // less than the machine's drift (0.44 -> 0.42 s, 0.385 -> 0.385 s; medians of interleaved
  // runs, 2026-12-24). Not for split bakes, whose parts each need the high, nor on one thread.
  const bool overlap = !high.empty() && !layout.split() && settings.threads != 1 &&
                       (settings.threads > 1 || std::thread::hardware_concurrency() > 1);
  auto l = load(low);
  if (!overlap) {
    auto h = load(high);
    auto c = load(cage);
    return bake_geometry(std::move(l), std::move(h), std::move(c), std::move(settings), layout);
  }
  std::future<std::shared_ptr<const Model>> pending = std::async(std::launch::async, load, high);
  std::shared_ptr<const Model> c;
  try {
    c = load(cage);
  } catch (...) {
    pending.get();  // the high's error first, as when the meshes loaded one after the other
    throw;
  }
  return bake_geometry_with(std::move(l), nullptr, std::move(pending), std::move(c), std::move(settings), layout);
}

std::vector<MapFile> map_files(const GeometryBake& b) {
  std::vector<MapFile> files;
  for (const BakedMap& map : b.result.maps) files.push_back({map.name, &map});
  for (const BakePart& p : b.parts)
    for (const BakedMap& map : p.result.maps) files.push_back({p.file_stem(map.name), &map});
  return files;
}

namespace {

// Writes `map` to out.dir/<stem><ext> (stem: map_files'), its directory created.
std::filesystem::path write_map_file(const BakedMap& map, const std::string& stem, const OutputOptions& out) {
  if (stem == map.name) return write_map(map, out.dir, out.format);
  const std::filesystem::path path = out.dir / stem;
  detail::create_output_dir(path.parent_path());
  if (path.filename() == map.name) return write_map(map, path.parent_path(), out.format);
  // write_map names the file after the map: a tile's file <map>.<tile> is written from a copy
  // of the map under that name.
  BakedMap named = map;
  named.name = path.filename().string();
  return write_map(named, path.parent_path(), out.format);
}

}  // namespace

std::vector<WrittenFile> write_outputs(const GeometryBake& b, const OutputOptions& out,
                                       std::vector<std::string>* warnings) {
  if (!out.gltf.empty() && b.layout.udim)
    throw Error(out.gltf.string() + ": glTF has no UDIM tiles: a UDIM bake writes no glTF");
  if (!out.gltf.empty() && b.settings.normal_channels == 2)
    throw Error(out.gltf.string() + ": glTF's normalTexture is a 3-channel image: a two-channel normal bake writes no glTF");
  if (out.pack_orm && b.layout.split())
    throw Error("the packed ORM image is not supported for bakes split into UDIM tiles or texture sets yet");
  std::vector<WrittenFile> written;
  detail::create_output_dir(out.dir);
  // Map name -> file for the glTF: of the bake, or of each part (texture set).
  std::map<std::string, std::filesystem::path> gltf_maps;
  std::vector<std::map<std::string, std::filesystem::path>> set_maps(b.parts.size());
  auto write_all = [&](const std::vector<BakedMap>& maps, const BakePart* part,
                       std::map<std::string, std::filesystem::path>& slots) {
    for (const BakedMap& map : maps) {
      const std::filesystem::path path = write_map_file(map, part ? part->file_stem(map.name) : map.name, out);
      written.push_back({path, ""});
      if (path.extension() == ".png") slots[map.name] = path;  // what glTF viewers read
    }
  };
  write_all(b.result.maps, nullptr, gltf_maps);
  for (size_t i = 0; i < b.parts.size(); ++i) write_all(b.parts[i].result.maps, &b.parts[i], set_maps[i]);
  if (out.pack_orm) {
    std::string notes;
    const BakedMap orm = detail::pack_orm(*b.low, b.result, b.settings, &notes);
    const std::filesystem::path path = write_map(orm, out.dir, std::string("png"));
    written.push_back({path, notes});
    gltf_maps[orm.name] = path;
  }
  if (!out.report.empty()) {
    write_text_atomically(out.report, report_json(b), "the report");
    written.push_back({out.report, "report"});
  }
  if (!out.gltf.empty()) {
    const bool given_texture = !b.settings.high_texture.empty();
    GltfTextures textures;
    bool normal_mapped = false;
    if (b.parts.empty()) {
      textures = detail::gltf_textures(gltf_maps, b.settings.uv_set, given_texture);
      normal_mapped = !textures.normal.empty();
    } else {
      // Texture sets: each set on its material; the `default` set on the material the writer
      // adds for triangles without one (or, for a low without any material, on the one
      // gltf_low gives every triangle).
      for (size_t i = 0; i < b.parts.size(); ++i) {
        const BakePart& p = b.parts[i];
        const size_t slot = p.material != kNoMaterial ? size_t(p.material) : b.low->materials.size();
        if (textures.per_material.size() <= slot) textures.per_material.resize(slot + 1);
        textures.per_material[slot] = detail::gltf_textures(set_maps[i], b.settings.uv_set, given_texture);
        normal_mapped = normal_mapped || !textures.per_material[slot].normal.empty();
      }
    }
    if (warnings && b.settings.normal_y_down && normal_mapped)
      warnings->push_back(out.gltf.string() + ": the normal map has DirectX green (normal_y_down); glTF expects OpenGL");
    // The maps attach to every material (a low without any gets one), with the tangent frame
    // the normal map was baked in.
    save_gltf(detail::gltf_low(*b.low, b.settings.uv_set, normal_mapped), out.gltf, textures);
    written.push_back({out.gltf, b.parts.empty() ? "the low mesh with the maps attached"
                                                 : "the low mesh with each texture set attached to its material"});
  }
  return written;
}

std::string report_json(const GeometryBake& b) {
  if (!b.layout.split()) return report_json(b.result, b.settings);
  nlohmann::ordered_json j;
  j["udim"] = b.layout.udim;
  j["split_by"] = split_by_name(b.layout.split_by);
  j["parts"] = nlohmann::ordered_json::array();
  for (const BakePart& p : b.parts) {
    nlohmann::ordered_json e;
    if (b.layout.split_by != SplitBy::None) {
      e["set"] = p.set;
      e["material"] = p.material == kNoMaterial ? nlohmann::ordered_json() : nlohmann::ordered_json(b.low->materials[size_t(p.material)].name);
    }
    if (b.layout.udim) e["tile"] = p.tile;
    e["triangles"] = p.triangles;
    nlohmann::ordered_json report = nlohmann::ordered_json::parse(report_json(p.result, b.settings));
    // Each map's file, relative to the output directory, without extension (stats are parallel to maps).
    for (size_t i = 0; i < report["maps"].size() && i < p.result.maps.size(); ++i)
      report["maps"][i]["file"] = p.file_stem(p.result.maps[i].name);
    for (const auto& [key, value] : report.items()) e[key] = value;
    j["parts"].push_back(std::move(e));
  }
  return j.dump(2) + "\n";
}

}  // namespace kiln
