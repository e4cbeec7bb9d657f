// Progress of a pass over image rows that runs in parallel: each finished row counts, and the
// callback is called (never concurrently, as ProgressFn asks) at most every 1/64 of the rows.
// It is also where a long pass can be cancelled: a ProgressFn that throws kiln::Cancelled stops
// the parallel loop, which rethrows in the caller.
#pragma once

#include <atomic>
#include <mutex>
#include <string>

#include "kiln/mesh/progress.h"

namespace kiln::detail {

class RowProgress {
 public:
  RowProgress(const ProgressFn& fn, std::string stage, int rows)
      : fn_(fn), stage_(std::move(stage)), rows_(rows > 0 ? rows : 1), step_(rows_ / 64 > 0 ? rows_ / 64 : 1) {}

  void row_done() {
    if (!fn_) return;
    const int done = ++done_;
    if (done % step_ != 0 && done != rows_) return;
    std::lock_guard lock(mutex_);
    fn_(stage_, double(done) / rows_);
  }

 private:
  const ProgressFn& fn_;
  std::string stage_;
  int rows_, step_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
};

}  // namespace kiln::detail
