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

// A run stopped because its progress callback asked it to (progress.h: cancellable). Nothing
// has been written when it is thrown.
struct Cancelled : Error {
  Cancelled() : Error("cancelled") {}
};

}  // namespace kiln
