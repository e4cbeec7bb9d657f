// Quality measures of a UV layout, the numbers `kiln param --report` prints.
//
// Stretch follows Sander, Snyder, Gortler & Hoppe 2001, "Texture Mapping Progressive Meshes":
// for a triangle with 3D corners q_i and UV corners p_i = (s_i, t_i), the affine map from UV to
// the surface has partial derivatives S_s, S_t; with a = S_s.S_s, b = S_s.S_t, c = S_t.S_t its
// singular values are Gamma, gamma = sqrt(((a + c) +- sqrt((a - c)^2 + 4b^2)) / 2).
//   L2(T) = sqrt((Gamma^2 + gamma^2) / 2),  Linf(T) = Gamma
//   L2(M) = sqrt(sum L2(T)^2 A3(T) / sum A3(T)),  Linf(M) = max Linf(T)
// and both are multiplied by sqrt(sum A2 / sum A3) so that 1.0 means isometric up to one global
// scale (a uniformly scaled atlas scores 1.0, and never below: Cauchy-Schwarz).
// Angle distortion is the 3D-area-weighted mean of |log(Gamma / gamma)| (0 = conformal).
#pragma once

#include <cstddef>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln {

struct TriangleStretch {
  double area3d = 0;        // surface area
  double area2d = 0;        // signed UV area: > 0 counter-clockwise (same side as the surface normal)
  double sigma_max = 0;     // Gamma, of the UV -> surface map
  double sigma_min = 0;     // gamma
  double l2_squared = 0;    // (Gamma^2 + gamma^2) / 2
};

// The singular values of one triangle's UV -> surface map. area2d == 0 (degenerate UVs) leaves
// the sigmas 0; never NaN for finite input.
TriangleStretch triangle_stretch(const Vec3 q[3], const Vec2 p[3]);

struct UvMetrics {
  size_t triangles = 0;         // measured (objects that have the UV set)
  size_t degenerate_3d = 0;     // zero surface area: carry no weight
  size_t degenerate_uv = 0;     // positive surface area but zero UV area (infinite stretch): excluded from stretch
  size_t flipped = 0;           // negative UV area: mirrored against the surface orientation
  double stretch_l2 = 1.0;      // normalized as above; 1.0 when nothing was measured
  double stretch_linf = 1.0;
  double angle_distortion = 0.0;
  double utilization = 0.0;     // UV area of non-flipped triangles / atlas area (the unit square)
  // Length of interior edges whose two sides have different UVs / length of all edges; edges of
  // the welded surface (kiln/mesh/weld.h), so vertices split at UV seams are one vertex.
  double seam_ratio = 0.0;
  double seam_length = 0.0;     // the length of those cut edges (world units, through the transforms)
  size_t overlaps = 0;          // texels whose center more than one triangle covers (count_overlapping_texels)
};

// Measures UV set `uv_set` of every object that has it. Positions go through each object's
// transform, so objects of one lightmap are weighed in one space. width/height: the texel grid
// for the overlap count (0 skips it).
UvMetrics measure_uvs(const Model& model, int uv_set, int width, int height);

// Texels of a width x height texture (conventions of raster/rasterize.h: texel center
// u = (x + 1/2) / W, v = 1 - (y + 1/2) / H, repeat wrapping) whose center is covered by more than
// one triangle. Coverage is exact: UVs snapped to 1/256 texel, 64-bit edge functions, top-left
// rule, so triangles sharing an edge or a vertex never both claim a center.
size_t count_overlapping_texels(const Model& model, int uv_set, int width, int height);

// Same on bare triangles (UVs in [0,1]^2 plus periodic copies), for tests and the atlas builder.
size_t count_overlapping_texels(const std::vector<std::array<Vec2, 3>>& triangles, int width, int height);

}  // namespace kiln
