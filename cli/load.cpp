#include "load.h"

#include <cstdio>

namespace kiln::cli {

Model load_mesh_reporting(const std::string& path) {
  Model model = load_mesh(path);
  // Each warning already names its file (model.h).
  for (const std::string& w : model.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());
  return model;
}

}  // namespace kiln::cli
