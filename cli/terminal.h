// What the CLI shows a person: progress on a terminal, one-line errors, exit codes.
#pragma once

#include <string>

#include "kiln/mesh/progress.h"

namespace kiln::cli {

inline constexpr int kExitFailure = 1;  // the work failed (bad file, unwritable output)
inline constexpr int kExitUsage = 2;    // the command line is wrong

// Thrown for command-line mistakes that CLI11 cannot see (a map name, a vector "1,2").
struct UsageError {
  std::string message;
};

// A progress callback that draws "stage  42%" on stderr, at most ~10 times a second, only when
// stderr is a terminal and quiet is false; otherwise a no-op. Clears its line when done.
ProgressFn terminal_progress(bool quiet);
void end_progress();

}  // namespace kiln::cli
