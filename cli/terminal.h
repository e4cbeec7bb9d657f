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

// A library message in the CLI's words: the settings it names become the flags that set them
// ("UV set 0 (as asked)" -> "UV set 0 (--uv-set)").
std::string cli_message(const std::string& library_message);
// "kiln: warning: <message>" on stderr, in the CLI's words.
void warn(const std::string& message);

}  // namespace kiln::cli
