// A whole bake run in bands of rows (BakeSettings::band_rows) gives the maps and figures of one
// pass over the image, on a low Blender wrote (the golden bunny: charts, overlapping UVs,
// texels whose rays miss) and its scanned high.
#include <gtest/gtest.h>

#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

BakeSettings band_settings(const Model* high, int rows) {
  BakeSettings s;
  s.maps = {MapKind::Normal, MapKind::NormalObject, MapKind::Height, MapKind::Position, MapKind::Coverage};
  s.width = 160, s.height = 120;  // not square: bands count rows, the image's width is their stride
  s.supersample = 2;
  s.padding = 3;
  s.high = high;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.005, s.rays.max_distance = 0.01;  // the golden bake's
  s.band_rows = rows;
  return s;
}

void expect_same_stats(const MapStats& a, const MapStats& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.rays, b.rays) << a.name;
  EXPECT_EQ(a.samples_mean, b.samples_mean) << a.name;
  EXPECT_EQ(a.samples_max, b.samples_max) << a.name;
  EXPECT_EQ(a.misses, b.misses) << a.name;
  EXPECT_EQ(a.primary_shared, b.primary_shared) << a.name;
  EXPECT_EQ(a.range, b.range) << a.name;
}

TEST(Bands, BandsOfAnyHeightBakeWhatOnePassBakes) {
  const Model low = load_mesh(test::data_dir() / "golden" / "bunny_low.obj");
  const Model high = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  const BakeResult whole = bake(low, band_settings(&high, 0));
  ASSERT_EQ(whole.maps.size(), 5u);
  ASSERT_GT(whole.missed_texels, 0u);  // the golden low has texels whose rays find no high
  ASSERT_GT(whole.raster.overlapping_samples, 0u);
  for (int rows : {1, 7, 64, 119, 500}) {
    SCOPED_TRACE("rows per band " + std::to_string(rows));
    const BakeResult banded = bake(low, band_settings(&high, rows));
    ASSERT_EQ(banded.maps.size(), whole.maps.size());
    for (size_t i = 0; i < whole.maps.size(); ++i) {
      EXPECT_EQ(banded.maps[i].name, whole.maps[i].name);
      EXPECT_EQ(banded.maps[i].type, whole.maps[i].type);
      EXPECT_EQ(banded.maps[i].image.channels, whole.maps[i].image.channels);
      EXPECT_TRUE(banded.maps[i].image.pixels == whole.maps[i].image.pixels) << whole.maps[i].name << " differs";
      EXPECT_EQ(banded.maps[i].warnings, whole.maps[i].warnings);
      expect_same_stats(banded.stats[i], whole.stats[i]);
    }
    EXPECT_EQ(banded.raster.triangles, whole.raster.triangles);
    EXPECT_EQ(banded.raster.covered_texels, whole.raster.covered_texels);
    EXPECT_EQ(banded.raster.overlapping_samples, whole.raster.overlapping_samples);
    EXPECT_EQ(banded.primary_rays, whole.primary_rays);
    EXPECT_EQ(banded.covered_samples, whole.covered_samples);
    EXPECT_EQ(banded.missed_samples, whole.missed_samples);
    EXPECT_EQ(banded.missed_texels, whole.missed_texels);
    EXPECT_TRUE(banded.missed == whole.missed);
    EXPECT_EQ(banded.warnings, whole.warnings);
    EXPECT_TRUE(banded.unfinished.empty());
  }
}

TEST(Bands, MapsThatReadTheirNeighboursBakeInOnePass) {
  // AO's adaptive pass and curvature read beyond their texel: asked for bands, the bake runs
  // whole, and a band setting leaves their result as it was.
  const Model low = load_mesh(test::data_dir() / "golden" / "bunny_low.obj");
  const Model high = load_mesh(test::data_dir() / "meshes" / "stanford-bunny.obj");
  BakeSettings s = band_settings(&high, 0);
  s.maps = {MapKind::Normal, MapKind::Curvature};
  s.width = s.height = 64;
  const BakeResult whole = bake(low, s);
  s.band_rows = 5;
  const BakeResult asked = bake(low, s);
  ASSERT_EQ(asked.maps.size(), 2u);
  for (size_t i = 0; i < 2; ++i) EXPECT_TRUE(asked.maps[i].image.pixels == whole.maps[i].image.pixels) << i;
}

}  // namespace
}  // namespace kiln
