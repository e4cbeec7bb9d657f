// kiln synth (kiln/pipeline/synth.h): the table of generators, and the file a run writes.
#include "kiln/pipeline/synth.h"

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

struct Generator {
  const char* name;
  std::function<Image(const SynthRequest&, SynthInfo*)> run;
};

// Adding a generator is one entry here (and its flags in cli/cmd_synth.cpp).
const std::vector<Generator>& generators() {
  static const std::vector<Generator> table{
      {"perlin",
       [](const SynthRequest& r, SynthInfo* info) {
         PerlinSynthSettings s = r.perlin;
         s.size = r.size, s.seed = r.seed;
         return synthesize_perlin(s, info);
       }},
      {"fourier",
       [](const SynthRequest& r, SynthInfo* info) {
         FourierSynthSettings s = r.fourier;
         s.size = r.size, s.seed = r.seed;
         return synthesize_fourier(s, info);
       }},
      {"reaction-diffusion",
       [](const SynthRequest& r, SynthInfo* info) {
         ReactionDiffusionSettings s = r.reaction_diffusion;
         s.size = r.size, s.seed = r.seed;
         return synthesize_reaction_diffusion(s, info);
       }},
      {"exemplar",
       [](const SynthRequest& r, SynthInfo* info) {
         if (r.exemplar_image.empty()) throw Error("exemplar synthesis needs an exemplar image");
         const Image exemplar = read_image(r.exemplar_image);  // throws naming the file
         ExemplarSynthSettings s = r.exemplar;
         s.size = r.size, s.seed = r.seed;
         try {
           return synthesize_exemplar(exemplar, s, info);
         } catch (const Error& e) {
           throw Error(r.exemplar_image.string() + ": " + e.what());
         }
       }},
  };
  return table;
}

}  // namespace

std::vector<std::string> synth_generator_names() {
  std::vector<std::string> names;
  for (const Generator& g : generators()) names.push_back(g.name);
  return names;
}

SynthResult generate_synth_texture(const SynthRequest& request) {
  const Generator* generator = nullptr;
  for (const Generator& g : generators())
    if (request.generator == g.name) generator = &g;
  if (!generator) {
    std::string known;
    for (const Generator& g : generators()) known += (known.empty() ? "" : ", ") + std::string(g.name);
    throw Error("unknown synthesis generator '" + request.generator + "' (" + known + ")");
  }
  const auto start = std::chrono::steady_clock::now();
  SynthInfo info;
  SynthResult result;
  result.image = generator->run(request, &info);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.metadata = std::move(info.metadata);
  return result;
}

SynthResult write_synth_texture(const SynthRequest& request) {
  if (request.output.empty()) throw Error("synth: no output file given");
  if (request.bits != 8 && request.bits != 16)
    throw Error("synth: bits " + std::to_string(request.bits) + " is neither 8 nor 16");
  SynthResult result = generate_synth_texture(request);
  ImageWriteOptions options;
  options.type = request.bits == 8 ? PixelType::UInt8 : PixelType::UInt16;
  // EXR has no 16-bit integers: half keeps the [0, 1] values to 11 bits.
  std::string ext = request.output.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".exr") options.type = PixelType::Half;
  for (const auto& [key, value] : result.metadata) options.metadata.emplace_back("kiln:" + key, value);
  write_image(result.image, request.output, options);
  result.output = request.output;
  return result;
}

std::string synth_json(const SynthRequest& request, const SynthResult& result) {
  nlohmann::ordered_json j;
  j["generator"] = request.generator;
  j["output"] = result.output.string();
  j["width"] = result.image.width;
  j["height"] = result.image.height;
  j["channels"] = result.image.channels;
  j["bits"] = request.bits;
  j["seconds"] = result.seconds;
  nlohmann::ordered_json meta = nlohmann::ordered_json::object();
  for (const auto& [key, value] : result.metadata) meta[key] = value;
  j["metadata"] = meta;
  return j.dump();
}

}  // namespace kiln
