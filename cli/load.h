// Loading a mesh from the command line: the load itself plus its warnings on stderr.
#pragma once

#include <string>

#include "kiln/mesh/io.h"

namespace kiln::cli {

// load_mesh, then one "kiln: warning: ..." line on stderr per Model::warnings entry.
Model load_mesh_reporting(const std::string& path);

}  // namespace kiln::cli
