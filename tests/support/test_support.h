// Helpers shared by every test binary.
#pragma once

#include <filesystem>
#include <functional>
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
// UV set 0 = the (x, y) of each corner's position.
void set_planar_uvs(Object& o);
// The height field z(x, y) over the unit square in n x n cells, each split along its diagonal a-c
// into a sliver a m c (m is `delta` of a cell off the diagonal: aspect ~ 1 / delta) and the
// triangles a b m, b c m, a c d. UV = (x, y).
Object sliver_plane(int n, double delta, const std::function<double(double, double)>& z);

// The same surface with every triangle corner a vertex of its own (the same coordinates, the
// same corner attributes): vertices split as far as an exporter can split them.
Model split_every_corner(Model model);
// The opposite: positions equal in all coordinates merged into one (kiln/mesh/weld.h), each
// object's triangles renumbered; corner attributes unchanged.
Model weld_every_position(Model model);

}  // namespace kiln::test
