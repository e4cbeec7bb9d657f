// Per-texel AO agreement with Cycles on both golden pairs (tests/data/golden/README.md), on
// chart-border texels and inside charts apart: kiln's distance to Cycles' 1024-sample bake
// against Cycles' own 256-sample bake with another seed. Texels where kiln's primary ray found no
// high surface are left out: kiln fills them from their neighbours, Cycles leaves them black.
#include <gtest/gtest.h>

#include <cmath>

#include "golden_metrics.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

struct Agreement {
  double inside, border, cycles_inside, cycles_border, mean;
};

Image data_image(const std::filesystem::path& p) { return golden::first_channel(golden::raw_values(read_image(p))); }

// AO of low from high at size^2 with `samples` rays per texel, compared over `mask_file`.
Agreement agreement(const Model& low, const Model& high, int size, double extrusion, double max_distance,
                    double ao_distance, const std::filesystem::path& dir, const std::string& mask_file,
                    const std::string& reference, const std::string& cycles_256) {
  BakeSettings s;
  s.maps = {MapKind::Ao, MapKind::Miss};
  s.width = s.height = size;
  s.high = &high;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = extrusion;
  s.rays.max_distance = max_distance;
  s.occlusion.distance = ao_distance;
  s.occlusion.samples = 512;
  const BakeResult r = bake(low, s);
  Image mask = data_image(dir / mask_file);
  const Image& miss = r.maps[1].image;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (miss.at(x, y)[0] > 0.5f) mask.at(x, y)[0] = 0;
  const golden::MaskParts parts = golden::split_border(mask);
  const Image ref = data_image(dir / reference), other = data_image(dir / cycles_256);
  const Image& ao = r.maps[0].image;
  return {golden::rmse(ao, ref, parts.inside), golden::rmse(ao, ref, parts.border),
          golden::rmse(other, ref, parts.inside), golden::rmse(other, ref, parts.border),
          golden::mean_difference(ao, ref, mask)};
}

// The target: kiln no further from Cycles' reference than Cycles' own 256-sample bake, inside and
// on borders, and no bias. The figures go into the test's XML.
void expect_as_close_as_cycles(const Agreement& a) {
  ::testing::Test::RecordProperty("inside_rmse", std::to_string(a.inside));
  ::testing::Test::RecordProperty("border_rmse", std::to_string(a.border));
  ::testing::Test::RecordProperty("cycles_256_inside_rmse", std::to_string(a.cycles_inside));
  ::testing::Test::RecordProperty("cycles_256_border_rmse", std::to_string(a.cycles_border));
  EXPECT_LE(a.inside, a.cycles_inside);
  EXPECT_LE(a.border, a.cycles_border);
  EXPECT_LT(std::abs(a.mean), 0.001);
}

// The bunny pair (a few large charts), at its reference size. Measured: inside 0.0039 against
// Cycles' own 0.0053, border 0.0053 against 0.0059.
TEST(GoldenBorders, BunnyAoIsAsCloseToCyclesAsCyclesOwnNoiseOnBordersAndInside) {
  const auto g = test::data_dir() / "golden";
  const Model low = load_mesh(g / "bunny_low.glb");
  const Model high = load_mesh(test::data_dir() / "meshes/stanford-bunny.obj");
  const Agreement a = agreement(low, high, 1024, 0.005, 0.01, 0.05, g, "bunny_low_uvmask_1024.png",
                                "bunny_ao_high_to_low_1024spp_1024.png", "bunny_ao_high_to_low_256spp_seed1_1024.png");
  expect_as_close_as_cycles(a);
}

// The character pair: an 80k-triangle sculpt onto a 3k-triangle low with many small charts,
// both written by Blender's exporters. Measured: inside 0.0047 against Cycles' own 0.0054,
// border 0.0063 against 0.0064. Without the texel footprint (OcclusionSettings::footprint 0)
// the border was 0.0102: texels on folded high triangles met at grazing angles, where Cycles'
// samples spread over the triangle (bench/results/2026-12-22-golden-character.md).
TEST(GoldenBorders, CharacterAoIsAsCloseToCyclesAsCyclesOwnNoiseOnBordersAndInside) {
  const auto g = test::data_dir() / "golden/character";
  const Model low = load_mesh(g / "character_low.glb");
  const Model high = load_mesh(g / "character_high.glb");
  const Agreement a = agreement(low, high, 512, 0.018, 0.036, 0.1125, g, "character_low_uvmask_512.png",
                                "character_ao_1024spp_seed0_512.png", "character_ao_256spp_seed1_512.png");
  expect_as_close_as_cycles(a);
}

}  // namespace
}  // namespace kiln
