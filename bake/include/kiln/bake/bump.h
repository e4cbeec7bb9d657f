// Bump to normal (the lecture's "Bump mapping"; glTF has no bump slot, so heights become normal
// maps). A height map h in the low's UVs displaces the surface along its normal by S h world
// units; the perturbed normal is n' = normalize(N - S grad_s h), grad_s h = h_u grad u + h_v grad v
// the surface gradient of h (Blinn 1978; Mikkelsen 2020, "Surface Gradient-Based Bump Mapping"),
// with grad u, grad v the world-space gradients of the UV parametrization on each triangle. The
// slope therefore uses the world-space size of each texel: the same height map gives the same
// normals at any resolution and on any UV layout. n' is then expressed in the low's own tangent
// frame (MikkTSpace, decoded as kiln's normal maps are: n_t = [T B N]^-1 n') and stored 0.5 n + 0.5.
#pragma once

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

}  // namespace kiln
