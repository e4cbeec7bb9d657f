// UV seams: detection on a cube with one chart per face (split, renumbered, or as Blender exports
// a sphere), measurement, stitching.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "kiln/mesh/io.h"
#include "kiln/mesh/validate.h"
#include "kiln/raster/dilate.h"
#include "kiln/raster/rasterize.h"
#include "kiln/raster/seams.h"
#include "test_support.h"

namespace kiln {
namespace {

// A unit cube, each face its own chart in a 3x2 grid of UV cells (a margin of 10% per cell).
Model cube() {
  Object o;
  o.name = "cube";
  for (int k = 0; k < 8; ++k) o.positions.push_back({double(k & 1), double((k >> 1) & 1), double((k >> 2) & 1)});
  // Faces as corner quads, counter-clockwise seen from outside.
  const uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  CornerAttribute<Vec2> uv;
  for (int f = 0; f < 6; ++f) {
    const double x0 = (f % 3 + 0.1) / 3, x1 = (f % 3 + 0.9) / 3, y0 = (f / 3 + 0.1) / 2, y1 = (f / 3 + 0.9) / 2;
    const uint32_t base = uint32_t(uv.values.size());
    uv.values.insert(uv.values.end(), {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
    const uint32_t (&q)[4] = faces[f];
    o.triangles.push_back({q[0], q[1], q[2]});
    o.triangles.push_back({q[0], q[2], q[3]});
    uv.index.insert(uv.index.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  o.uvs.push_back(uv);
  Model m;
  m.objects.push_back(o);
  return m;
}

// Bakes f(position) + noise into the cube's charts and pads them.
Image bake_noisy(const Model& m, int size, double noise, unsigned seed) {
  RasterOptions opt;
  opt.width = opt.height = size;
  GBuffer g = rasterize(m, opt);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-noise, noise);
  Image img(size, size, 2);
  std::vector<uint8_t> filled(size_t(size) * size, 0);
  const Object& o = m.objects[0];
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered()) continue;
      const Vec3 p = o.corner_position(s.triangle, 0) * double(s.b0()) + o.corner_position(s.triangle, 1) * double(s.b1) +
                     o.corner_position(s.triangle, 2) * double(s.b2);
      img.at(x, y)[0] = float(0.2 + 0.3 * p.x + 0.2 * p.y + 0.1 * p.z + d(rng));
      img.at(x, y)[1] = float(0.5 + d(rng));
      filled[size_t(y) * size + x] = 1;
    }
  dilate(img, filled, 4);
  return img;
}

TEST(Seams, CubeWithAChartPerFaceHasTwelveSeamEdges) {
  const Model m = cube();
  const std::vector<SeamEdge> seams = find_seams(m);
  EXPECT_EQ(seams.size(), 12u);  // the face diagonals share UVs: no seams
  for (const SeamEdge& e : seams) {
    EXPECT_FALSE(e.a0 == e.b0 && e.a1 == e.b1);
    // Every cube edge is a side of a face chart: horizontal or vertical in UV on both sides.
    EXPECT_TRUE(e.a0.x == e.a1.x || e.a0.y == e.a1.y);
    EXPECT_TRUE(e.b0.x == e.b1.x || e.b0.y == e.b1.y);
  }
  // Unwelded copies of the positions (one per corner) are welded by value: same seams.
  EXPECT_EQ(find_seams(test::split_every_corner(m)).size(), 12u);
}

bool same_seam(const SeamEdge& x, const SeamEdge& y) {
  return x.object == y.object && x.a0 == y.a0 && x.a1 == y.a1 && x.b0 == y.b0 && x.b1 == y.b1;
}

// Topology by position (issue 14): split at every corner, or with its vertices numbered in another
// order, the cube has the same seams in the same order and orientation, so stitching writes the
// same bytes.
TEST(Seams, SplitOrRenumberedVerticesGiveTheSameSeamsAndStitch) {
  const Model m = cube();
  Model renumbered = m;
  Object& r = renumbered.objects[0];
  std::vector<Vec3> reversed(r.positions.rbegin(), r.positions.rend());
  for (auto& t : r.triangles)
    for (uint32_t& v : t) v = uint32_t(r.positions.size() - 1 - v);
  r.positions = reversed;
  const std::vector<SeamEdge> seams = find_seams(m);
  ASSERT_EQ(seams.size(), 12u);
  for (const Model& other : {test::split_every_corner(m), renumbered}) {
    const std::vector<SeamEdge> o = find_seams(other);
    ASSERT_EQ(o.size(), seams.size());
    for (size_t i = 0; i < seams.size(); ++i) EXPECT_TRUE(same_seam(o[i], seams[i])) << "seam " << i;
    const Image before = bake_noisy(m, 96, 0.1, 5);
    Image a = before, b = before;
    const SeamStats sa = stitch_seams(a, seams, 10), sb = stitch_seams(b, o, 10);
    EXPECT_EQ(sa.mean, sb.mean);
    EXPECT_EQ(sa.samples, sb.samples);
    EXPECT_EQ(a.pixels, b.pixels);
  }
}

// Blender's export of a UV sphere (tests/data/blender, split at its seam by the exporter): the
// seam edges inspect() counts (kiln info, 78 in that directory's README) are the ones stitched.
TEST(Seams, BlendersUvSphereSeamsAreTheWeldedOnes) {
  const std::filesystem::path file = test::data_dir() / "blender" / "uv_sphere.glb";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Model split = load_mesh(file);
  const std::vector<SeamEdge> seams = find_seams(split);
  EXPECT_EQ(seams.size(), 78u);
  EXPECT_EQ(seams.size(), inspect(split).uv_seam_edges);
  const std::vector<SeamEdge> welded = find_seams(test::weld_every_position(split));
  ASSERT_EQ(welded.size(), seams.size());
  for (size_t i = 0; i < seams.size(); ++i) EXPECT_TRUE(same_seam(welded[i], seams[i])) << "seam " << i;
}

TEST(Seams, ConstantImageHasNoDiscontinuityAndOppositeChartsDifferFully) {
  const Model m = cube();
  const std::vector<SeamEdge> seams = find_seams(m);
  SeamStats st = measure_seams(Image(64, 64, 3, 0.4f), seams);
  EXPECT_EQ(st.edges, 12u);
  EXPECT_GT(st.samples, 12u * 2);
  EXPECT_LE(st.max, 1e-6);
  // Charts on the left half of the image 0, right half 1: the seams between halves differ by 1.
  Image halves(96, 64, 1);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 96; ++x) halves.at(x, y)[0] = x < 48 ? 0.0f : 1.0f;
  st = measure_seams(halves, seams);
  EXPECT_DOUBLE_EQ(st.max, 1.0);
  EXPECT_GT(st.mean, 0.0);
  EXPECT_LT(st.mean, 1.0);
}

TEST(Seams, StitchingReducesTheDiscontinuityAndTouchesOnlySeamTexels) {
  const Model m = cube();
  const std::vector<SeamEdge> seams = find_seams(m);
  const Image before = bake_noisy(m, 128, 0.1, 3);
  const SeamStats st0 = measure_seams(before, seams);
  ASSERT_GT(st0.mean, 0.02);
  Image after = before;
  const SeamStats st1 = stitch_seams(after, seams, 30);
  EXPECT_LT(st1.mean, 0.2 * st0.mean) << st0.mean << " -> " << st1.mean;
  EXPECT_LT(st1.max, 0.5 * st0.max) << st0.max << " -> " << st1.max;
  const SeamStats again = measure_seams(after, seams);
  EXPECT_DOUBLE_EQ(again.mean, st1.mean);
  // Texels of a face interior (the middle of chart 0) are untouched.
  for (int y = 90; y < 110; ++y)
    for (int x = 10; x < 30; ++x)
      for (int c = 0; c < 2; ++c) EXPECT_EQ(after.at(x, y)[c], before.at(x, y)[c]);
  // More iterations never make it worse.
  Image more = before;
  EXPECT_LE(stitch_seams(more, seams, 60).mean, st1.mean + 1e-9);
}

}  // namespace
}  // namespace kiln
