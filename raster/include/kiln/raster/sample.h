// Reading images back: nearest, bilinear and trilinear lookups with per-axis wrap modes.
//
// Conventions (the same as rasterize.h): UVs are kiln's (v up). Texel (x, y), row y counted from
// the top, has its center at u = (x + 1/2) / W, v = 1 - (y + 1/2) / H, and covers
// [x/W, (x+1)/W] x [1 - (y+1)/H, 1 - y/H].
// - nearest: the texel whose square holds the UV, x = floor(u W), y = floor((1 - v) H).
// - bilinear: with s = u W - 1/2 and t = (1 - v) H - 1/2 (continuous texel coordinates, so an
//   integer s, t is a texel center), i = floor(s), f = s - i (likewise j, g), the result is
//   lerp(lerp(T[i][j], T[i+1][j], f), lerp(T[i][j+1], T[i+1][j+1], f), g) with
//   lerp(a, b, f) = a + f (b - a). At a texel center it returns that texel exactly; it
//   reproduces any function bilinear in (u, v) exactly away from wrapped borders.
//   (The lecture notes' BilinearLookup ends in colour1 + sParm * (colour1 - colour0), which
//   extrapolates past colour1; the correct blend is colour0 + sParm * (colour1 - colour0). Its
//   truncation i = int(s) without the half-texel shift also samples texel corners, not centers.)
// - Wrap modes act on the integer texel index of each axis, as OpenGL's: Repeat (index mod W),
//   Clamp (clamp to [0, W-1], "clamp to edge": never reads a border color), Mirror (mirrored
//   repeat with period 2W: index W reads W-1, index -1 reads 0).
// - trilinear: a mip chain (mip.h: level k is max(1, W >> k) by max(1, H >> k)); the LOD is
//   log2 of the larger length of the UV derivatives measured in level-0 texels (the OpenGL 4.6
//   scale factor rho, section 8.14.1), clamped to [0, levels - 1]; the result is the linear
//   blend of bilinear lookups in the two nearest levels. (The notes blend by distance between
//   hand-picked "near" and "far" planes; derivatives make the LOD follow the real footprint.)
// Results have image.channels floats. Non-finite UVs read texel (0, 0).
#pragma once

#include <vector>

#include "kiln/mesh/math.h"
#include "kiln/raster/image.h"

namespace kiln {

enum class Wrap { Repeat, Clamp, Mirror };
enum class Filter { Nearest, Bilinear, Trilinear };

// An affine map of the UVs applied before a lookup (a texture's KHR_texture_transform; see
// kiln/raster/texture.h): uv' = (a u + b v + c, d u + e v + f), derivatives by its linear part.
struct UvTransform {
  double a = 1, b = 0, c = 0, d = 0, e = 1, f = 0;
  bool identity() const { return a == 1 && b == 0 && c == 0 && d == 0 && e == 1 && f == 0; }
  Vec2 apply(Vec2 uv) const { return {a * uv.x + b * uv.y + c, d * uv.x + e * uv.y + f}; }
  Vec2 apply_linear(Vec2 v) const { return {a * v.x + b * v.y, d * v.x + e * v.y}; }
};

struct SampleOptions {
  Filter filter = Filter::Bilinear;
  Wrap wrap_u = Wrap::Repeat, wrap_v = Wrap::Repeat;
  UvTransform transform;  // applied by sample(), not by the single-filter functions
};

// The texel index an integer index `i` reads on an axis of `size` texels.
int wrap_index(int i, int size, Wrap wrap);

void sample_nearest(const Image& image, Vec2 uv, Wrap wrap_u, Wrap wrap_v, float* out);
void sample_bilinear(const Image& image, Vec2 uv, Wrap wrap_u, Wrap wrap_v, float* out);
// Bilinear lookups in levels floor(lod) and floor(lod) + 1, blended by the fraction; lod is
// clamped to [0, levels - 1]. Throws kiln::Error for an empty chain.
void sample_lod(const std::vector<Image>& levels, Vec2 uv, double lod, Wrap wrap_u, Wrap wrap_v, float* out);
// The LOD of a footprint with UV derivatives duv_dx, duv_dy (per screen or texel step) on a
// level-0 image of width x height: log2(max(|duv_dx * (W, H)|, |duv_dy * (W, H)|)), -inf for a
// zero footprint (callers clamp).
double lod_from_derivatives(Vec2 duv_dx, Vec2 duv_dy, int width, int height);
void sample_trilinear(const std::vector<Image>& levels, Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, Wrap wrap_u, Wrap wrap_v,
                      float* out);

// Dispatch on options.filter after options.transform: Nearest and Bilinear read levels[0];
// Trilinear uses the derivatives.
void sample(const std::vector<Image>& levels, Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, const SampleOptions& options,
            float* out);

}  // namespace kiln
