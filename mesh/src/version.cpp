#include "kiln/version.h"

namespace kiln {

std::string version() { return KILN_VERSION_STRING; }

}  // namespace kiln
