// Progress reporting for long work. Libraries call it; the CLI decides whether to show it
// (only when stderr is a terminal and --quiet is not given).
#pragma once

#include <functional>
#include <string_view>

namespace kiln {

// stage: short name of the work ("rasterize", "bake ao"); fraction in [0, 1].
// May be called from any thread, but never concurrently for one run.
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

}  // namespace kiln
