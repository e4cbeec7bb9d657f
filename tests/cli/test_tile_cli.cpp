// kiln bake --tile I/N and kiln merge (kiln/pipeline/tiles.h) through the command line, each tile
// its own process: the merged files are the untiled bake's bytes, a tile's data is the same
// whatever order and thread count bakes it, and a merge refuses incomplete or mixed tiles.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>
#include <tuple>

#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) { return test::shell_quote(p); }

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), {}};
}

const fs::path kLow = test::data_dir() / "golden" / "bunny_low.obj";
const fs::path kHigh = test::data_dir() / "meshes" / "stanford-bunny.obj";

// Normal, AO, height (automatic range) and curvature (automatic scale) of the bunny, with
// padding and seam stitching, so every whole-image step runs at merge.
std::string bake_args(const fs::path& out, const fs::path& low = kLow, int samples = 8) {
  return "bake --low " + q(low) + " --high " + q(kHigh) +
         " --maps normal,ao,height,curvature,coverage --size 128 --samples " + std::to_string(samples) +
         " --stitch-seams 4 --extrusion 0.01 --max-distance 0.02 --out " + q(out) + " --report " +
         q(out / "report.json") + " --quiet";
}

// The map files (not the report, not tiles/) of a bake directory, by name.
std::map<std::string, std::string> map_files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "report.json") files[e.path().filename()] = bytes_of(e.path());
  return files;
}

// The report without what a rerun changes (seconds, rays per second) and what only a merge adds
// ("tiles"); RMS error estimates (combined from the tiles' to rounding) compared separately.
nlohmann::json stable(nlohmann::json j, std::vector<double>* errors = nullptr) {
  j.erase("tiles");
  if (j.is_object() && j.contains("raster")) j["raster"].erase("seconds");
  if (j.contains("primary_rays")) j["primary_rays"].erase("seconds"), j["primary_rays"].erase("scene_seconds");
  for (auto& m : j["maps"]) {
    m.erase("seconds"), m.erase("rays_per_second");
    if (errors) errors->push_back(m["rms_error_estimate"]);
    m.erase("rms_error_estimate");
    if (m.contains("convergence"))
      for (auto& p : m["convergence"]) {
        if (errors) errors->push_back(p[1]);
        p.erase(1);
      }
  }
  return j;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(bytes_of(p)); }

void bake_tiles(const fs::path& out, const std::vector<int>& order, int n, const fs::path& low = kLow) {
  for (size_t k = 0; k < order.size(); ++k) {
    const std::string tile = std::to_string(order[k]) + "/" + std::to_string(n);
    test::Run r = test::run_kiln(bake_args(out, low) + " --tile " + tile + " --threads " + std::to_string(1 + k % 2));
    ASSERT_EQ(r.exit_code, 0) << tile << ": " << r.err;
  }
}

TEST(TileCli, MergedTilesAreTheUntiledBakesBytes) {
  const fs::path dir = test::temp_dir("tile_merge");
  test::Run r = test::run_kiln(bake_args(dir / "whole"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto whole = map_files(dir / "whole");
  ASSERT_EQ(whole.size(), 5u);
  std::vector<double> whole_errors;
  const nlohmann::json whole_report = stable(read_json(dir / "whole" / "report.json"), &whole_errors);

  for (int n : {3, 7}) {
    const fs::path out = dir / ("tiles" + std::to_string(n));
    std::vector<int> order;
    for (int i = n - 1; i >= 0; --i) order.push_back(i);  // last tile first
    bake_tiles(out, order, n);
    EXPECT_FALSE(fs::exists(out / "report.json"));  // tiles write only under tiles/
    r = test::run_kiln("merge " + q(out));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto merged = map_files(out);
    ASSERT_EQ(merged.size(), whole.size()) << n << " tiles";
    for (const auto& [name, bytes] : whole) {
      ASSERT_TRUE(merged.count(name)) << name;
      EXPECT_TRUE(merged.at(name) == bytes) << name << " differs after merging " << n << " tiles";
    }
    const nlohmann::json report = read_json(out / "report.json");
    std::vector<double> errors;
    EXPECT_EQ(stable(report, &errors), whole_report) << n << " tiles";
    ASSERT_EQ(errors.size(), whole_errors.size());
    for (size_t i = 0; i < errors.size(); ++i) EXPECT_NEAR(errors[i], whole_errors[i], 1e-12 * (1 + whole_errors[i]));
    // The merged report gives each tile's rays, which sum to the bake's.
    ASSERT_EQ(report["tiles"]["per_tile"].size(), size_t(n));
    size_t rays = 0;
    for (const auto& t : report["tiles"]["per_tile"]) rays += t["rays"].get<size_t>();
    EXPECT_EQ(rays, report["tiles"]["rays"].get<size_t>());
    size_t bake_rays = report["primary_rays"]["rays"];
    for (const auto& m : report["maps"])
      if (!m.contains("shared_with")) bake_rays += m["rays"].get<size_t>();
    EXPECT_EQ(rays, bake_rays);
  }
}

// Every other geometry map tiles too, supersampled: each tile rasterizes only its rows, with
// the whole image's sample points, and samples each texel with its own sequence.
TEST(TileCli, EveryGeometryMapMergesToTheUntiledBytes) {
  const fs::path dir = test::temp_dir("tile_every_map");
  // From the high (supersampled), and on the low itself (the surface patterns: reaction-diffusion
  // is simulated on the surface the samples land on, here the low).
  const std::string high = "bake --low " + q(kLow) + " --high " + q(kHigh) +
                           " --maps position,normal-object,bent-normal,thickness,miss,id,solid,color"
                           " --size 96 --supersample 2 --samples 8 --padding 3 --extrusion 0.01 --max-distance 0.02"
                           " --solid marble --solid-frequency 30 --quiet --out ";
  const std::string low = "bake --low " + q(kLow) + " --maps solid,reaction-diffusion,id --size 64 --solid cells"
                          " --rd-scale 0.15 --quiet --out ";
  for (const auto& [name, args, count] : {std::tuple{"high", high, size_t(8)}, std::tuple{"low", low, size_t(3)}}) {
    SCOPED_TRACE(name);
    const fs::path whole = dir / name / "whole", tiled = dir / name / "tiled";
    test::Run r = test::run_kiln(args + q(whole));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (int i : {1, 3, 0, 2}) {
      r = test::run_kiln(args + q(tiled) + " --tile " + std::to_string(i) + "/4");
      ASSERT_EQ(r.exit_code, 0) << i << ": " << r.err;
    }
    r = test::run_kiln("merge " + q(tiled));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto a = map_files(whole), b = map_files(tiled);
    EXPECT_EQ(a.size(), count);
    for (const auto& [file, bytes] : a) {
      ASSERT_TRUE(b.count(file)) << file;
      EXPECT_TRUE(b.at(file) == bytes) << file << " differs after merging";
    }
  }
}

TEST(TileCli, ATileIsTheSameBytesWhateverBakesIt) {
  const fs::path dir = test::temp_dir("tile_same");
  bake_tiles(dir / "a", {1}, 3);
  test::Run r = test::run_kiln(bake_args(dir / "b") + " --tile 1/3 --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  bake_tiles(dir / "b", {0}, 3);
  EXPECT_TRUE(bytes_of(dir / "a" / "tiles" / "tile-1-of-3.bin") == bytes_of(dir / "b" / "tiles" / "tile-1-of-3.bin"));
  nlohmann::json a = read_json(dir / "a" / "tiles" / "tile-1-of-3.json"), b = read_json(dir / "b" / "tiles" / "tile-1-of-3.json");
  for (auto* j : {&a, &b}) {
    (*j)["report"].erase("seconds");
    (*j)["result"].erase("seconds");
    (*j)["outputs"].erase("report");  // under each directory
    j->erase("settings_hash");        // which hashes the outputs too
    for (auto& m : (*j)["result"]["maps"]) m["stats"].erase("seconds");
  }
  EXPECT_EQ(a, b);
}

// What a refused merge leaves: the tiles only.
void expect_nothing_written(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename(), "tiles") << e.path();
}

TEST(TileCli, MergeRefusesMissingDuplicatedAndMismatchingTiles) {
  const fs::path dir = test::temp_dir("tile_refuse");
  const fs::path out = dir / "out";
  bake_tiles(out, {0, 1, 2}, 3);
  const fs::path tiles = out / "tiles";

  fs::rename(tiles / "tile-1-of-3.json", dir / "kept.json");
  test::Run r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 1 of 3: missing"), std::string::npos) << r.err;
  expect_nothing_written(out);
  fs::rename(dir / "kept.json", tiles / "tile-1-of-3.json");

  fs::copy_file(tiles / "tile-2-of-3.json", tiles / "copy-of-tile-2.json");
  r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 2: claimed by two manifests"), std::string::npos) << r.err;
  expect_nothing_written(out);
  fs::remove(tiles / "copy-of-tile-2.json");

  r = test::run_kiln(bake_args(out, kLow, 4) + " --tile 2/3");  // other --samples
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 2 ("), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("other settings than tile 0"), std::string::npos) << r.err;
  expect_nothing_written(out);

  // Another low mesh: the same triangles with one more comment line, so only its hash differs.
  const fs::path other = dir / "bunny_low.obj";
  test::write_file(other, "# another file\n" + bytes_of(kLow));
  bake_tiles(out, {2}, 3, other);
  r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 2 ("), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("another low"), std::string::npos) << r.err;
  expect_nothing_written(out);

  // The tile baked again from the original: the merge goes through.
  bake_tiles(out, {2}, 3);
  r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "normal.png"));

  // A data file that is not the one its manifest describes.
  test::write_file(tiles / "tile-0-of-3.bin", "garbage");
  r = test::run_kiln("merge " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 0 ("), std::string::npos) << r.err;
}

TEST(TileCli, BadTileArgumentsAreUsageErrors) {
  const fs::path dir = test::temp_dir("tile_usage");
  for (const char* tile : {"3/3", "0/0", "x", "1/", "/2", "-1/3", "1/200"}) {
    test::Run r = test::run_kiln(bake_args(dir / "out") + " --tile " + tile);
    EXPECT_EQ(r.exit_code, 2) << tile << ": " << r.err;
    EXPECT_NE(r.err.find("--tile"), std::string::npos) << r.err;
  }
  for (const char* flag : {" --target-rmse 0.01", " --target-error 0.01", " --udim", " --html p.html"}) {
    test::Run r = test::run_kiln(bake_args(dir / "out") + " --tile 0/2" + flag);
    EXPECT_EQ(r.exit_code, 2) << flag << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  test::Run r = test::run_kiln("merge " + q(dir / "nothing"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no tiles"), std::string::npos) << r.err;
}

// Light bakes tile too: Blender's crate scene (per object, directional and per-light maps, the
// error map, seams stitched) and a bare mesh under a uniform sky, each in 5 tiles baked in a
// shuffled order with 1 or 2 threads: the merged maps, and the generated lightmap UVs, are the
// untiled bake's bytes, and the report's figures are its figures.
TEST(TileCli, LightBakesMergeToTheUntiledBytes) {
  const fs::path dir = test::temp_dir("tile_light");
  const std::string crate = "bake --scene " + q(test::data_dir() / "blender" / "crate_scene.glb") +
                            " --maps irradiance,lightmap --size 48 --samples 8 --per-object --directional"
                            " --per-light --error-map --stitch-seams 2 --quiet";
  const std::string sky = "bake --low " + q(test::data_dir() / "meshes" / "spot.obj") +
                          " --env-color 0.5,0.6,0.7 --maps irradiance,lightmap --size 40 --samples 8 --quiet";
  for (const auto& [name, args] : {std::pair{"crate", crate}, std::pair{"sky", sky}}) {
    SCOPED_TRACE(name);
    const fs::path whole = dir / name / "whole", tiled = dir / name / "tiled";
    test::Run r = test::run_kiln(args + " --out " + q(whole) + " --report " + q(whole / "report.json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    int k = 0;
    for (int i : {3, 0, 4, 1, 2}) {
      r = test::run_kiln(args + " --out " + q(tiled) + " --report " + q(tiled / "report.json") + " --tile " +
                         std::to_string(i) + "/5 --threads " + std::to_string(1 + k++ % 2));
      ASSERT_EQ(r.exit_code, 0) << i << ": " << r.err;
    }
    EXPECT_FALSE(fs::exists(tiled / "irradiance.exr") || fs::exists(tiled / "lightmap.exr"));  // nothing before the merge
    r = test::run_kiln("merge " + q(tiled));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto a = map_files(whole), b = map_files(tiled);
    EXPECT_GE(a.size(), 2u);
    EXPECT_TRUE(a == b);
    nlohmann::json ra = read_json(whole / "report.json"), rb = read_json(tiled / "report.json");
    EXPECT_EQ(rb["tiles"]["count"], 5);
    for (auto* j : {&ra, &rb}) j->erase("tiles"), j->erase("seconds"), j->erase("rays_per_second");
    EXPECT_EQ(ra, rb);
  }
  // A missing light tile is refused by number, nothing written.
  const fs::path tiled = dir / "crate" / "tiled";
  fs::remove(tiled / "irradiance.exr");
  fs::rename(tiled / "tiles" / "tile-3-of-5.json", dir / "kept.json");
  test::Run r = test::run_kiln("merge " + q(tiled));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 3 of 5: missing"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tiled / "irradiance.exr"));
  // A geometry tile among light tiles is refused too.
  fs::rename(dir / "kept.json", tiled / "tiles" / "tile-3-of-5.json");
  r = test::run_kiln(bake_args(tiled) + " --tile 3/5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln("merge " + q(tiled));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tile 3 ("), std::string::npos) << r.err;
}

}  // namespace
}  // namespace kiln
