// File helpers the pipeline's writers share.
#pragma once

#include <filesystem>
#include <string>

namespace kiln::detail {

// Creates `dir` and its parents; throws kiln::Error naming it when that fails.
void create_output_dir(const std::filesystem::path& dir);
// The name a message gives a model: its source file, else `fallback`.
std::string source_name(const std::filesystem::path& source, const char* fallback);

}  // namespace kiln::detail
