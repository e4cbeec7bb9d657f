// Helpers shared by every test binary.
#pragma once

#include <filesystem>
#include <string>

#include "kiln/mesh/model.h"

namespace kiln::test {

// tests/data in the source tree (meshes/, golden/, ...).
std::filesystem::path data_dir();
// A fresh empty directory under the system temp dir, removed at process exit.
std::filesystem::path temp_dir(const std::string& name);
// Writes `text` to `path` (creating parent directories) and returns the path.
std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text);

// `path` in single quotes for a shell command line.
std::string shell_quote(const std::filesystem::path& path);

// Result of running the kiln executable.
struct Run {
  int exit_code = -1;
  std::string out, err;
};
// Runs `kiln <args>` (args is a shell-quoted string) with stdin closed.
Run run_kiln(const std::string& args);

// Builders for small analytic meshes.
Model unit_square(int cuts, unsigned seed);  // unit square in z=0, randomly triangulated, UV = (x, y)
Model uv_sphere(int rings, int segments, double radius = 1.0);  // poles on the z axis, no UVs

}  // namespace kiln::test
