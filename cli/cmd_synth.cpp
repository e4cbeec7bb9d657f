// `kiln synth GENERATOR --size N -o OUT`: a seamlessly tiling texture from a seed
// (kiln/pipeline/synth.h). Each generator's flags are refused with the others.
#include <cstdio>
#include <map>

#include "commands.h"
#include "kiln/pipeline/synth.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct SynthArgs {
  SynthRequest request;
  std::string generator, output, exemplar;
  bool json = false;
  // The generator each generator-specific flag belongs to.
  std::vector<std::pair<CLI::Option*, std::string>> owned;
};

void check_flags_fit(const SynthArgs& a) {
  for (const auto& [option, owner] : a.owned)
    if (option->count() && owner != a.generator)
      throw UsageError{option->get_name() + " is a flag of '" + owner + "', not of '" + a.generator + "'"};
  if (a.generator == "exemplar" && a.exemplar.empty()) throw UsageError{"exemplar needs --exemplar E.png (the image to imitate)"};
}

int run_synth(SynthArgs& a, const GlobalOptions& global) {
  check_flags_fit(a);
  SynthRequest& r = a.request;
  r.generator = a.generator;
  r.output = a.output;
  r.exemplar_image = a.exemplar;
  const SynthResult result = write_synth_texture(r);
  if (a.json) {
    std::printf("%s\n", synth_json(r, result).c_str());
  } else if (!global.quiet) {
    std::printf("wrote %s (%s, %dx%d, %d channel%s, %d-bit, seed %u, %.2f s)\n", a.output.c_str(), r.generator.c_str(),
                result.image.width, result.image.height, result.image.channels, result.image.channels == 1 ? "" : "s",
                r.bits, r.seed, result.seconds);
    if (global.verbose)
      for (const auto& [key, value] : result.metadata) std::printf("  %s = %s\n", key.c_str(), value.c_str());
  }
  return 0;
}
}  // namespace

Command add_synth(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<SynthArgs>();
  SynthRequest& r = args->request;
  auto own = [&](CLI::Option* option, const char* generator) { args->owned.emplace_back(option, generator); };
  app.add_option("generator", args->generator, "perlin | fourier | reaction-diffusion | exemplar")
      ->required()
      ->check(CLI::IsMember(synth_generator_names()));
  app.add_option("-o,--output", args->output, "Texture to write (PNG, or by extension: .tif, .exr)")->required();
  app.add_option("--size", r.size, "Width and height in pixels")->check(CLI::Range(1, 8192))->capture_default_str();
  app.add_option("--seed", r.seed, "Another seed, another texture; the same seed, the same bytes")->capture_default_str();
  app.add_option("--bits", r.bits, "8 or 16 bits per pixel in integer files")->check(CLI::IsMember({8, 16}))->capture_default_str();
  app.add_flag("--json", args->json, "Print what was written and decided as one JSON object");
  own(app.add_option("--octaves", r.perlin.octaves, "perlin: octaves, each twice the frequency at half the amplitude")
          ->check(CLI::Range(1, 16))->capture_default_str(), "perlin");
  own(app.add_option("--frequency", r.perlin.frequency, "perlin: whole cycles of the first octave across the image")
          ->check(CLI::Range(1, 256))->capture_default_str(), "perlin");
  own(app.add_option("--beta", r.fourier.beta, "fourier: the power spectrum falls as 1/f^beta")
          ->check(CLI::Range(0.0, 8.0))->capture_default_str(), "fourier");
  own(app.add_option("--feed", r.reaction_diffusion.feed, "reaction-diffusion: feed rate F of u")
          ->check(CLI::Range(1e-6, 0.2))->capture_default_str(), "reaction-diffusion");
  own(app.add_option("--kill", r.reaction_diffusion.kill, "reaction-diffusion: kill rate k of v")
          ->check(CLI::Range(1e-6, 0.2))->capture_default_str(), "reaction-diffusion");
  own(app.add_option("--diffusion-ratio", r.reaction_diffusion.diffusion_ratio, "reaction-diffusion: D_u / D_v (D_v = 0.1 px^2 per unit time)")
          ->check(CLI::Range(0.1, 10.0))->capture_default_str(), "reaction-diffusion");
  own(app.add_option("--steps", r.reaction_diffusion.steps, "reaction-diffusion: explicit time steps")
          ->check(CLI::Range(0, 1000000))->capture_default_str(), "reaction-diffusion");
  own(app.add_option("--exemplar", args->exemplar, "exemplar: the image to imitate"), "exemplar");
  own(app.add_option("--neighborhood", r.exemplar.neighborhood, "exemplar: odd window width")
          ->check(CLI::Range(3, 31))->capture_default_str(), "exemplar");
  return [args, &global] { return run_synth(*args, global); };
}

}  // namespace kiln::cli
