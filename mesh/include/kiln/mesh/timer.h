// Wall-clock timing of a stage, for the seconds_* fields that reports carry.
#pragma once

#include <chrono>

namespace kiln {

// Starts when constructed; seconds() is the time since then, or since the last restart().
// steady_clock: a clock adjustment during a bake cannot make a stage take negative time.
class Stopwatch {
 public:
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  void restart() { start_ = Clock::now(); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_ = Clock::now();
};

}  // namespace kiln
