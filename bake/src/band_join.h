// A whole image's bake assembled from bakes of its bands of rows (BakeSettings::rows), as the
// bake of the whole image would have left it before finish_bake. Private to kiln_bake.
#pragma once

#include <vector>

#include "kiln/bake/bake.h"

namespace kiln::detail {

class BandJoin {
 public:
  BandJoin(int width, int height) : width_(width), height_(height) {}
  // The band's result, whose rows start at image row first_row; bands may come in any order.
  void add(BakeResult band, int first_row);
  // The whole result: the per-map figures merged (merge_band_stats), the rest summed.
  BakeResult take();

 private:
  int width_, height_;
  bool first_ = true;
  BakeResult whole_;
  std::vector<std::vector<MapStats>> stats_;  // per map, per band
};

}  // namespace kiln::detail
