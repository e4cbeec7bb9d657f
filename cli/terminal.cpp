#include "terminal.h"

#include <unistd.h>

#include <chrono>
#include <memory>
#include <cstdio>
#include <mutex>

namespace kiln::cli {

namespace {
std::mutex progress_mutex;
bool progress_drawn = false;
}  // namespace

ProgressFn terminal_progress(bool quiet) {
  if (quiet || !isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [last](std::string_view stage, double fraction) {
    std::lock_guard lock(progress_mutex);
    auto now = std::chrono::steady_clock::now();
    if (fraction < 1.0 && now - *last < std::chrono::milliseconds(100)) return;
    *last = now;
    std::fprintf(stderr, "\r\033[K%.*s %3d%%", int(stage.size()), stage.data(), int(fraction * 100 + 0.5));
    std::fflush(stderr);
    progress_drawn = true;
  };
}

void end_progress() {
  std::lock_guard lock(progress_mutex);
  if (progress_drawn) std::fputs("\r\033[K", stderr);
  progress_drawn = false;
}

}  // namespace kiln::cli
