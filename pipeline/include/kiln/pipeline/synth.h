// `kiln synth`: one tileable 2D texture from a generator of kiln/raster/synth.h, written
// atomically with what the generator decided in the file's metadata. The CLI and Python call this.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/raster/image.h"
#include "kiln/raster/synth.h"

namespace kiln {

// The generators by name, in the order `kiln synth --help` lists them.
std::vector<std::string> synth_generator_names();

struct SynthRequest {
  std::string generator;  // one of synth_generator_names()
  int size = 512;
  uint32_t seed = 0;
  // Each generator reads its own settings; their size and seed are set from the two above.
  PerlinSynthSettings perlin;
  FourierSynthSettings fourier;
  ReactionDiffusionSettings reaction_diffusion;
  ExemplarSynthSettings exemplar;
  std::filesystem::path exemplar_image;  // exemplar: the image to imitate
  int bits = 16;  // 8 or 16 for integer files (PNG, TIFF); EXR is written as half
  std::filesystem::path output;
};

struct SynthResult {
  Image image;                  // the texture: grey, linear values in [0, 1]; exemplar: the exemplar's channels and colour space
  ImageMetadata metadata;       // what the generator decided, keys without the "kiln:" prefix
  std::filesystem::path output; // the file written (empty for generate_synth_texture)
  double seconds = 0;           // generating, not writing
};

// The texture alone, for callers that keep it in memory (Python). Throws kiln::Error for an
// unknown generator or settings out of range, naming them.
SynthResult generate_synth_texture(const SynthRequest& request);

// generate_synth_texture, then writes request.output (format by extension; PNG 8/16-bit grey,
// linear: gAMA 1.0) with the metadata as "kiln:<key>" text chunks / attributes. Atomic.
SynthResult write_synth_texture(const SynthRequest& request);

}  // namespace kiln

namespace kiln {

// One JSON object: generator, output, width, height, channels, bits, seconds, metadata {key: value}.
std::string synth_json(const SynthRequest& request, const SynthResult& result);

}  // namespace kiln
