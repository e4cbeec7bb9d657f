// kiln's user-facing failure. Library functions throw kiln::Error with a message that names the
// file and the element at fault ("bunny.obj: line 12: face index 900 out of range (680 vertices)");
// the CLI prints it as one line on stderr and exits 1. Anything else thrown is a bug.
#pragma once

#include <stdexcept>
#include <string>

namespace kiln {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace kiln
