// The textures a model's materials name, read and sampled as glTF defines them: images from
// files beside the model or embedded in it (GLB buffer views, data: URIs), each texture's own
// sampler (wrap modes, nearest magnification) and KHR_texture_transform.
#pragma once

#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"
#include "kiln/raster/sample.h"

namespace kiln {

// KHR_texture_transform as an affine map of kiln UVs (v up): sample(uv) reads the image where
// a glTF viewer would.
UvTransform uv_transform(const TextureSlot& slot);

// How to sample `slot`: its wrap modes and transform; `filter` unless the sampler asks for
// nearest magnification (pixel art stays crisp).
SampleOptions sample_options(const TextureSlot& slot, Filter filter = Filter::Bilinear);

// Names the texture in messages: "<model file>: material '<name>': <role> image '<image>'".
std::string texture_name(const Model& model, const Material& material, const TextureSlot& slot,
                         const std::string& role);

// Reads `slot`'s image: embedded bytes decoded, or the file (a relative URI resolved against
// model.source's directory). Roles "baseColor" and "emissive" are colour (sRGB files decoded to
// linear); every other role is data, as glTF defines them: the file's stored values whatever its
// colour tag, color_space Linear. Throws kiln::Error "<texture_name>: <problem>" for a missing or
// undecodable image, an empty one, or one with non-finite texels.
Image read_texture(const Model& model, const Material& material, const TextureSlot& slot, const std::string& role);

// What `kiln info` lists of a model's textures: one entry per material slot in use.
struct TextureInfo {
  std::string material, role;  // role: baseColor, metallicRoughness, normal, occlusion, emissive
  std::string image;           // "image 'a.png'" or "embedded image 'name'"
  int uv_set = 0;
  bool transformed = false;    // KHR_texture_transform
  int width = 0, height = 0, channels = 0;  // 0 when it cannot be read
  std::string error;                        // why it cannot be read ("" when it can)
};

// Reads every texture the materials name, to report its size or why it cannot be read.
std::vector<TextureInfo> describe_textures(const Model& model);

}  // namespace kiln
