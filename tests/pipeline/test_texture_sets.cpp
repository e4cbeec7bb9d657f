// UDIM tiles and texture sets (kiln/pipeline/texture_sets.h, bake_geometry's BakeLayout): a tile
// bakes exactly what a bake of its charts moved into the unit square bakes, a texture set what a
// bake of its material's triangles alone bakes; the layouts kiln refuses, and the set names.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "kiln/mesh/io.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "kiln/pipeline/pipeline.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), {}};
}

// A bumpy n x n grid chart appended to `o`: positions over [x0, x0+1] x [0,1] (z a bump), one UV
// per corner: the grid's (i, j) scaled into [1/8, 7/8] (dyadic, so shifting by whole tiles is
// exact) plus `tile`. With `seam`, the right half of the chart is its own UV island (moved right
// by 1/16 in UV): a UV seam along the middle column.
void add_chart(Object& o, double x0, Vec2 tile, int n = 8, bool seam = false) {
  const uint32_t base = uint32_t(o.positions.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      o.positions.push_back({x0 + x, y, 0.2 * std::sin(3 * x + 1) * std::cos(2 * y)});
    }
  if (o.uvs.empty()) o.uvs.resize(1);
  CornerAttribute<Vec2>& uv = o.uvs[0];
  auto corner = [&](int i, int j, bool right) {
    const double s = 0.75 / n;
    Vec2 p{0.125 + i * s * (seam ? 0.875 : 1.0) + (right ? 0.0625 : 0.0), 0.125 + j * s};
    uv.values.push_back({p.x + tile.x, p.y + tile.y});
    uv.index.push_back(uint32_t(uv.values.size() - 1));
    return base + uint32_t(j * (n + 1) + i);
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const bool right = seam && i >= n / 2;
      uint32_t a = corner(i, j, right), b = corner(i + 1, j, right), c = corner(i + 1, j + 1, right);
      o.triangles.push_back({a, b, c});
      a = corner(i, j, right), c = corner(i + 1, j + 1, right);
      uint32_t d = corner(i, j + 1, right);
      o.triangles.push_back({a, c, d});
    }
}

// Three charts in tiles 1001, 1002 and 1011: objects "ab" (charts in 1001 and 1002) and "c" (in
// 1011, with a UV seam). Only the charts whose tile is in `only` (all when empty), moved into the
// unit square when `shifted`.
Model three_tiles(const std::vector<int>& only = {}, bool shifted = false) {
  auto want = [&](int tile) { return only.empty() || std::find(only.begin(), only.end(), tile) != only.end(); };
  auto at = [&](Vec2 t) { return shifted ? Vec2{0, 0} : t; };
  Model m;
  Object ab, c;
  ab.name = "ab";
  c.name = "c";
  if (want(1001)) add_chart(ab, 0, at({0, 0}));
  if (want(1002)) add_chart(ab, 2, at({1, 0}));
  if (want(1011)) add_chart(c, 4, at({0, 1}), 8, true);
  for (Object* o : {&ab, &c})
    if (!o->triangles.empty()) {
      compute_vertex_normals(*o);
      m.objects.push_back(std::move(*o));
    }
  return m;
}

BakeSettings settings_for(std::vector<MapKind> maps, int size = 64) {
  BakeSettings s;
  s.maps = std::move(maps);
  s.width = s.height = size;
  s.supersample = 2;
  s.padding = 3;
  s.stitch_seams = 5;
  return s;
}

std::vector<WrittenFile> write_to(const GeometryBake& b, const fs::path& dir) {
  OutputOptions out;
  out.dir = dir;
  return write_outputs(b, out);
}

TEST(Udim, EachTileBakesTheBytesOfItsChartsMovedIntoTheUnitSquare) {
  const fs::path dir = test::temp_dir("udim_tiles");
  auto low = std::make_shared<const Model>(three_tiles());
  const std::vector<MapKind> maps = {MapKind::Position, MapKind::NormalObject, MapKind::Normal, MapKind::Coverage};
  BakeLayout layout;
  layout.udim = true;
  // The high is the UDIM mesh itself (its UVs do not matter to the rays).
  GeometryBake udim = bake_geometry(low, low, nullptr, settings_for(maps), layout);
  ASSERT_EQ(udim.parts.size(), 3u);
  EXPECT_TRUE(udim.result.maps.empty());
  const std::vector<WrittenFile> written = write_to(udim, dir / "udim");
  ASSERT_EQ(written.size(), 12u);
  EXPECT_EQ(written[0].path, dir / "udim" / "position.1001.exr");
  EXPECT_EQ(written[5].path, dir / "udim" / "normal-object.1002.png");

  const int tiles[] = {1001, 1002, 1011};
  const size_t triangles[] = {128, 128, 128};
  for (size_t k = 0; k < 3; ++k) {
    const int tile = tiles[k];
    EXPECT_EQ(udim.parts[k].tile, tile);
    EXPECT_EQ(udim.parts[k].triangles, triangles[k]);
    EXPECT_EQ(udim.parts[k].result.raster.triangles, triangles[k]);
    EXPECT_EQ(udim.parts[k].result.objects_without_uvs, 0u);  // the other tiles' triangles are not counted
    GeometryBake single = bake_geometry(std::make_shared<const Model>(three_tiles({tile}, true)), low, nullptr,
                                        settings_for(maps));
    const fs::path ref = dir / std::to_string(tile);
    write_to(single, ref);
    for (const char* file : {"position.exr", "normal-object.png", "normal.png", "coverage.exr"}) {
      const fs::path p(file);
      const fs::path tiled = dir / "udim" / (p.stem().string() + "." + std::to_string(tile) + p.extension().string());
      EXPECT_TRUE(bytes_of(tiled) == bytes_of(ref / file)) << tiled << " differs from " << ref / file;
    }
    // Something was baked, and the seam of chart c was stitched within its tile.
    EXPECT_GT(udim.parts[k].result.raster.covered_texels, 500u) << tile;
    const MapStats& position = udim.parts[k].result.stats[0];
    if (tile == 1011) {
      ASSERT_TRUE(position.seams_before && position.seams_after);
      EXPECT_EQ(position.seams_before->edges, 8u);
      EXPECT_LT(position.seams_after->mean, position.seams_before->mean);
    } else {
      ASSERT_TRUE(position.seams_before);
      EXPECT_EQ(position.seams_before->edges, 0u);
    }
  }
}

// Rays of the low on itself still see the other tiles: a wall in tile 1002 shades a floor in
// tile 1001 exactly as when the wall is geometry without UVs in a single-tile bake.
TEST(Udim, AoOfTheLowOnItselfSeesTheTrianglesOfOtherTiles) {
  Object both, floor, wall;
  both.name = floor.name = "room";
  add_chart(floor, 0, {0, 0}, 6);
  Object w;
  add_chart(w, 0, {1, 0}, 6);
  for (Vec3& p : w.positions) p = {p.x, 0.5 + 0.3 * p.z, p.y};  // standing on the floor along x
  wall = w;
  wall.name = "room";
  both = floor;
  const uint32_t offset = uint32_t(both.positions.size());
  both.positions.insert(both.positions.end(), w.positions.begin(), w.positions.end());
  for (auto t : w.triangles) both.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const uint32_t uv_offset = uint32_t(both.uvs[0].values.size());
  both.uvs[0].values.insert(both.uvs[0].values.end(), w.uvs[0].values.begin(), w.uvs[0].values.end());
  for (uint32_t i : w.uvs[0].index) both.uvs[0].index.push_back(i + uv_offset);
  wall.uvs.clear();  // geometry only
  Model udim_model, reference, floor_alone;
  udim_model.objects = {both};
  reference.objects = {floor, wall};
  floor_alone.objects = {floor};

  BakeSettings s = settings_for({MapKind::Ao}, 32);
  s.stitch_seams = 0;
  s.occlusion.samples = 16;
  BakeLayout layout;
  layout.udim = true;
  GeometryBake u = bake_geometry(std::make_shared<const Model>(udim_model), nullptr, nullptr, s, layout);
  ASSERT_EQ(u.parts.size(), 2u);
  GeometryBake r = bake_geometry(std::make_shared<const Model>(reference), nullptr, nullptr, s);
  GeometryBake alone = bake_geometry(std::make_shared<const Model>(floor_alone), nullptr, nullptr, s);
  const std::vector<float>& ao = u.parts[0].result.maps[0].image.pixels;
  EXPECT_EQ(ao, r.result.maps[0].image.pixels);
  double sum = 0, sum_alone = 0;
  for (size_t i = 0; i < ao.size(); ++i) sum += ao[i], sum_alone += alone.result.maps[0].image.pixels[i];
  EXPECT_LT(sum, 0.95 * sum_alone);  // the wall darkens the floor
}

TEST(Udim, ACrossingTriangleIsRefusedWithItsCountAndObject) {
  Model m = three_tiles();
  // Two triangles of chart b reach into tile 1003.
  CornerAttribute<Vec2>& uv = m.objects[0].uvs[0];
  const size_t first_b = 128;
  uv.values[uv.index[3 * first_b + 1]].x = 2.25;
  uv.values[uv.index[3 * (first_b + 5) + 2]].x = 2.5;
  UdimLayout layout = udim_layout(m);
  EXPECT_EQ(layout.crossing, 2u);
  ASSERT_EQ(layout.crossing_objects.size(), 1u);
  EXPECT_EQ(layout.crossing_objects[0].object, "ab");
  BakeLayout udim;
  udim.udim = true;
  try {
    bake_geometry(std::make_shared<const Model>(m), nullptr, nullptr, settings_for({MapKind::Position}), udim);
    ADD_FAILURE() << "not refused";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("2 triangles cross a UDIM tile border"), std::string::npos) << what;
    EXPECT_NE(what.find("object 'ab': 2"), std::string::npos) << what;
  }
  // Without UDIM the same mesh bakes as ever (repeat wrapping).
  GeometryBake plain = bake_geometry(std::make_shared<const Model>(m), nullptr, nullptr, settings_for({MapKind::Position}));
  EXPECT_EQ(plain.parts.size(), 0u);
  EXPECT_GT(plain.result.raster.wrapped, 0u);
}

TEST(Udim, TilesOutsideTheUdimRangeAreRefused) {
  for (Vec2 shift : {Vec2{-1, 0}, Vec2{10, 0}, Vec2{0, -2}, Vec2{0, 100}}) {
    Model m = three_tiles({1011});
    for (Vec2& v : m.objects[0].uvs[0].values) v = {v.x + shift.x, v.y + shift.y};
    UdimLayout layout = udim_layout(m);
    EXPECT_EQ(layout.outside, 128u);
    EXPECT_TRUE(layout.tiles.empty());
    BakeLayout udim;
    udim.udim = true;
    try {
      bake_geometry(std::make_shared<const Model>(m), nullptr, nullptr, settings_for({MapKind::Position}), udim);
      ADD_FAILURE() << "not refused";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("128 triangles lie outside the UDIM tiles 1001..2000"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Udim, LayoutListsTheOccupiedTilesAndKnowsTheUnitSquare) {
  UdimLayout three = udim_layout(three_tiles());
  EXPECT_FALSE(three.inside_unit_square);
  ASSERT_EQ(three.tiles.size(), 3u);
  EXPECT_EQ(three.tiles[0].tile, 1001);
  EXPECT_EQ(three.tiles[1].tile, 1002);
  EXPECT_EQ(three.tiles[2].tile, 1011);
  EXPECT_EQ(three.tiles[2].u, 0);
  EXPECT_EQ(three.tiles[2].v, 1);
  EXPECT_EQ(three.tiles[2].triangles, 128u);
  EXPECT_EQ(three.crossing, 0u);
  // A layout filling the unit square, borders included, is tile 1001 alone.
  UdimLayout square = udim_layout(test::unit_square(4, 3));
  EXPECT_TRUE(square.inside_unit_square);
  ASSERT_EQ(square.tiles.size(), 1u);
  EXPECT_EQ(square.tiles[0].tile, 1001);
  EXPECT_EQ(square.tiles[0].triangles, 32u);
  // Corners on a tile border belong to the tile the triangle lies in.
  CornerAttribute<Vec2> uv;
  uv.values = {{1, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 0.5}, {1, 0.25}};
  uv.index = {0, 1, 2, 3, 4, 5};
  EXPECT_EQ(triangle_tile(uv, 0).kind, TriangleTile::Inside);
  EXPECT_EQ(udim_tile(triangle_tile(uv, 0).u, triangle_tile(uv, 0).v), 1002);
  // A degenerate triangle on the line u = 1 counts in the lower tile.
  EXPECT_EQ(udim_tile(triangle_tile(uv, 1).u, triangle_tile(uv, 1).v), 1001);
}

// A grid of two materials (a checkerboard of cells) in one object.
Model two_materials(int keep = -1) {
  Model m;
  m.materials.resize(2);
  m.materials[0].name = "Painted metal";
  m.materials[1].name = "wood";
  Object o;
  o.name = "board";
  add_chart(o, 0, {0, 0}, 8);
  compute_vertex_normals(o);  // of the whole board, before the other material's triangles go
  Object kept = o;
  kept.triangles.clear();
  kept.uvs[0].index.clear();
  kept.normals.index.clear();
  for (size_t t = 0; t < o.triangles.size(); ++t) {
    const int material = int(((t / 2) % 8 + (t / 16)) % 2);
    if (keep >= 0 && material != keep) continue;
    kept.triangles.push_back(o.triangles[t]);
    kept.materials.push_back(material);
    for (int c = 0; c < 3; ++c) {
      kept.uvs[0].index.push_back(o.uvs[0].index[3 * t + c]);
      kept.normals.index.push_back(o.normals.index[3 * t + c]);
    }
  }
  m.objects = {kept};
  return m;
}

TEST(TextureSets, EachMaterialBakesWhatItsTrianglesAloneBake) {
  const fs::path dir = test::temp_dir("texture_sets");
  BakeLayout layout;
  layout.split_by = SplitBy::Material;
  const std::vector<MapKind> maps = {MapKind::Coverage, MapKind::Position, MapKind::NormalObject};
  GeometryBake split = bake_geometry(std::make_shared<const Model>(two_materials()), nullptr, nullptr,
                                     settings_for(maps), layout);
  ASSERT_EQ(split.parts.size(), 2u);
  EXPECT_EQ(split.parts[0].set, "Painted_metal");
  EXPECT_EQ(split.parts[1].set, "wood");
  const std::vector<WrittenFile> written = write_to(split, dir / "split");
  ASSERT_EQ(written.size(), 6u);
  EXPECT_EQ(written[0].path, dir / "split" / "Painted_metal" / "coverage.exr");
  EXPECT_EQ(written[4].path, dir / "split" / "wood" / "position.exr");
  for (int material = 0; material < 2; ++material) {
    EXPECT_EQ(split.parts[material].material, material);
    EXPECT_EQ(split.parts[material].triangles, 64u);
    GeometryBake alone = bake_geometry(std::make_shared<const Model>(two_materials(material)), nullptr, nullptr,
                                       settings_for(maps));
    const fs::path ref = dir / std::to_string(material);
    write_to(alone, ref);
    for (const char* file : {"coverage.exr", "position.exr", "normal-object.png"})
      EXPECT_TRUE(bytes_of(dir / "split" / split.parts[material].set / file) == bytes_of(ref / file))
          << split.parts[material].set << "/" << file;
    // The two sets cover different texels: neither is the whole board.
    EXPECT_LT(split.parts[material].result.raster.covered_texels, 0.7 * 48 * 48);
  }
}

TEST(TextureSets, UdimAndMaterialsCombineAndTheReportListsEveryPart) {
  const fs::path dir = test::temp_dir("texture_sets_udim");
  Model m = three_tiles();
  m.materials.resize(1);
  m.materials[0].name = "skin";
  m.objects[0].materials.assign(m.objects[0].triangles.size(), 0);  // "ab": skin; "c": no material
  BakeLayout layout;
  layout.udim = true;
  layout.split_by = SplitBy::Material;
  GeometryBake b = bake_geometry(std::make_shared<const Model>(m), nullptr, nullptr,
                                 settings_for({MapKind::Position}, 32), layout);
  ASSERT_EQ(b.parts.size(), 3u);
  OutputOptions out;
  out.dir = dir;
  out.report = dir / "report.json";
  std::vector<WrittenFile> written = write_outputs(b, out);
  ASSERT_EQ(written.size(), 4u);
  EXPECT_EQ(written[0].path, dir / "skin" / "position.1001.exr");
  EXPECT_EQ(written[1].path, dir / "skin" / "position.1002.exr");
  EXPECT_EQ(written[2].path, dir / "default" / "position.1011.exr");
  nlohmann::json report = nlohmann::json::parse(bytes_of(dir / "report.json"));
  EXPECT_EQ(report["udim"], true);
  EXPECT_EQ(report["split_by"], "material");
  ASSERT_EQ(report["parts"].size(), 3u);
  EXPECT_EQ(report["parts"][1]["set"], "skin");
  EXPECT_EQ(report["parts"][1]["material"], "skin");
  EXPECT_EQ(report["parts"][1]["tile"], 1002);
  EXPECT_EQ(report["parts"][2]["set"], "default");
  EXPECT_TRUE(report["parts"][2]["material"].is_null());
  EXPECT_EQ(report["parts"][2]["triangles"], 128);
  EXPECT_EQ(report["parts"][2]["maps"][0]["name"], "position");
  EXPECT_EQ(report["parts"][2]["maps"][0]["file"], "default/position.1011");
  EXPECT_GT(report["parts"][2]["raster"]["covered_texels"].get<int>(), 100);
  // No glTF for UDIM tiles.
  out.gltf = dir / "x.glb";
  EXPECT_THROW(write_outputs(b, out), Error);
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
}

TEST(TextureSets, TheGltfAttachesEachSetToItsMaterial) {
  const fs::path dir = test::temp_dir("texture_sets_gltf");
  Model m = two_materials();
  for (size_t t = 0; t < 8; ++t) m.objects[0].materials[t] = kNoMaterial;  // the first row: `default`
  BakeSettings s = settings_for({MapKind::Ao, MapKind::Normal}, 32);
  s.occlusion.samples = 4;
  BakeLayout layout;
  layout.split_by = SplitBy::Material;
  auto low = std::make_shared<const Model>(m);
  GeometryBake b = bake_geometry(low, low, nullptr, s, layout);
  ASSERT_EQ(b.parts.size(), 3u);
  OutputOptions out;
  out.dir = dir;
  out.gltf = dir / "board.gltf";
  write_outputs(b, out);
  const Model back = load_mesh(dir / "board.gltf");
  ASSERT_EQ(back.materials.size(), 3u);  // the two, and the writer's default for the first row
  const char* sets[] = {"Painted_metal", "wood", "default"};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.materials[i].occlusion_texture.uri, std::string(sets[i]) + "/ao.png") << i;
    EXPECT_EQ(back.materials[i].normal_texture.uri, std::string(sets[i]) + "/normal.png") << i;
  }
  // The glTF's tangents are the frame the normal maps were baked in: the whole object's
  // MikkTSpace, not each set's (they differ at the vertices where the materials meet).
  const Object& o = back.objects[0];
  ASSERT_FALSE(o.tangents.empty());
  Model whole = m;
  compute_tangents(whole.objects[0], 0);
  size_t differ = 0;
  for (int material = 0; material < 2; ++material) {
    Model alone = two_materials(material);
    compute_tangents(alone.objects[0], 0);
    for (size_t t = 0, k = 0; t < whole.objects[0].triangles.size(); ++t) {
      if (whole.objects[0].materials[t] != material) continue;
      for (int c = 0; c < 3; ++c) {
        const Vec4 a = whole.objects[0].tangents.at(t, c), b4 = alone.objects[0].tangents.at(k, c);
        differ += std::abs(a.x - b4.x) + std::abs(a.y - b4.y) + std::abs(a.z - b4.z) > 1e-6;
      }
      ++k;
    }
  }
  EXPECT_GT(differ, 0u);  // so the choice matters; and the bake used the whole object's frame:
  BakeSettings plain = s;
  plain.maps = {MapKind::Normal};
  GeometryBake framed = bake_geometry(std::make_shared<const Model>(whole), low, nullptr, plain, layout);
  GeometryBake split = bake_geometry(low, low, nullptr, plain, layout);
  for (size_t i = 0; i < 3; ++i)
    EXPECT_EQ(split.parts[i].result.maps[0].image.pixels, framed.parts[i].result.maps[0].image.pixels) << sets[i];
}

TEST(TextureSets, NamesAreSanitizedAndMadeUnique) {
  EXPECT_EQ(sanitize_set_name("Wood/Dark oak:1"), "Wood_Dark_oak_1");
  EXPECT_EQ(sanitize_set_name(""), "material");
  EXPECT_EQ(sanitize_set_name(".."), "_.");
  EXPECT_EQ(sanitize_set_name("b\xc3\xa4r"), "b__r");
  EXPECT_EQ(sanitize_set_name("con"), "con_");
  EXPECT_EQ(sanitize_set_name("LPT1.paint"), "LPT1_.paint");
  EXPECT_EQ(sanitize_set_name(std::string(100, 'x')).size(), 64u);
  EXPECT_EQ(set_directory_names({"Wood", "wood", "", "", "default", "default", "a b", "a_b"}),
            (std::vector<std::string>{"Wood", "wood_2", "material", "material_2", "default", "default_2", "a_b",
                                      "a_b_2"}));

  // Materials without triangles make no set; triangles without a material go to `default`,
  // after every material (so a material named "default" keeps the name).
  Model m = three_tiles();
  m.materials.resize(3);
  m.materials[0].name = "unused";
  m.materials[1].name = "default";
  m.materials[2].name = "";
  m.objects[0].materials.assign(m.objects[0].triangles.size(), 2);
  m.objects[0].materials[0] = 1;
  m.objects[0].materials[1] = 7;  // past the materials: none
  std::vector<TextureSet> sets = material_sets(m);
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0].name, "default");
  EXPECT_EQ(sets[0].material, 1);
  EXPECT_EQ(sets[0].triangles, 1u);
  EXPECT_EQ(sets[1].name, "material");
  EXPECT_EQ(sets[1].triangles, 254u);
  EXPECT_EQ(sets[2].name, "default_2");
  EXPECT_EQ(sets[2].material, kNoMaterial);
  EXPECT_EQ(sets[2].triangles, 1u + 128u);  // and every triangle of object "c"
}

}  // namespace
}  // namespace kiln
