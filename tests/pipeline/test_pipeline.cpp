// The pipeline layer (kiln/pipeline): the CLI only calls it, so the library gives the CLI's bytes;
// cancelling writes nothing; light maps take the padding mode; a model built in memory bakes like
// a loaded one.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "kiln/mesh/io.h"
#include "kiln/pipeline/pipeline.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), {}};
}

// Every file of `a` is in `b` with the same bytes, and the other way round.
void expect_same_files(const std::filesystem::path& a, const std::filesystem::path& b) {
  size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(a)) {
    ++n;
    std::filesystem::path other = b / e.path().filename();
    ASSERT_TRUE(std::filesystem::exists(other)) << other;
    EXPECT_TRUE(bytes_of(e.path()) == bytes_of(other)) << e.path().filename() << " differs";
  }
  EXPECT_EQ(n, size_t(std::distance(std::filesystem::directory_iterator(b), {})));
  EXPECT_GT(n, 0u);
}

const std::filesystem::path kLow = test::data_dir() / "golden" / "bunny_low.obj";
const std::filesystem::path kHigh = test::data_dir() / "meshes" / "stanford-bunny.obj";

TEST(Pipeline, GeometryBakeGivesTheCliBytes) {
  auto dir = test::temp_dir("pipeline_geometry");
  auto r = test::run_kiln("bake --low " + test::shell_quote(kLow) + " --high " + test::shell_quote(kHigh) +
                          " --maps normal,ao,position,curvature --size 64 --samples 16 --extrusion 0.005 "
                          "--max-distance 0.01 --out " + test::shell_quote(dir / "cli") + " --out-gltf " +
                          test::shell_quote(dir / "cli" / "baked.glb") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  BakeSettings s;
  s.maps = parse_maps("normal,ao,position,curvature");
  s.width = s.height = 64;
  s.occlusion.samples = 16;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.005;
  s.rays.max_distance = 0.01;
  s.rays.relative = true;  // what the CLI sets when --front/--back are not given (unused here)
  GeometryBake b = bake_geometry_files(kLow, kHigh, {}, s);
  OutputOptions out;
  out.dir = dir / "api";
  out.gltf = dir / "api" / "baked.glb";
  std::vector<WrittenFile> written = write_outputs(b, out);
  ASSERT_EQ(written.size(), 5u);  // four maps and the glTF
  EXPECT_EQ(written[0].path, dir / "api" / "normal.png");
  expect_same_files(dir / "cli", dir / "api");
}

// bake_geometry_files reads the high mesh while the low rasterizes. What the run reports must not
// show it: the high's load warnings are kept, the settings as run point at the high, and a high
// that fails to load is the error even when the bake would also have refused its settings (as
// when the meshes were read one after the other).
TEST(Pipeline, TheHighMeshReadDuringRasterizationIsReportedAsBefore) {
  auto dir = test::temp_dir("pipeline_high_overlap");
  Model square = test::unit_square(3, 4);
  save_obj(square, dir / "low.obj");
  const std::string high_text = "mtllib missing.mtl\nv 0 0 -0.001\nv 1 0 -0.001\nv 0 1 -0.001\nv 1 1 -0.001\n"
                                "f 1 2 3\nf 2 4 3\n";
  test::write_file(dir / "high.obj", high_text);
  BakeSettings s;
  s.maps = {MapKind::Normal};
  s.width = s.height = 32;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.01;
  s.rays.max_distance = 0.02;
  GeometryBake b = bake_geometry_files(dir / "low.obj", dir / "high.obj", {}, s);
  ASSERT_TRUE(b.high);
  EXPECT_EQ(b.settings.high, b.high.get());
  EXPECT_FALSE(b.settings.await_high);
  EXPECT_EQ(b.result.missed_texels, 0u);
  bool warned = false;
  for (const std::string& w : b.warnings) warned = warned || w.find("missing.mtl") != std::string::npos;
  EXPECT_TRUE(warned);

  test::write_file(dir / "bad_high.obj", "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n");
  auto expect_high_error = [&](const BakeSettings& settings) {
    try {
      bake_geometry_files(dir / "low.obj", dir / "bad_high.obj", {}, settings);
      ADD_FAILURE() << "baked from a high with a NaN vertex";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad_high.obj"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
    }
  };
  expect_high_error(s);
  BakeSettings refused = s;
  refused.occlusion.samples = 0;  // refused by the bake before it rasterizes
  expect_high_error(refused);
}

// A floor lit by a point light, with TEXCOORD_1 generated (the pipeline's choice).
// uv_scale shrinks UV set 0 into the lower-left corner of the image.
std::filesystem::path light_scene(const std::filesystem::path& dir, double uv_scale = 1) {
  Model floor = test::unit_square(3, 4);
  for (Vec2& uv : floor.objects[0].uvs[0].values) uv = uv * uv_scale;
  save_obj(floor, dir / "floor.obj");
  return test::write_file(dir / "s.json", R"({"objects": [{"file": "floor.obj", "name": "floor"}],
    "lights": [{"type": "point", "name": "bulb", "intensity": 20, "position": [0.3, 0.6, 0.5]}]})");
}

TEST(Pipeline, LightBakeGivesTheCliBytes) {
  auto dir = test::temp_dir("pipeline_light");
  auto scene = light_scene(dir);
  auto r = test::run_kiln("bake --scene " + test::shell_quote(scene) +
                          " --maps irradiance,lightmap --size 32 --samples 8 --out " + test::shell_quote(dir / "cli") +
                          " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  LightBakeSettings s;
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = 32;
  s.samples = 8;
  s.max_samples = 1024;  // kiln bake's --max-samples default
  LightBake b = bake_scene(load_scene_or_mesh(scene, {}, {}), s);
  EXPECT_TRUE(b.uvs.generated);
  OutputOptions out;
  out.dir = dir / "api";
  write_outputs(b, out);
  EXPECT_TRUE(std::filesystem::exists(dir / "api" / "lightmap-uvs.glb"));
  expect_same_files(dir / "cli", dir / "api");
}

TEST(Pipeline, ACallbackReturningFalseCancelsAndNothingIsWritten) {
  auto dir = test::temp_dir("pipeline_cancel");
  BakeSettings s;
  s.maps = {MapKind::Ao};
  s.width = s.height = 64;
  int calls = 0;
  std::string stopped_at;
  s.progress = cancellable([&](std::string_view stage, double) {
    stopped_at = std::string(stage);
    return ++calls < 2;  // the second report stops the run
  });
  EXPECT_THROW(bake_geometry_files(kLow, {}, {}, s), Cancelled);
  EXPECT_EQ(calls, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));

  LightBakeSettings l;
  l.width = l.height = 16;
  l.progress = cancellable([](std::string_view, double) { return false; });
  EXPECT_THROW(bake_scene(load_scene_or_mesh(light_scene(dir), {}, {}), l), Cancelled);
  // A cancelled run is an Error too, so callers that catch kiln::Error stop cleanly.
  try {
    bake_geometry_files(kLow, {}, {}, s);
    ADD_FAILURE() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "cancelled");
  }
}

TEST(Pipeline, PaddingModeAppliesToLightMaps) {
  auto dir = test::temp_dir("pipeline_padding");
  auto scene = light_scene(dir, 0.5);
  auto bake_with = [&](const std::string& mode) {
    auto r = test::run_kiln("bake --scene " + test::shell_quote(scene) + " --maps irradiance --size 32 --samples 4 --uv-set 0 " +
                            "--padding 2 --padding-mode " + mode + " --quiet --out " + test::shell_quote(dir / mode));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_image(dir / mode / "irradiance.exr");
  };
  auto zeros = [](const Image& img) {
    size_t n = 0;
    for (size_t t = 0; t < img.pixels.size(); t += 3) n += img.pixels[t] == 0 && img.pixels[t + 1] == 0;
    return n;
  };
  Image flood = bake_with("flood"), push_pull = bake_with("push-pull");
  // Three quarters of the image lie beyond 2 texels of padding; push-pull fills them all.
  EXPECT_GT(zeros(flood), 0u);
  EXPECT_EQ(zeros(push_pull), 0u);
}

TEST(Pipeline, AModelBuiltInMemoryBakesLikeTheSameModelLoaded) {
  auto dir = test::temp_dir("pipeline_memory");
  Model square = test::unit_square(4, 7);
  save_obj(square, dir / "square.obj");
  BakeSettings s;
  s.maps = {MapKind::Position, MapKind::Ao};
  s.width = s.height = 32;
  s.occlusion.samples = 8;
  GeometryBake a = bake_geometry(std::make_shared<const Model>(square), nullptr, nullptr, s);
  GeometryBake b = bake_geometry_files(dir / "square.obj", {}, {}, s);
  ASSERT_EQ(a.result.maps.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const auto& pa = a.result.maps[i].image.pixels;
    const auto& pb = b.result.maps[i].image.pixels;
    ASSERT_EQ(pa.size(), pb.size());
    double worst = 0;
    for (size_t k = 0; k < pa.size(); ++k) worst = std::max(worst, double(std::abs(pa[k] - pb[k])));
    EXPECT_LT(worst, 1e-6) << a.result.maps[i].name;  // OBJ keeps 6+ significant digits
  }
}

TEST(Pipeline, MergedModelsKeepEveryObjectAndShiftMaterials) {
  Model a = test::unit_square(1, 1), b = test::unit_square(1, 2);
  a.materials.resize(2);
  b.materials.resize(1);
  b.materials[0].name = "b0";
  b.objects[0].materials.assign(b.objects[0].triangles.size(), 0);
  Model all = merge_models({a, b});
  ASSERT_EQ(all.objects.size(), 2u);
  ASSERT_EQ(all.materials.size(), 3u);
  EXPECT_EQ(all.materials[2].name, "b0");
  for (int32_t m : all.objects[1].materials) EXPECT_EQ(m, 2);
}

TEST(Pipeline, ParamReportHasTheCliFields) {
  Model m = load_mesh(test::data_dir() / "meshes" / "suzanne.obj");
  ParamOptions o;
  o.atlas.width = o.atlas.height = 256;
  ParamResult r = parametrize(m, o);
  EXPECT_GT(r.atlas.charts, 1u);
  EXPECT_TRUE(m.objects[0].has_uvs(0));
  std::string j = param_report_json(r, o, m, {"suzanne.obj"});
  for (const char* key : {"\"charts\"", "\"utilization\"", "\"stretch_l2\"", "\"seconds\""})
    EXPECT_NE(j.find(key), std::string::npos) << key;
  o.method = "no-such-method";
  EXPECT_THROW(parametrize(m, o), Error);
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// README's "Use as a library" shows the example files verbatim: the code the tests run.
TEST(Readme, LibraryExamplesAreTheFilesTheTestsRun) {
  const std::filesystem::path root = test::data_dir().parent_path().parent_path();
  const std::string readme = bytes_of(root / "README.md");
  for (const char* file : {"examples/cpp/main.cpp", "examples/python/bake_example.py"}) {
    const std::string marker = std::string("<!-- file: ") + file + " -->\n";
    size_t at = readme.find(marker);
    ASSERT_NE(at, std::string::npos) << "README has no " << marker;
    size_t open = readme.find('\n', at + marker.size());  // the ``` line
    size_t close = readme.find("\n```\n", open);
    ASSERT_NE(close, std::string::npos) << file;
    EXPECT_EQ(readme.substr(open + 1, close + 1 - (open + 1)), bytes_of(root / file))
        << "README's copy of " << file << " differs from the file";
  }
}

}  // namespace
}  // namespace kiln
