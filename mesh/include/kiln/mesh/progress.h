// Progress reporting for long work. Libraries call it; the CLI decides whether to show it
// (only when stderr is a terminal and --quiet is not given).
#pragma once

#include <functional>
#include <string_view>
#include <utility>

#include "kiln/mesh/error.h"

namespace kiln {

// stage: short name of the work ("rasterize", "bake ao"); fraction in [0, 1].
// May be called from any thread, but never concurrently for one run. A ProgressFn may throw
// kiln::Cancelled to stop the run: the libraries call it between tiles, rows or passes and
// let the exception through, writing nothing.
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

// A caller's callback that may cancel: returning false stops the run.
using CancellableProgressFn = std::function<bool(std::string_view stage, double fraction)>;

// The ProgressFn that calls `f` and throws kiln::Cancelled once it returns false (and on every
// later call, so a run that ignores one throw still stops).
inline ProgressFn cancellable(CancellableProgressFn f) {
  if (!f) return {};
  return [f = std::move(f), stopped = false](std::string_view stage, double fraction) mutable {
    if (stopped || !f(stage, fraction)) {
      stopped = true;
      throw Cancelled();
    }
  };
}

}  // namespace kiln
