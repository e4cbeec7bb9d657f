#include "kiln/pipeline/geometry_bake.h"

#include "files.h"
#include "gltf_outputs.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"

namespace kiln {

namespace {

void add_load_warnings(const std::shared_ptr<const Model>& m, std::vector<std::string>& out) {
  if (m) out.insert(out.end(), m->warnings.begin(), m->warnings.end());  // each names its file
}

// What a finished bake should warn about, each line naming the low mesh.
void add_bake_warnings(const GeometryBake& b, std::vector<std::string>& out) {
  const std::string low = detail::source_name(b.low->source, "low mesh");
  out.insert(out.end(), b.result.warnings.begin(), b.result.warnings.end());
  if (b.result.objects_without_uvs)
    out.push_back(low + ": " + std::to_string(b.result.objects_without_uvs) + " objects have no UV set " +
                  std::to_string(b.settings.uv_set) + " and were not baked");
  for (const BakedMap& map : b.result.maps)
    for (const std::string& w : map.warnings) out.push_back(low + ": " + w);
  if (b.result.raster.overlapping_samples)
    out.push_back(low + ": overlapping UVs: " + std::to_string(b.result.raster.overlapping_samples) +
                  " samples claimed by more than one triangle");
  if (b.result.missed_texels)
    out.push_back(low + ": " + std::to_string(b.result.missed_texels) +
                  " covered texels found no high surface (filled by padding)");
}

}  // namespace

GeometryBake bake_geometry(std::shared_ptr<const Model> low, std::shared_ptr<const Model> high,
                           std::shared_ptr<const Model> cage, BakeSettings settings) {
  if (!low) throw Error("no low mesh to bake into");
  GeometryBake b;
  b.low = std::move(low);
  b.high = std::move(high);
  b.cage = std::move(cage);
  settings.high = b.high.get();
  settings.cage = b.cage.get();
  b.result = bake(*b.low, settings);
  b.settings = std::move(settings);
  add_load_warnings(b.low, b.warnings);
  add_load_warnings(b.high, b.warnings);
  add_load_warnings(b.cage, b.warnings);
  add_bake_warnings(b, b.warnings);
  return b;
}

GeometryBake bake_geometry_files(const std::filesystem::path& low, const std::filesystem::path& high,
                                 const std::filesystem::path& cage, BakeSettings settings) {
  auto load = [](const std::filesystem::path& p) {
    return p.empty() ? nullptr : std::make_shared<const Model>(load_mesh(p));
  };
  auto l = load(low);
  auto h = load(high);
  auto c = load(cage);
  return bake_geometry(std::move(l), std::move(h), std::move(c), std::move(settings));
}

std::vector<WrittenFile> write_outputs(const GeometryBake& b, const OutputOptions& out,
                                       std::vector<std::string>* warnings) {
  std::vector<WrittenFile> written;
  detail::create_output_dir(out.dir);
  std::map<std::string, std::filesystem::path> gltf_maps;  // map name -> file, for the glTF
  for (const BakedMap& map : b.result.maps) {
    std::filesystem::path path = write_map(map, out.dir, out.format);
    written.push_back({path, ""});
    if (path.extension() != ".png") continue;  // what glTF viewers read
    gltf_maps[map.name] = path;
  }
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
    const GltfTextures textures = detail::gltf_textures(gltf_maps, b.settings.uv_set, !b.settings.high_texture.empty());
    if (warnings && b.settings.normal_y_down && !textures.normal.empty())
      warnings->push_back(out.gltf.string() + ": the normal map has DirectX green (normal_y_down); glTF expects OpenGL");
    // The maps attach to every material (a low without any gets one), with the tangent frame
    // the normal map was baked in.
    save_gltf(detail::gltf_low(*b.low, b.settings.uv_set, !textures.normal.empty()), out.gltf, textures);
    written.push_back({out.gltf, "the low mesh with the maps attached"});
  }
  return written;
}

std::string report_json(const GeometryBake& b) { return report_json(b.result, b.settings); }

}  // namespace kiln
