// Reaction-diffusion textures grown on the surface itself (Turk 1991, "Generating Textures on
// Arbitrary Surfaces Using Reaction-Diffusion"; Witkin & Kass 1991): the pattern is simulated on a
// mesh of the surface, not in UV space, so it has no UV seams and its spots have one size in world
// units whatever the UV stretch. The map looks the simulated pattern up at each texel sample's
// surface point.
//
// The system is Gray-Scott (Pearson 1993, "Complex Patterns in a Simple System"):
//   du/dt = D_u lap u - u v^2 + F (1 - u)
//   dv/dt = D_v lap v + u v^2 - (F + K) v,        D_v = D_u / 2,
// started from u = 1, v = 0 with blobs of (u, v) = (0.5, 0.25) where seeded gradient noise is
// high, and integrated with explicit Euler for `duration` time units.
//
// Wavelength. The pattern's wavelength is defined as 1 / f_mean, f_mean the power-weighted mean
// spatial frequency |k| of v minus its mean (pattern_wavelength below). Scaling space by a leaves
// Gray-Scott unchanged when D scales by a^2, so the wavelength is proportional to sqrt(D_u). It is
// calibrated per feed and kill: the same system runs on a periodic grid of unit spacing with
// D_u = kGridDiffusion (simulate_rd_grid) and its wavelength L0 (in cells) is measured; the surface
// then gets D_u = kGridDiffusion (scale / L0)^2, so its pattern has wavelength `scale` in world
// units.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "kiln/mesh/math.h"
#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"

namespace kiln {

struct SurfaceRdSettings {
  double feed = 0.0367, kill = 0.0649;  // F, K: spots that divide until they fill the surface
  double scale = 0.1;                   // the wavelength (1 / mean spatial frequency) in world units
  uint32_t seed = 0;                    // another seed, another pattern of the same wavelength
  double duration = 6000;               // time units of the reaction (steps * dt)
  size_t max_vertices = 2'000'000;      // refuse a simulation mesh larger than this
};

// Valid ranges of the settings; check_rd_settings throws kiln::Error naming the first one out.
inline constexpr double kRdMaxFeed = 0.1, kRdMaxKill = 0.1;
void check_rd_settings(const SurfaceRdSettings& settings);

// D_u of the calibration grid (unit spacing): its explicit step of 1 time unit is stable
// (dt D_u max|L_ii| = 0.8, L the 5-point Laplacian) and its patterns are about 10 cells long.
inline constexpr double kGridDiffusion = 0.2;

// The wavelength of a pattern sampled on a width x height grid, dx and dy world units apart (x
// along rows): 1 / the power-weighted mean of |k| over the 2D DFT of the values minus their mean,
// k in cycles per world unit (DC left out). periodic = false: a Hann window first, for a region
// cut out of a larger pattern. 0 when the values are constant.
double pattern_wavelength(const std::vector<float>& values, int width, int height, double dx, double dy, bool periodic);

// Gray-Scott on a size x size periodic grid of unit spacing, D_u = kGridDiffusion, dt = 1.
struct RdGrid {
  int size = 0, steps = 0;
  std::vector<float> v;   // row-major
  double wavelength = 0;  // pattern_wavelength of v, in cells
};
RdGrid simulate_rd_grid(double feed, double kill, int size, uint32_t seed, double duration);

// What the surface simulation did, for the report.
struct SurfaceRdStats {
  size_t vertices = 0, triangles = 0;  // of the simulation mesh
  int refinements = 0;                 // rounds of edge bisection
  double edge_length = 0;              // the longest edge allowed (world units)
  int steps = 0;
  double dt = 0;                       // time step; steps * dt = duration
  double diffusion_u = 0;              // D_u (world units^2 per time unit)
  double grid_wavelength = 0;          // the calibration grid's wavelength L0 in cells
  double scale = 0;                    // the wavelength asked for (world units)
  double v_min = 0, v_max = 0;         // the range of v the map maps to 0..1
};

// The simulated pattern on a surface: the simulation mesh (each object's triangles, welded
// (kiln/mesh/weld.h), in world space, refined until no edge is longer than edge_length) and v on
// its vertices, looked up at points of the input surface.
class SurfaceReactionDiffusion {
 public:
  // v interpolated at the point with barycentrics (b1, b2) of triangle `triangle` of object
  // `object` of the surface that was simulated (b0 = 1 - b1 - b2).
  double value(uint32_t object, uint32_t triangle, double b1, double b2) const;
  // The same mapped from v_min..v_max to 0..1.
  double normalized(uint32_t object, uint32_t triangle, double b1, double b2) const;

  std::vector<Vec3> positions;  // simulation mesh, world space
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<float> v;         // per simulation vertex
  SurfaceRdStats stats;

  // The refinement tree: a node per input triangle (roots, in object and triangle order), each
  // split into 2..4 children per bisection round; leaves are the simulation triangles.
  struct Node {
    std::array<uint32_t, 3> corners;  // simulation vertices
    uint32_t first_child = 0;
    uint8_t children = 0;
    std::array<uint8_t, 3> from;  // corners in the parent: 0..2 its corner c, 3..5 the midpoint of its edge (c-3, c-2)
  };
  std::vector<Node> nodes;
  std::vector<uint32_t> object_roots;  // first root of each object
};

// Simulates the pattern on `surface`. Edges of the simulation mesh are at most
// clamp(texel_footprint, scale / 16, scale / 8): short enough to carry the pattern (eight or more
// vertices per wavelength) and to resolve it at the map's texel size, but never shorter than a
// sixteenth of a wavelength, since a pattern of that wavelength interpolated linearly between
// points 1/16 apart is already smooth at any texel size. Throws kiln::Error when the settings are
// out of range, when feed and kill form no pattern (the calibration grid decays to uniform), or
// when the mesh would need more than max_vertices vertices. progress: per step.
SurfaceReactionDiffusion simulate_reaction_diffusion(const Model& surface, const SurfaceRdSettings& settings,
                                                     double texel_footprint, const ProgressFn& progress = {});

}  // namespace kiln
