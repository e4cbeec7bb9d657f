// Analytic UV projections (the lecture notes on textures and mipmaps, "Analytic Solution:
// Spherical coordinates"), with the seam and the poles handled.
//
// Spherical, about center c and axis a (with a right-handed frame e1, e2, a):
//   theta = atan2(y, x), phi = asin(z / r),  s = theta / 2pi + 1/2,  t = phi / pi + 1/2
// where (x, y, z) are the coordinates of p - c in that frame. Cylindrical keeps s and takes t
// from the height along the axis, 0 at the lowest point of the mesh and 1 at the highest.
//
// Seam: s jumps from 1 to 0 at theta = +-pi. A triangle whose corners straddle the seam gets
// the s of its low corners raised by one period, so no triangle spans the texture; its s then
// reaches past 1 and the rasterizer lays it periodically onto both edges of the texture
// (raster/rasterize.h), which makes the map seamless under repeat wrapping. Every triangle is
// shifted so its smallest s lies in [0, 1): a position on the seam gets s = 1 in the triangles
// east of it and s = 0 in those west of it (two UV corners).
//
// Poles: a corner on the axis (distance to it below 1e-9 of the mesh size) has no defined s;
// it takes the mean s of the triangle's other corners, so the pole fan does not smear. A
// triangle that lies across the axis (its corners spread over more than a quarter turn after
// unwrapping) has its corner nearest the axis treated as a pole, repeatedly, so no triangle
// spans more than a quarter of the texture in s.
#pragma once

#include <optional>

#include "kiln/mesh/model.h"

namespace kiln {

enum class ProjectionKind { Spherical, Cylindrical };

struct ProjectionOptions {
  ProjectionKind kind = ProjectionKind::Spherical;
  std::optional<Vec3> center;  // default: center of the model's bounding box
  Vec3 axis{0, 0, 1};          // the pole direction (t grows along it); need not be unit
  int uv_set = 0;              // written here; sets below it are created empty-filled if absent
};

struct ProjectionStats {
  size_t seam_triangles = 0;  // triangles unwrapped across the seam
  size_t pole_corners = 0;    // corners on the axis that took their neighbours' mean s
  size_t axis_triangles = 0;  // triangles across the axis whose nearest corners were treated as poles
};

// Replaces UV set options.uv_set of every object. Object positions are used as stored (object
// space). Throws kiln::Error for a zero axis or non-finite center.
ProjectionStats project(Model& model, const ProjectionOptions& options);

// The (s, t) of one point, without seam or pole handling (theta = +-pi gives s = 1 or 0 by the
// sign of y, as atan2 does). Exposed for tests and for checking baked maps.
Vec2 spherical_st(Vec3 p, Vec3 center, Vec3 axis);

}  // namespace kiln
