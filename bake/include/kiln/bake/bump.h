// Bump to normal (the lecture's "Bump mapping"; glTF has no bump slot, so heights become normal
// maps). A height map h in the low's UVs displaces the surface along its normal by S h world
// units; the perturbed normal is n' = normalize(N - S grad_s h), grad_s h = h_u grad u + h_v grad v
// the surface gradient of h (Blinn 1978; Mikkelsen 2020, "Surface Gradient-Based Bump Mapping"),
// with grad u, grad v the world-space gradients of the UV parametrization on each triangle. The
// slope therefore uses the world-space size of each texel: the same height map gives the same
// normals at any resolution and on any UV layout. n' is then expressed in the low's own tangent
// frame (MikkTSpace, decoded as kiln's normal maps are: n_t = [T B N]^-1 n') and stored 0.5 n + 0.5.
//
// Two-channel normal maps (`--channels 2`): a tangent-space normal has z >= 0, so (x, y) alone
// determine it and the consumer rebuilds z = sqrt(1 - x² - y²) (the "normal perturbation stored
// as (r, g)" of BC5/3Dc compressed textures). In memory such a map has 2 channels, r = 0.5 x +
// 0.5 and g = 0.5 y + 0.5, exactly the 3-channel map's first two. In files:
// - EXR: two channels, R and G;
// - PNG, TIFF and every other format: RGB with B = 0. PNG has no red-green type (its
//   two-channel type is grey + alpha, which Unreal, Unity, Godot and texconv import as
//   R = G = B = x, A = y, so the normal would come out wrong without a custom swizzle), while
//   all of them build BC5 (and Unity's DXT5nm) from the R and G of an RGB file. B = 0 stands for
//   z = -1, which no tangent-space normal has, so such a file cannot be mistaken for a
//   3-channel map (kiln compare reads B = 0 texels as two-channel).
#pragma once

#include <filesystem>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"

namespace kiln {

struct BumpSettings {
  double height_scale = 1;  // S: world units per height unit
  int uv_set = 0;
  bool normal_y_down = false;  // DirectX green
  int supersample = 1;
};

// h_u, h_v by central differences of `height` (1 channel used) in texel units, one-sided where a
// neighbour is outside the image. The map has height's size; texels outside the low's charts are
// (0.5, 0.5, 1) (the flat normal). Throws kiln::Error when no object has the UV set.
Image bump_to_normal(const Model& low, const Image& height, const BumpSettings& settings);

// Image space only: n = normalize(-strength h_x, -strength h_y, 1), h_x, h_y per texel (x right,
// y up in the image's v), for a height map without a mesh.
Image bump_to_normal_image(const Image& height, double strength, bool normal_y_down);

// The (r, g) of a 3-channel tangent-space normal map (see above). Throws kiln::Error for fewer
// than 3 channels.
Image two_channel_normal(const Image& normal);

// What a file at `path` holds of a two-channel map `rg`: itself for .exr, else RGB with B = 0.
Image two_channel_normal_file(const Image& rg, const std::filesystem::path& path);

// z = sqrt(1 - x² - y²) of an encoded (r, g), re-encoded 0.5 z + 0.5 (the consumer's rebuild;
// 0.5 where x² + y² > 1).
double rebuilt_normal_b(double r, double g);

}  // namespace kiln
