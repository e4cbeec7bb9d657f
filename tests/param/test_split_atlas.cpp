// Topology by position in the atlas (issue 14): a mesh whose vertices are split at every corner,
// as exporters split them at UV seams and hard edges, segments, grows, merges and measures
// exactly as its welded original. Hard edges and material boundaries still cut; a surface stored
// twice at the same positions (a double-sided card) keeps each copy's own charts.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

Model without_uvs(Model m) {
  for (Object& o : m.objects) o.uvs.clear(), o.normals = {};
  return m;
}

// Every output of the two atlases is the same: charts, metrics, and each corner's UV bit for bit.
void expect_same_atlas(const Model& a, const AtlasReport& ra, const Model& b, const AtlasReport& rb) {
  EXPECT_EQ(ra.charts, rb.charts);
  EXPECT_EQ(ra.width, rb.width);
  EXPECT_EQ(ra.merged_charts, rb.merged_charts);
  EXPECT_EQ(ra.split_charts, rb.split_charts);
  EXPECT_EQ(ra.nonmanifold_edges, rb.nonmanifold_edges);
  EXPECT_EQ(ra.metrics.utilization, rb.metrics.utilization);
  EXPECT_EQ(ra.metrics.seam_ratio, rb.metrics.seam_ratio);
  EXPECT_EQ(ra.metrics.stretch_l2, rb.metrics.stretch_l2);
  EXPECT_EQ(ra.metrics.stretch_linf, rb.metrics.stretch_linf);
  EXPECT_EQ(ra.metrics.overlaps, rb.metrics.overlaps);
  EXPECT_EQ(ra.chart_of_triangle, rb.chart_of_triangle);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t oi = 0; oi < a.objects.size(); ++oi) {
    const Object &x = a.objects[oi], &y = b.objects[oi];
    ASSERT_EQ(x.triangles.size(), y.triangles.size());
    size_t differ = 0;
    for (size_t t = 0; t < x.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) differ += !(x.uvs[0].at(t, c) == y.uvs[0].at(t, c));
    EXPECT_EQ(differ, 0u) << "object " << oi;
  }
}

class SplitAtlas : public testing::TestWithParam<const char*> {};

TEST_P(SplitAtlas, SplitEveryCornerGivesTheWeldedAtlas) {
  Model welded = without_uvs(load_mesh(test::data_dir() / "meshes" / (std::string(GetParam()) + ".obj")));
  Model split = test::split_every_corner(welded);
  ASSERT_GT(split.objects[0].positions.size(), welded.objects[0].positions.size());
  AtlasReport rw = build_atlas(welded, {}), rs = build_atlas(split, {});
  EXPECT_LT(rs.charts, welded.objects[0].triangles.size() / 20);  // not a chart per triangle
  EXPECT_GT(rs.metrics.seam_ratio, 0.0);
  expect_same_atlas(split, rs, welded, rw);
}

INSTANTIATE_TEST_SUITE_P(Meshes, SplitAtlas, testing::Values("spot", "fandisk"));

// Smooth normals that agree across the split (a UV seam) do not cut; normals that differ there
// (a hard edge) do, as before welding. A plane in one chart, then with a hard crease along x = 0.5.
TEST(SplitAtlasNormals, UvSeamsJoinHardEdgesCut) {
  Model plane = without_uvs(test::unit_square(8, 5));
  Object& o = plane.objects[0];
  o.normals.values.assign(o.positions.size(), Vec3{0, 0, 1});
  for (const auto& t : o.triangles)
    for (uint32_t v : t) o.normals.index.push_back(v);
  Model split = test::split_every_corner(plane);
  Model smooth = split;
  EXPECT_EQ(build_atlas(smooth, {}).charts, 1u);

  // Per corner: a normal tilted one way in the left four columns of cells (two triangles per cell,
  // row by row) and the other way in the right four, so the edges between them are hard.
  Model hard = split;
  Object& h = hard.objects[0];
  h.normals = {};
  for (size_t t = 0; t < h.triangles.size(); ++t) {
    const bool left = (t / 2) % 8 < 4;
    for (int c = 0; c < 3; ++c) {
      h.normals.index.push_back(uint32_t(h.normals.values.size()));
      h.normals.values.push_back(normalize(Vec3{left ? -0.2 : 0.2, 0, 1}));
    }
  }
  AtlasReport r = build_atlas(hard, {});
  EXPECT_EQ(r.charts, 2u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

// A double-sided card stored as two copies at the same positions (the second wound the other
// way): welded, its inner edges have four sides, but each copy still joins its own, so each side
// is charted as the card alone is, not a chart per triangle, and no chart mixes the sides.
TEST(SplitAtlasNormals, SurfaceStoredTwiceKeepsEachCopysCharts) {
  Model single = without_uvs(test::unit_square(6, 9));
  Model m = single;
  Object& o = m.objects[0];
  const uint32_t base = uint32_t(o.positions.size());
  const size_t n = o.triangles.size();
  for (uint32_t v = 0; v < base; ++v) o.positions.push_back(o.positions[v]);
  for (size_t t = 0; t < n; ++t) {
    const auto& tri = o.triangles[t];
    o.triangles.push_back({tri[0] + base, tri[2] + base, tri[1] + base});
  }
  const AtlasReport one = build_atlas(single, {}), r = build_atlas(m, {});
  EXPECT_EQ(one.charts, 1u);
  // Packing may split the few large charts to fill the square better: at most a few pieces.
  EXPECT_GE(r.charts, 2u);
  EXPECT_LE(r.charts, 8u);
  EXPECT_EQ(r.split_charts, 0u);  // both sides flattened as one chart each
  EXPECT_GT(r.nonmanifold_edges, 0u);  // of the welded surface
  for (size_t t = 0; t < n; ++t) EXPECT_NE(r.chart_of_triangle[0][t], r.chart_of_triangle[0][n + t]) << t;
  EXPECT_EQ(r.metrics.flipped, 0u);
  EXPECT_EQ(r.metrics.overlaps, 0u);
}

// Blender's Suzanne (split at every UV seam by the exporter, normals in the file): its atlas is the
// atlas of the same triangles welded.
TEST(SplitAtlasNormals, BlendersSuzanneAtlasIsTheWeldedOne) {
  const fs::path file = test::data_dir() / "blender" / "suzanne.glb";
  if (!fs::exists(file)) GTEST_SKIP() << file << " not present";
  Model split = load_mesh(file);
  Model welded = test::weld_every_position(split);
  ASSERT_LT(welded.objects[0].positions.size(), split.objects[0].positions.size());
  AtlasOptions options;
  options.reparam = true;
  AtlasReport rs = build_atlas(split, options), rw = build_atlas(welded, options);
  expect_same_atlas(split, rs, welded, rw);
  EXPECT_LT(rs.charts, 200u);  // 3936 triangles
}

// Through `kiln param`: a fully split OBJ without normals (computed on load, per welded vertex)
// reports what its welded original reports.
TEST(SplitAtlasCli, SplitObjReportsTheWeldedAtlas) {
  fs::path dir = test::temp_dir("param-split");
  Model welded = without_uvs(load_mesh(test::data_dir() / "meshes" / "spot.obj"));
  save_obj(welded, dir / "welded.obj");
  save_obj(test::split_every_corner(welded), dir / "split.obj");
  auto report = [&](const char* name) {
    test::Run r = test::run_kiln("param " + test::shell_quote(dir / (std::string(name) + ".obj")) + " -o " +
                                 test::shell_quote(dir / (std::string(name) + "_out.obj")) + " --report " +
                                 test::shell_quote(dir / (std::string(name) + ".json")) + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ifstream f(dir / (std::string(name) + ".json"));
    return nlohmann::json::parse(f);
  };
  nlohmann::json w = report("welded"), s = report("split");
  EXPECT_EQ(s["charts"], w["charts"]);
  EXPECT_EQ(s["utilization"], w["utilization"]);
  EXPECT_EQ(s["seam_ratio"], w["seam_ratio"]);
  EXPECT_EQ(s["stretch_l2"], w["stretch_l2"]);
  EXPECT_LT(s["charts"].get<int>(), 100);
  EXPECT_GT(s["seam_ratio"].get<double>(), 0.0);
}

}  // namespace
}  // namespace kiln
