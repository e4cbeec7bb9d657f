#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>

#include "commands.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/validate.h"
#include "kiln/pipeline/texture_sets.h"
#include "kiln/raster/texture.h"
#include "load.h"

namespace kiln::cli {

namespace {
struct InfoArgs {
  std::string mesh;
  bool json = false;
};

int run_info(const InfoArgs& args) {
  Model model = load_mesh_reporting(args.mesh);
  MeshProblems problems = inspect(model);
  Bounds3 b = model.bounds();

  nlohmann::ordered_json j;
  j["file"] = args.mesh;
  j["objects"] = nlohmann::json::array();
  for (const Object& o : model.objects) {
    size_t uv_sets = 0;
    for (const auto& uv : o.uvs) uv_sets += !uv.empty();
    j["objects"].push_back({{"name", o.name},
                            {"vertices", o.positions.size()},
                            {"triangles", o.triangles.size()},
                            {"faces", o.source_faces},
                            {"uv_sets", uv_sets},
                            {"normals", !o.normals.empty()},
                            {"tangents", !o.tangents.empty()},
                            {"colors", !o.colors.empty()}});
  }
  j["vertices"] = model.vertex_count();
  j["triangles"] = model.triangle_count();
  j["materials"] = model.materials.size();
  j["bounds"] = {{"min", {b.lo.x, b.lo.y, b.lo.z}}, {"max", {b.hi.x, b.hi.y, b.hi.z}}};
  // Every texture the materials name, read (files beside the mesh, images embedded in it).
  const std::vector<TextureInfo> textures = describe_textures(model);
  j["textures"] = nlohmann::json::array();
  for (const TextureInfo& t : textures) {
    nlohmann::ordered_json e = {{"material", t.material}, {"role", t.role}, {"image", t.image}, {"uv_set", t.uv_set},
                                {"texture_transform", t.transformed}};
    if (t.error.empty()) e.update({{"width", t.width}, {"height", t.height}, {"channels", t.channels}});
    else e["error"] = t.error;
    j["textures"].push_back(std::move(e));
  }
  // UDIM tiles of each UV set whose UVs reach outside [0,1]^2 (none for most meshes).
  std::vector<UdimLayout> tiled;
  size_t uv_sets = 0;
  for (const Object& o : model.objects) uv_sets = std::max(uv_sets, o.uvs.size());
  for (size_t set = 0; set < uv_sets; ++set) {
    UdimLayout layout = udim_layout(model, int(set));
    if (layout.triangles && !layout.inside_unit_square) tiled.push_back(std::move(layout));
  }
  if (!tiled.empty()) {
    j["udim"] = nlohmann::json::array();
    for (const UdimLayout& l : tiled) {
      nlohmann::ordered_json tiles = nlohmann::json::array();
      for (const TileTriangles& t : l.tiles) tiles.push_back({{"tile", t.tile}, {"triangles", t.triangles}});
      j["udim"].push_back({{"uv_set", l.uv_set},
                           {"tiles", tiles},
                           {"crossing_triangles", l.crossing},
                           {"outside_triangles", l.outside}});
    }
  }
  j["problems"] = {{"zero_area_triangles", problems.zero_area_triangles},
                   {"duplicate_triangles", problems.duplicate_triangles},
                   {"nonmanifold_edges", problems.nonmanifold_edges},
                   {"boundary_edges", problems.boundary_edges},
                   {"uv_seam_edges", problems.uv_seam_edges},
                   {"unreferenced_vertices", problems.unreferenced_vertices},
                   {"zero_area_uv_triangles", problems.zero_area_uv_triangles},
                   {"flipped_uv_triangles", problems.flipped_uv_triangles},
                   {"objects_with_computed_normals", problems.objects_with_computed_normals}};
  if (args.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("%s: %zu objects, %zu vertices, %zu triangles, %zu materials\n", args.mesh.c_str(),
              model.objects.size(), model.vertex_count(), model.triangle_count(), model.materials.size());
  std::printf("bounds: (%g, %g, %g) .. (%g, %g, %g)\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
  std::printf("%-24s %10s %10s %10s %7s %7s %8s %6s\n", "object", "vertices", "triangles", "faces", "uv sets",
              "normals", "tangents", "colors");
  for (const auto& o : j["objects"])
    std::printf("%-24s %10zu %10zu %10zu %7zu %7s %8s %6s\n", o["name"].get<std::string>().c_str(),
                o["vertices"].get<size_t>(), o["triangles"].get<size_t>(), o["faces"].get<size_t>(),
                o["uv_sets"].get<size_t>(), o["normals"].get<bool>() ? "yes" : "no",
                o["tangents"].get<bool>() ? "yes" : "no", o["colors"].get<bool>() ? "yes" : "no");
  for (const TextureInfo& t : textures) {
    std::printf("texture: material '%s' %s %s", t.material.c_str(), t.role.c_str(), t.image.c_str());
    if (t.error.empty()) std::printf(": %dx%d, %d channels", t.width, t.height, t.channels);
    std::printf(", UV set %d%s", t.uv_set, t.transformed ? ", KHR_texture_transform" : "");
    if (!t.error.empty()) std::printf(": cannot be read: %s", t.error.c_str());
    std::printf("\n");
  }
  // Seams are where the surface is cut into charts: reported, not a problem. Boundary edges are
  // counted on the welded surface, so a closed mesh split along its seams reads 0.
  std::printf("UV seams: %zu edges (UV set 0)\n", problems.uv_seam_edges);
  auto triangles = [](size_t n) { return std::to_string(n) + (n == 1 ? " triangle" : " triangles"); };
  for (const UdimLayout& l : tiled) {
    std::printf("UDIM tiles (UV set %d):", l.uv_set);
    for (size_t i = 0; i < l.tiles.size(); ++i)
      std::printf("%s %d (%s)", i ? "," : "", l.tiles[i].tile, triangles(l.tiles[i].triangles).c_str());
    if (l.tiles.empty()) std::printf(" none");
    std::printf("; %s %s a tile border", triangles(l.crossing).c_str(), l.crossing == 1 ? "crosses" : "cross");
    if (l.outside) std::printf(", %s outside tiles 1001..2000", triangles(l.outside).c_str());
    std::printf("\n");
  }
  auto lines = describe(problems);
  std::printf("problems: %s\n", lines.empty() ? "none" : "");
  for (const auto& line : lines) std::printf("  %s\n", line.c_str());
  return 0;
}
}  // namespace

Command add_info(CLI::App& app, const GlobalOptions&) {
  auto args = std::make_shared<InfoArgs>();
  app.add_option("mesh", args->mesh, "Mesh file (.obj .ply .off .stl .gltf .glb)")->required();
  app.add_flag("--json", args->json, "Print JSON instead of a table");
  return [args] { return run_info(*args); };
}

}  // namespace kiln::cli
