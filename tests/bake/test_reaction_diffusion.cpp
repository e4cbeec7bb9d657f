// Reaction-diffusion on the surface (kiln/bake/reaction_diffusion.h): the wavelength measure, the
// simulation mesh and its lookup, a wavelength in world units whatever the UV stretch, no UV
// seams, determinism and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>

#include "kiln/bake/bake.h"
#include "kiln/bake/reaction_diffusion.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(RdWavelength, ASinusoidMeasuresItsWavelengthInWorldUnits) {
  // 64 x 32 samples, 0.01 apart along x and 0.02 along y: a wave of wavelength 0.16 along x
  // (16 samples, 4 periods), then one along y (8 samples, 4 periods).
  const int W = 64, H = 32;
  std::vector<float> along_x(W * H), along_y(W * H), flat(W * H, 0.3f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      along_x[y * W + x] = float(std::sin(2 * kPi * x * 0.01 / 0.16));
      along_y[y * W + x] = float(std::cos(2 * kPi * y * 0.02 / 0.16));
    }
  EXPECT_NEAR(pattern_wavelength(along_x, W, H, 0.01, 0.02, true), 0.16, 1e-6);
  EXPECT_NEAR(pattern_wavelength(along_y, W, H, 0.01, 0.02, true), 0.16, 1e-6);
  // Cut out of a larger pattern (Hann window): the window's leakage moves it a little.
  EXPECT_NEAR(pattern_wavelength(along_x, W, H, 0.01, 0.02, false), 0.16, 0.16 * 0.05);
  EXPECT_EQ(pattern_wavelength(flat, W, H, 0.01, 0.02, true), 0.0);
}

TEST(RdGrid, TheCalibrationGridFormsAPatternOfAboutTenCells) {
  const RdGrid g = simulate_rd_grid(0.0367, 0.0649, 64, 0, 2000);
  EXPECT_GT(g.wavelength, 8.0);
  EXPECT_LT(g.wavelength, 20.0);
  // Feed and kill outside the patterning region (large kill) decay to the uniform state.
  EXPECT_EQ(simulate_rd_grid(0.02, 0.09, 32, 0, 1000).wavelength, 0.0);
}

TEST(RdMesh, TheRefinementIsConformingBoundedAndItsLookupInterpolatesExactly) {
  // A closed coarse sphere whose triangles are much longer than the edge bound.
  Model m;
  m.objects.push_back(test::uv_sphere(5, 7, 1.0).objects[0]);
  SurfaceRdSettings s;
  s.scale = 1.6;  // edges <= 0.2
  s.duration = 10;
  const SurfaceReactionDiffusion rd = simulate_reaction_diffusion(m, s, 0);
  EXPECT_DOUBLE_EQ(rd.stats.edge_length, 0.2);
  EXPECT_GT(rd.stats.refinements, 2);
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  double area = 0, longest = 0;
  for (const auto& t : rd.triangles) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
      longest = std::max(longest, length(rd.positions[a] - rd.positions[b]));
    }
    area += length(cross(rd.positions[t[1]] - rd.positions[t[0]], rd.positions[t[2]] - rd.positions[t[0]])) / 2;
  }
  // Closed in, closed out: every edge has exactly two triangles, so no T-junction anywhere.
  for (const auto& [edge, n] : uses) ASSERT_EQ(n, 2) << edge.first << "-" << edge.second;
  EXPECT_LE(longest, 0.2);
  double input_area = 0;
  const Object& o = m.objects[0];
  for (size_t t = 0; t < o.triangles.size(); ++t)
    input_area += length(cross(o.corner_position(t, 1) - o.corner_position(t, 0), o.corner_position(t, 2) - o.corner_position(t, 0))) / 2;
  EXPECT_NEAR(area, input_area, 1e-9);
  // With v = x, a linear function of position, the lookup of any point of an input triangle
  // gives that point's x: it finds the sub-triangle holding the point and interpolates within it.
  SurfaceReactionDiffusion linear = rd;
  for (size_t i = 0; i < linear.v.size(); ++i) linear.v[i] = float(linear.positions[i].x);
  double worst = 0;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (double b1 : {0.0, 0.13, 0.5, 0.77})
      for (double b2 : {0.0, 0.21, 0.4}) {
        if (b1 + b2 > 1) continue;
        const Vec3 p = o.corner_position(t, 0) * (1 - b1 - b2) + o.corner_position(t, 1) * b1 + o.corner_position(t, 2) * b2;
        worst = std::max(worst, std::abs(linear.value(0, uint32_t(t), b1, b2) - p.x));
      }
  EXPECT_LT(worst, 1e-6);  // float v
}

TEST(RdMesh, TooFineAPatternForTheVertexLimitIsRefused) {
  Model m = test::unit_square(2, 1);
  SurfaceRdSettings s;
  s.scale = 0.01;
  s.max_vertices = 10000;  // edges <= 1/800 would need about a million
  try {
    simulate_reaction_diffusion(m, s, 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 10000 vertices"), std::string::npos) << e.what();
  }
  s.scale = 0.1;
  s.kill = 0.5;
  EXPECT_THROW(simulate_reaction_diffusion(m, s, 0), Error);
}

// A 2 x 1 plane, one welded surface of two unit halves: the left half's chart is UV-square
// (0.45 of the image per world unit both ways), the right half's is squashed to half the texels
// in v (0.225 per world unit): its texels are twice as long in world units along v.
Model two_chart_plane() {
  Model m;
  Object o;
  const int n = 4;  // cells per unit: coarse input, the simulation refines it
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= 2 * n; ++i) o.positions.push_back({double(i) / n, double(j) / n, 0});
  CornerAttribute<Vec2> uv;
  auto id = [&](int i, int j) { return uint32_t(j * (2 * n + 1) + i); };
  auto corner_uv = [&](int i, int j, bool right) {
    const Vec3 p = o.positions[id(i, j)];
    uv.values.push_back(right ? Vec2{0.52 + 0.45 * (p.x - 1), 0.52 + 0.225 * p.y} : Vec2{0.02 + 0.45 * p.x, 0.02 + 0.45 * p.y});
    uv.index.push_back(uint32_t(uv.values.size() - 1));
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 2 * n; ++i) {
      const bool right = i >= n;
      o.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      corner_uv(i, j, right), corner_uv(i + 1, j, right), corner_uv(i + 1, j + 1, right);
      o.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      corner_uv(i, j, right), corner_uv(i + 1, j + 1, right), corner_uv(i, j + 1, right);
    }
  o.uvs.push_back(uv);
  o.name = "plane";
  m.objects.push_back(o);
  return m;
}

// The channel-0 values of the texels [x0, x0 + w) x [y0, y0 + h) (rows from the top).
std::vector<float> region(const Image& img, int x0, int y0, int w, int h) {
  std::vector<float> out;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) out.push_back(img.at(x, y)[0]);
  return out;
}

TEST(RdMap, TheWavelengthIsInWorldUnitsOnAStretchedAndAnUnstretchedChart) {
  const int N = 128;
  BakeSettings s;
  s.maps = {MapKind::ReactionDiffusion};
  s.width = s.height = N;
  s.padding = 0;
  s.reaction_diffusion.scale = 0.2;
  const BakeResult r = bake(two_chart_plane(), s);
  ASSERT_EQ(r.maps[0].name, "reaction-diffusion");
  ASSERT_TRUE(r.stats[0].reaction_diffusion.has_value());
  const Image& img = r.maps[0].image;
  // Texels well inside each chart. Left: u, v in [0.02, 0.47]; right: u in [0.52, 0.97], v in [0.52, 0.745].
  const int m = 2;
  const int lx = int(std::ceil(0.02 * N)) + m, lw = int(0.47 * N) - lx - m;
  const int left_rows = lw;  // square chart
  const int ly = N - int(0.47 * N) + m;  // rows from the top
  const int rx = int(std::ceil(0.52 * N)) + m, rw = int(0.97 * N) - rx - m;
  const int ry = N - int(0.745 * N) + m, rh = int(0.745 * N) - int(std::ceil(0.52 * N)) - 2 * m;
  const double texel = 1.0 / N;
  const double left = pattern_wavelength(region(img, lx, ly, lw, left_rows), lw, left_rows, texel / 0.45, texel / 0.45, false);
  const double right = pattern_wavelength(region(img, rx, ry, rw, rh), rw, rh, texel / 0.45, texel / 0.225, false);
  // The same chart measured as if it were unstretched (the texel spacing of the left chart) reads
  // the wrong wavelength: the measure does see the stretch.
  const double naive = pattern_wavelength(region(img, rx, ry, rw, rh), rw, rh, texel / 0.45, texel / 0.45, false);
  std::printf("wavelength: left %.4f, right %.4f, right read unstretched %.4f (asked 0.2); %zu vertices, %d steps\n",
              left, right, naive, r.stats[0].reaction_diffusion->vertices, r.stats[0].reaction_diffusion->steps);
  EXPECT_NEAR(right / left, 1.0, 0.10);
  EXPECT_NEAR(left, 0.2, 0.2 * 0.15);
  EXPECT_NEAR(right, 0.2, 0.2 * 0.15);
  EXPECT_LT(naive, 0.9 * right);
}

// Slivers, as scans have them, set the explicit step's bound (a vertex's weights grow as its
// area shrinks); they are stepped implicitly instead, so the time step stays the regular mesh's
// and the pattern's wavelength is still the one asked for. The plane with one interior vertex
// pushed to 1/500 of a cell from its neighbour: its six triangles are slivers or near-flat.
TEST(RdMap, SliversDoNotSetTheTimeStep) {
  const int N = 128;
  BakeSettings s;
  s.maps = {MapKind::ReactionDiffusion};
  s.width = s.height = N;
  s.padding = 0;
  s.reaction_diffusion.scale = 0.2;
  Model regular = two_chart_plane(), slivers = two_chart_plane();
  Object& o = slivers.objects[0];
  const uint32_t v = 1 * 9 + 1;  // vertex (1, 1) of the 9 x 5 grid, at (0.25, 0.25)
  o.positions[v] = {0.25, 0.0005, 0};
  for (size_t c = 0; c < o.uvs[0].index.size(); ++c)  // its UVs follow (the left chart's map)
    if (o.triangles[c / 3][c % 3] == v) o.uvs[0].values[o.uvs[0].index[c]] = {0.02 + 0.45 * 0.25, 0.02 + 0.45 * 0.0005};
  const BakeResult a = bake(regular, s), b = bake(slivers, s);
  const SurfaceRdStats &ra = *a.stats[0].reaction_diffusion, &rb = *b.stats[0].reaction_diffusion;
  std::printf("dt: regular %.4g, with slivers %.4g (%d steps)\n", ra.dt, rb.dt, rb.steps);
  EXPECT_GT(rb.dt, 0.5 * ra.dt);
  const Image& img = b.maps[0].image;
  const int m = 2, lx = int(std::ceil(0.02 * N)) + m, lw = int(0.47 * N) - lx - m, ly = N - int(0.47 * N) + m;
  const double left = pattern_wavelength(region(img, lx, ly, lw, lw), lw, lw, 1.0 / N / 0.45, 1.0 / N / 0.45, false);
  EXPECT_NEAR(left, 0.2, 0.2 * 0.15);
  for (float x : img.pixels) ASSERT_TRUE(std::isfinite(x));
}


// An open tube of circumference 2 and height 1, UV u = angle / 2 pi, v = height: the UV seam at
// u = 0 | 1 runs through the pattern. Every corner is a vertex of its own (as an exporter splits
// them), so the simulation sees one surface only by welding.
Model tube(int segments, int rings) {
  Model m;
  Object o;
  const double r = 1 / kPi;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * kPi * i / segments;
      o.positions.push_back({r * std::cos(a), r * std::sin(a), double(j) / rings});
    }
  CornerAttribute<Vec2> uv;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) uv.values.push_back({double(i) / segments, double(j) / rings});
  auto p = [&](int i, int j) { return uint32_t(j * segments + i % segments); };
  auto t = [&](int i, int j) { return uint32_t(j * (segments + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      o.triangles.push_back({p(i, j), p(i + 1, j), p(i + 1, j + 1)});
      uv.index.insert(uv.index.end(), {t(i, j), t(i + 1, j), t(i + 1, j + 1)});
      o.triangles.push_back({p(i, j), p(i + 1, j + 1), p(i, j + 1)});
      uv.index.insert(uv.index.end(), {t(i, j), t(i + 1, j + 1), t(i, j + 1)});
    }
  o.uvs.push_back(uv);
  o.name = "tube";
  m.objects.push_back(o);
  return test::split_every_corner(m);
}

TEST(RdMap, TheSeamDifferenceIsThatOfInteriorNeighbours) {
  // Spots several texels across (wavelength 0.5 = 32 texels of 1/64), so neighbours are alike
  // and the seam would show if the pattern broke there.
  const int N = 128;
  BakeSettings s;
  s.maps = {MapKind::ReactionDiffusion};
  s.width = s.height = N;
  s.reaction_diffusion.scale = 0.5;
  s.reaction_diffusion.seed = 3;
  const BakeResult r = bake(tube(24, 4), s);
  const Image& img = r.maps[0].image;
  // Texel columns 0 and N-1 are neighbours on the tube (their centres one texel apart across the
  // seam), as columns x and x+1 are inside the chart.
  double seam = 0, interior = 0, mean = 0, spread = 0;
  for (int y = 0; y < N; ++y) {
    seam += std::abs(img.at(0, y)[0] - img.at(N - 1, y)[0]);
    for (int x = 0; x + 1 < N; ++x) interior += std::abs(img.at(x, y)[0] - img.at(x + 1, y)[0]);
    for (int x = 0; x < N; ++x) mean += img.at(x, y)[0];
  }
  seam /= N, interior /= double(N) * (N - 1), mean /= double(N) * N;
  for (float v : img.pixels) spread += std::abs(v - mean);  // the pattern's mean deviation
  spread /= double(N) * N;
  std::printf("mean difference: across the seam %.4f, interior neighbours %.4f; mean deviation %.4f\n", seam,
              interior, spread);
  EXPECT_GT(spread, 3 * interior) << "no pattern to see a seam in";
  EXPECT_LT(seam, 1.5 * interior);
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

TEST(RdCli, BytesAreTheSameForAnyThreadCountTheSeedChangesThemAndTheReportSaysWhatRan) {
  auto dir = test::temp_dir("rd_cli");
  save_obj(test::unit_square(2, 1), dir / "sq.obj");
  auto run = [&](const std::string& name, const std::string& flags) {
    auto r = test::run_kiln("bake --low " + test::shell_quote(dir / "sq.obj") + " --maps reaction-diffusion --size 32 " +
                            "--rd-scale 0.25 --quiet --out " + test::shell_quote(dir / name) + " " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return file_bytes(dir / name / "reaction-diffusion.png");
  };
  const std::string one = run("one", "--threads 1 --report " + test::shell_quote(dir / "r.json"));
  const std::string two = run("two", "--threads 2");
  const std::string other = run("other", "--threads 2 --rd-seed 7");
  ASSERT_FALSE(one.empty());
  EXPECT_TRUE(one == two);
  EXPECT_FALSE(one == other);
  const std::string report = file_bytes(dir / "r.json");
  for (const char* key : {"\"reaction_diffusion\"", "\"vertices\"", "\"steps\"", "\"dt\"", "\"wavelength\": 0.25"})
    EXPECT_NE(report.find(key), std::string::npos) << key << " in " << report;
}

TEST(RdCli, OutOfRangeFlagsAreUsageErrorsOfOneLine) {
  auto dir = test::temp_dir("rd_usage");
  save_obj(test::unit_square(2, 1), dir / "sq.obj");
  for (const std::string flags : {"--rd-scale 0", "--rd-scale -1", "--rd-feed 0", "--rd-feed 0.2", "--rd-kill -0.01",
                                  "--rd-kill 1", "--rd-scale nan"}) {
    auto r = test::run_kiln("bake --low " + test::shell_quote(dir / "sq.obj") + " --maps reaction-diffusion --size 16 " +
                            flags + " --out " + test::shell_quote(dir / "out"));
    EXPECT_EQ(r.exit_code, 2) << flags << ": " << r.err;
    const std::string flag = flags.substr(0, flags.find(' '));
    EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(RdMap, WithAHighItIsSimulatedOnTheHighAndReadAtItsHits) {
  // The high is the low's own surface: rays hit it where the low's samples lie, so the map is the
  // map of the low baked on itself (up to the hits' float barycentrics).
  Model low = test::unit_square(2, 1);
  Model high = low;
  high.objects[0].name = "high";
  BakeSettings s;
  s.maps = {MapKind::ReactionDiffusion};
  s.width = s.height = 32;
  s.padding = 0;
  s.reaction_diffusion.scale = 0.25;
  const BakeResult own = bake(low, s);
  s.high = &high;
  const BakeResult traced = bake(low, s);
  double worst = 0;
  for (size_t i = 0; i < own.maps[0].image.pixels.size(); ++i)
    worst = std::max(worst, double(std::abs(own.maps[0].image.pixels[i] - traced.maps[0].image.pixels[i])));
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(traced.stats[0].rays, 0u);  // it did trace the primary rays
}

}  // namespace
}  // namespace kiln
