// Which high objects each low object bakes from, when a run holds several of each (private to
// kiln_bake). Pairs come from --pair LOW=HIGH, else from names: "x_low" bakes from "x_high"
// (and from "x" when no "x_high" exists). When no low object is matched at all, every low object
// sees the whole high mesh (the single-pair case). Matching is carried out with Embree ray
// masks: up to 32 groups, one bit each.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::detail {

struct ObjectMatch {
  std::vector<unsigned> low_mask;   // per low object: the bits its rays carry
  std::vector<unsigned> high_mask;  // per high object: the bits of the groups that see it
  size_t matched_pairs = 0;         // 0 = no matching (everything sees everything)
  std::vector<std::string> warnings;
};

// Throws kiln::Error for a --pair naming an object that does not exist or more than 32 groups.
ObjectMatch match_objects(const Model& low, const Model& high, const std::vector<std::pair<std::string, std::string>>& pairs);

}  // namespace kiln::detail
