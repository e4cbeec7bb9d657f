#include "terminal.h"

#include <unistd.h>

#include <chrono>
#include <memory>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <utility>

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

std::string cli_message(const std::string& m) {
  // What the libraries say, and the flag that the CLI user sets it with.
  static const std::pair<const char*, const char*> kWords[] = {
      {"(as asked)", "(--uv-set)"},
      {"per-object images keep it", "--per-object keeps it"},
      {"(normal_y_down)", "(--normal-y -)"},
      {"set the high texture", "give --high-texture"},
      {"needs a high mesh to trace rays to", "needs --high (the mesh to trace rays to)"},
      {"(reparam replaces them)", "(--reparam replaces them)"},
      {"(lower the size or the supersampling)", "(lower --size or --supersample)"},
      {"an environment file and an environment colour are two environments", "--env and --env-color are two environments"},
      {"an environment file and an environment colour: give one", "--env and --env-color are two environments: give one"},
      {"object pair ", "--pair "},
      {"or bake per object", "or bake with --per-object"},
      {"(indirect only)", "(--indirect-only)"},
      {"(bake without the high's normal maps to ignore it)", "(--high-normal-map off ignores it)"},
  };
  std::string out = m;
  for (const auto& [from, to] : kWords)
    for (size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + std::strlen(to)))
      out.replace(at, std::strlen(from), to);
  return out;
}

void warn(const std::string& message) { std::fprintf(stderr, "kiln: warning: %s\n", cli_message(message).c_str()); }

}  // namespace kiln::cli
