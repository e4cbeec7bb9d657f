// kiln: texture baking and UV parametrization. The commands live in app.cpp and cmd_*.cpp; they
// parse flags, call the pipeline layer and print.
#include "app.h"

int main(int argc, char** argv) {
  kiln::cli::App app = kiln::cli::make_app();
  return kiln::cli::run(app, argc, argv);
}
