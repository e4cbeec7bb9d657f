// Writes that never leave a half-written file and never clobber a good one on failure.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace kiln {

// Calls write(tmp) with a temporary path next to `path` (same directory, so the rename is
// atomic on POSIX), then renames tmp over `path`. If write throws, tmp is removed and the
// exception propagates; `path` is untouched. The parent directory must exist.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// Writes `text` (bytes as they are) to `path` the same way; throws kiln::Error
// "<path>: cannot write <what>" when the write fails.
void write_text_atomically(const std::filesystem::path& path, const std::string& text, const std::string& what);

}  // namespace kiln
