// 2D texture synthesis (the lecture's "How do you design textures?", "Texture synthesis"): images
// that tile seamlessly, periodic in both directions, made from a seed and a few parameters or
// from an exemplar image. Every generator is deterministic for its seed and any thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln {

// What a generator did, for the output's metadata and the report: key/value pairs in the order
// they were decided ("time_step" = "0.2", "steps" = "5000", ...).
struct SynthInfo {
  std::vector<std::pair<std::string, std::string>> metadata;
};

// Periodic fBm of gradient noise: `octaves` octaves, the first with `frequency` whole cycles
// across the image (so the lattice wraps), each next one twice the frequency at half the amplitude.
struct PerlinSynthSettings {
  int size = 512;
  int octaves = 6;
  int frequency = 4;
  uint32_t seed = 0;
};
Image synthesize_perlin(const PerlinSynthSettings& settings, SynthInfo* info = nullptr);

// Fourier synthesis: random phases, amplitudes following 1/f^beta, by inverse FFT.
struct FourierSynthSettings {
  int size = 512;
  double beta = 2.0;
  uint32_t seed = 0;
};
Image synthesize_fourier(const FourierSynthSettings& settings, SynthInfo* info = nullptr);

// Gray-Scott reaction-diffusion on the torus (the image wraps).
struct ReactionDiffusionSettings {
  int size = 256;
  double feed = 0.037;
  double kill = 0.06;
  double diffusion_ratio = 2.0;  // D_u / D_v
  int steps = 10000;
  uint32_t seed = 0;
};
Image synthesize_reaction_diffusion(const ReactionDiffusionSettings& settings, SynthInfo* info = nullptr);

// Exemplar-based synthesis (Wei-Levoy 2000, multi-resolution neighbourhood matching): an image
// like `exemplar`, tileable, not a copy of it.
// Lefebvre-Hoppe 2005 parallel synthesis over a Gaussian stack of the exemplar (see
// synth_exemplar.cpp); the output copies exemplar pixels, in the exemplar's colour space.
// Neighbourhoods are compared in the exemplar's values as its file holds them (sRGB-encoded
// colour for an sRGB image) and wrap around the output.
struct ExemplarSynthSettings {
  int size = 512;
  int neighborhood = 7;  // odd window width at each level
  uint32_t seed = 0;
  int levels = 0;               // stack levels, the coarsest of scale 2^(levels-1); 0: automatic
  int coherence = 2;            // k of the k-coherence candidate sets (1: Ashikhmin's coherence only)
  int correction_passes = 2;    // per level, each of four interleaved sub-passes
  double jitter = 0.4;          // per level, in units of the level's scale
};
Image synthesize_exemplar(const Image& exemplar, const ExemplarSynthSettings& settings, SynthInfo* info = nullptr);

}  // namespace kiln
