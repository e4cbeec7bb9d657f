// Transfer bakes: the low's texels read a texture through the UVs of the surface they map to.
//
// For each covered G-buffer sample the caller gives the hit on the source surface (object,
// triangle, barycentrics of corners 1 and 2, as TexelSample): the source UV is the hit's
// barycentric blend of its triangle's corner UVs, and the texture is read there with the
// sample.h API (bilinear by default). A texel's value is the mean over its samples that hit,
// in linear light; texels with no hit stay empty (filled = 0) for padding.
// Trilinear lookups take their UV derivatives per low texel from the neighbouring texels'
// source UVs (sample 0), forward or backward difference, using only neighbours that hit the same
// source triangle (the map is affine there); with none, the derivative is zero (level 0).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"
#include "kiln/raster/sample.h"

namespace kiln {

// Where one G-buffer sample lands on the source surface; triangle == kNoTriangle for a miss.
using SurfaceHit = TexelSample;

struct TransferResult {
  Image image;                  // texture's channels and color space, gbuffer's size
  std::vector<uint8_t> filled;  // 1 where at least one sample hit
  size_t hit_samples = 0, missed_samples = 0;
};

// hits[i] belongs to gbuffer.samples[i]. `levels` is the texture's MIP chain (levels[0] alone
// for nearest and bilinear; mip.h builds the rest). Throws kiln::Error when hits and samples
// differ in number, the texture is empty, or a hit's object lacks source_uv_set.
TransferResult transfer_texture(const GBuffer& gbuffer, const std::vector<SurfaceHit>& hits, const Model& source,
                                int source_uv_set, const std::vector<Image>& levels, const SampleOptions& options = {});

// One channel of the source's materials (base color, roughness, ...): each hit reads its
// triangle's material, the factor times the texture (sampled with the texture's own UV set,
// sampler and transform; swizzle picks the texture channel behind each output channel, -1 = 1).
struct MaterialLayer {
  std::array<double, 4> factor{1, 1, 1, 1};
  std::vector<Image> levels;  // the texture's MIP chain (levels[0] alone unless trilinear); empty: factor only
  SampleOptions options;
  int uv_set = 0;
  std::array<int, 4> swizzle{0, 1, 2, 3};
  bool defined = true;  // false: this material has no value; its hits are not counted
};

struct MaterialChannel {
  std::vector<MaterialLayer> layers;  // layers[m] for source.materials[m]
  MaterialLayer fallback;             // triangles without a material (glTF's default material)
  int channels = 4;                   // output channels, the first `channels` of factor * texel
  ColorSpace color_space = ColorSpace::Linear;
};

// Transfers `channel` at every hit (as transfer_texture does one image). A hit whose layer
// reads a UV set its object lacks is not counted (its texel is left for padding).
TransferResult transfer_material(const GBuffer& gbuffer, const std::vector<SurfaceHit>& hits, const Model& source,
                                 const MaterialChannel& channel);

// L and H are one mesh with two UV layouts: each sample's hit is the sample itself (corner
// correspondence), and the texture laid out in source_uv_set is re-laid onto the UV set the
// G-buffer was rasterized from.
TransferResult transfer_between_uv_sets(const Model& model, const GBuffer& gbuffer, int source_uv_set,
                                        const std::vector<Image>& levels, const SampleOptions& options = {});

}  // namespace kiln
