// --stitch-seams: the two sides of Spot's artist UV seams agree better after the pass.
#include <gtest/gtest.h>

#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

TEST(SeamStitching, SpotPositionSeamsAgreeBetterAfterStitching) {
  Model spot = load_mesh(test::data_dir() / "meshes" / "spot.obj");
  BakeSettings s;
  s.maps = {MapKind::Position, MapKind::Coverage};
  s.width = s.height = 256;
  s.stitch_seams = 30;
  BakeResult r = bake(spot, s);
  ASSERT_EQ(r.stats.size(), 2u);
  const MapStats& pos = r.stats[0];
  ASSERT_TRUE(pos.seams_before && pos.seams_after);
  EXPECT_GT(pos.seams_before->edges, 0u);
  EXPECT_GT(pos.seams_before->mean, 0.0);
  EXPECT_LT(pos.seams_after->mean, 0.5 * pos.seams_before->mean);
  EXPECT_FALSE(r.stats[1].seams_before);  // coverage is never padded or stitched
  // Off by default: the same bake without the pass leaves the map as padded.
  s.stitch_seams = 0;
  BakeResult plain = bake(spot, s);
  EXPECT_FALSE(plain.stats[0].seams_before);
}

}  // namespace
}  // namespace kiln
