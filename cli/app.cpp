#include "app.h"

#include <tbb/global_control.h>

#include <cstdio>

#include "kiln/mesh/error.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
void add_global_flags(CLI::App& app, GlobalOptions& global) {
  app.add_flag("-q,--quiet", global.quiet, "Print nothing but errors and warnings (on stderr)");
  app.add_flag("-v,--verbose", global.verbose, "Also print what each step wrote and decided in detail");
  app.add_option("--threads", global.threads, "Worker threads (default: all cores)")->check(CLI::Range(0, 1024));
}
}  // namespace

App make_app() {
  App a;
  a.parser = std::make_unique<CLI::App>("kiln - texture baking and UV parametrization", "kiln");
  a.global = std::make_unique<GlobalOptions>();
  CLI::App& app = *a.parser;
  app.require_subcommand(1);
  add_global_flags(app, *a.global);
  auto add = [&](const char* name, const char* description, Command (*adder)(CLI::App&, const GlobalOptions&)) {
    CLI::App* sub = app.add_subcommand(name, description);
    add_global_flags(*sub, *a.global);  // global flags work after the subcommand too: `kiln bake ... --quiet`
    a.commands[sub] = adder(*sub, *a.global);
  };
  add("info", "Describe a mesh: objects, counts, UV sets, bounds and problems", add_info);
  add("param", "Give a mesh UVs: an automatic chart atlas (CGAL) or a projection", add_param);
  add("bake", "Bake maps from a mesh into textures", add_bake);
  add("plan", "Print the lighting bake plan of a scene without baking", add_plan);
  add("env-irradiance", "SH irradiance coefficients and prefiltered map of an environment", add_env_irradiance);
  add("combine", "Weighted sum of baked maps", add_combine);
  add("mip", "Build the MIP levels of an image", add_mip);
  add("bump", "Turn a height map into a tangent-space normal map", add_bump);
  add("compare", "Compare two baked maps texel by texel with the measure that fits them", add_compare);
  add("test", "Run regression cases (kiln command lines) against reference maps", add_test);
  add("view", "Write a 3D viewer page (three.js, offline) of a glTF kiln wrote", add_view);
  add("batch", "Run a slice of a jobs file (one kiln command per line), skipping lines already done", add_batch);
  add("submit", "Submit a tiled bake or a jobs file to Slurm as a job array", add_submit);
  add("merge", "Merge the tiles of a `kiln bake --tile I/N` run into the untiled bake's files", add_merge);
  add("synth", "Synthesize a seamlessly tiling texture (perlin, fourier, reaction-diffusion, exemplar)", add_synth);
  return a;
}

int run(App& a, int argc, char** argv) {
  CLI::App& app = *a.parser;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "kiln: %s (see kiln --help)\n", e.what());
    return kExitUsage;
  }

  std::unique_ptr<tbb::global_control> threads;
  if (a.global->threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, a.global->threads);

  try {
    for (auto& [sub, command] : a.commands)
      if (sub->parsed()) return command();
  } catch (const UsageError& e) {
    end_progress();
    std::fprintf(stderr, "kiln: %s\n", e.message.c_str());
    return kExitUsage;
  } catch (const kiln::Error& e) {
    end_progress();
    std::fprintf(stderr, "kiln: %s\n", cli_message(e.what()).c_str());
    return kExitFailure;
  } catch (const std::bad_alloc&) {
    end_progress();
    std::fprintf(stderr, "kiln: out of memory\n");
    return kExitFailure;
  } catch (const std::exception& e) {
    end_progress();
    std::fprintf(stderr, "kiln: internal error: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}

}  // namespace kiln::cli
