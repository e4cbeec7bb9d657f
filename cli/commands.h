// Each subcommand registers its flags on the app and returns the function that runs it.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace kiln::cli {

struct GlobalOptions {
  bool quiet = false;    // nothing on stdout; errors and warnings on stderr only
  bool verbose = false;
  int threads = 0;  // 0 = all cores
};

using Command = std::function<int()>;

Command add_info(CLI::App& app, const GlobalOptions& global);
Command add_param(CLI::App& app, const GlobalOptions& global);
Command add_bake(CLI::App& app, const GlobalOptions& global);
Command add_plan(CLI::App& app, const GlobalOptions& global);
Command add_env_irradiance(CLI::App& app, const GlobalOptions& global);
Command add_combine(CLI::App& app, const GlobalOptions& global);
Command add_mip(CLI::App& app, const GlobalOptions& global);
Command add_bump(CLI::App& app, const GlobalOptions& global);
Command add_compare(CLI::App& app, const GlobalOptions& global);
Command add_test(CLI::App& app, const GlobalOptions& global);
Command add_view(CLI::App& app, const GlobalOptions& global);
Command add_batch(CLI::App& app, const GlobalOptions& global);
Command add_submit(CLI::App& app, const GlobalOptions& global);
Command add_merge(CLI::App& app, const GlobalOptions& global);
Command add_synth(CLI::App& app, const GlobalOptions& global);

}  // namespace kiln::cli
