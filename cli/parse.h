// Parsing of the small value types the flags take.
#pragma once

#include <string>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln::cli {

// "x,y,z" -> Vec3; throws UsageError naming the flag.
Vec3 parse_vec3(const std::string& text, const std::string& flag);
// "a,b,c" -> {"a","b","c"}, empty items dropped.
std::vector<std::string> split_list(const std::string& text);

}  // namespace kiln::cli
