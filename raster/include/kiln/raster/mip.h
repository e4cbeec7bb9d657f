// MIP chains: each level half the size of the previous one, filtered properly.
//
// Level k is max(1, W >> k) by max(1, H >> k) (the OpenGL / Direct3D / OpenImageIO rule), down
// to 1x1. Each level is computed from the previous one by a separable resampling filter whose
// footprint follows the true size ratio of each axis (W_k / W_k+1, exactly 2 for even sizes,
// e.g. 7/3 for odd 7), so odd sizes shift nothing and lose nothing:
// - Box: the exact area average. For an even size this is the 2x2 box; for an odd size each
//   output texel averages the input texels its area overlaps, weighted by the overlap
//   (polyphase box, as in NVIDIA's "Non-Power-of-Two Mipmapping", 2005).
// - Kaiser: sinc windowed by a Kaiser window (beta 4), radius 3 output texels (sharper, as
//   NVIDIA Texture Tools' default).
// - Lanczos: Lanczos-3 (sinc windowed by sinc, radius 3 output texels).
// Weights are normalized per output texel, so a constant image stays exactly constant.
//
// Values are filtered as stored in memory, which is linear light (image.h decodes sRGB files on
// read and encodes on write): averaging a black/white checkerboard gives linear 0.5, which an
// sRGB file stores as code 188, not 128.
// Alpha (the last channel of 2- and 4-channel images) is straight: colors are filtered
// premultiplied by alpha and divided back, so fully transparent texels never tint their
// neighbours. With preserve_alpha_coverage, each level's alpha is then scaled so the fraction
// of texels with alpha >= alpha_cutoff equals level 0's (Castano, "Computing Alpha Mipmaps",
// 2010): alpha-tested foliage does not thin out with distance.
// Normal maps (normal_map): channels 0..2 hold n * 0.5 + 0.5; each level is renormalized to unit
// length after filtering (a zero average becomes +z).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/raster/image.h"
#include "kiln/raster/sample.h"

namespace kiln {

enum class MipFilter { Box, Kaiser, Lanczos };

struct MipOptions {
  MipFilter filter = MipFilter::Box;
  bool normal_map = false;
  bool preserve_alpha_coverage = true;  // only for images with alpha
  float alpha_cutoff = 0.5f;
  Wrap wrap = Wrap::Clamp;  // how filter taps past the border read (Repeat for tiling textures)
  int max_levels = 0;       // 0 = down to 1x1
};

// "box" | "kaiser" | "lanczos"; throws kiln::Error otherwise.
MipFilter parse_mip_filter(const std::string& name);

// The next level of `image` (see above). A 1x1 image returns itself.
Image downsample(const Image& image, const MipOptions& options = {});

// levels[0] is a copy of `image`. Throws kiln::Error for an empty image or a normal map with
// fewer than 3 channels.
std::vector<Image> build_mip_chain(const Image& image, const MipOptions& options = {});

// The file of level k in a per-level layout: "dir/name.png" -> "dir/name.mip<k>.png".
std::filesystem::path mip_level_path(const std::filesystem::path& path, int level);

}  // namespace kiln
