// The command line: every subcommand with its flags, built once for main() and for the tests
// that walk the parser (every flag has help text).
#pragma once

#include <CLI/CLI.hpp>

#include <map>
#include <memory>

#include "commands.h"

namespace kiln::cli {

struct App {
  std::unique_ptr<CLI::App> parser;
  std::unique_ptr<GlobalOptions> global;
  std::map<CLI::App*, Command> commands;  // the function each subcommand runs
};

App make_app();

// Parses argv and runs the chosen command: the exit code (0, kExitFailure, kExitUsage), with
// failures as one line on stderr.
int run(App& app, int argc, char** argv);

}  // namespace kiln::cli
