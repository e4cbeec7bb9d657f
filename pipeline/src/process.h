// Running another program (the kiln executable itself) for kiln test and kiln batch.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace kiln::detail {

// Runs exe with args in cwd, stdin from /dev/null, stdout to `out` and stderr to `err` (both
// truncated; the same path twice sends both to one file). Returns the exit code (128 + signal
// when killed). Throws kiln::Error when the files cannot be created or fork fails.
int run_process(const std::filesystem::path& exe, const std::vector<std::string>& args,
                const std::filesystem::path& cwd, const std::filesystem::path& out, const std::filesystem::path& err);

}  // namespace kiln::detail
