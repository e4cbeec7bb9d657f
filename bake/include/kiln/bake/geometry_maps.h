// Maps computed from the low mesh's own attributes through the G-buffer (no rays).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

// A baked map and how it is meant to be stored.
struct BakedMap {
  std::string name;       // the map name of --maps ("position", "normal-object", ...)
  Image image;
  PixelType type;         // default file pixel type
  std::string extension;  // default file extension, with the dot
  bool pad = true;        // padding applies (false for coverage, id masks)
  std::vector<std::string> warnings;
};

// position: object-space position (xyz, float EXR); texel value = mean over covered samples.
BakedMap bake_position(const Model& low, const GBuffer& gbuffer);
// normal-object: unit interpolated normal, encoded n * 0.5 + 0.5 (16-bit PNG).
BakedMap bake_normal_object(const Model& low, const GBuffer& gbuffer);
// coverage: fraction of the texel's samples covered (float EXR, 1 channel). Never padded.
BakedMap bake_coverage(const GBuffer& gbuffer);
// color: interpolated vertex color, RGBA (sRGB PNG). Objects without colors bake white, with a warning.
BakedMap bake_vertex_color(const Model& low, const GBuffer& gbuffer);

// A map evaluated at each G-buffer sample's point on a surface (the high's hit, or the low's own
// sample): hits[i] belongs to gbuffer.samples[i], triangle == kNoTriangle for uncovered or missed.
// `filled`: texels with at least one hit (padding grows from them); `misses`: covered texels
// without any.
struct SurfaceMap {
  BakedMap map;
  std::vector<uint8_t> filled;
  size_t misses = 0;
  std::vector<std::string> warnings;
};

// Signed mean curvature H = (k1 + k2) / 2 of every vertex of every object of `model`, in world
// space (each object's transform applied), per object and position index (bake/src/curvature.cpp:
// Meyer, Desbrun, Schroeder & Barr 2003, cotangent Laplacian over mixed Voronoi areas). Positive
// where the surface is convex about its normals (a sphere of radius r with outward normals:
// 1/r). Positions equal in all coordinates are welded first, so split seams are not boundaries.
// Always finite: boundary, non-manifold and degenerate vertices take the mean of their regular
// neighbours (0 without any); zero-area triangles contribute nothing; |H| * (object's bbox
// diagonal) below 1e-9 is snapped to 0, so a plane is exactly 0.
std::vector<std::vector<double>> vertex_mean_curvature(const Model& model);

// curvature: H interpolated at each hit, averaged over the texel's hits, stored 0.5 + H * scale
// clamped to [0,1] (1 channel, 16-bit PNG, 0.5 = flat, also outside the charts). scale <= 0: automatic, 0.5 / the 99th
// percentile of |H| over the filled texels (so 99% of them are unclamped; 1 when they are all
// flat). The scale used is returned in `scale`.
struct CurvatureMap : SurfaceMap {
  double scale = 0;
};
CurvatureMap bake_curvature(const Model& surface, const GBuffer& gbuffer, const std::vector<TexelSample>& hits,
                            double scale = 0);
// The same in two steps (a tiled bake encodes once the whole image is assembled): each filled
// texel's mean H (`k`, row-major), then its encoding at `scale` (<= 0: automatic, as above).
struct CurvatureValues {
  std::vector<double> k;
  std::vector<uint8_t> filled;
  size_t misses = 0;
};
CurvatureValues curvature_values(const Model& surface, const GBuffer& gbuffer, const std::vector<TexelSample>& hits);
CurvatureMap encode_curvature(const CurvatureValues& values, int width, int height, double scale = 0);

// id: a flat colour per object or per material, never filtered.
enum class IdSource { Object, Material };
// "object" | "material"; throws kiln::Error otherwise.
IdSource parse_id_source(const std::string& name);
// The colour of a name (8-bit sRGB), fixed across runs, meshes and platforms: h = FNV-1a 32-bit
// of the name's bytes; hue = (h mod 24) * 15 degrees, saturation = {0.85, 0.55}[(h / 24) mod 2],
// value = {0.95, 0.7}[(h / 48) mod 2]: one of 96 colours at least 15 degrees of hue, or a clearly
// different saturation or value, apart. Distinct names can share a colour (about 1 in 96 per
// pair); bake_id warns when two in one map do.
std::array<uint8_t, 3> id_color(const std::string& name);
// id: each texel takes the id (object name, or material name; "" for a triangle without a
// material) held by most of its hit samples (ties: the one met first in sample order), never a
// blend, coloured by id_color (8-bit sRGB PNG). Pad it with PaddingMode::Jump (nearest value).
SurfaceMap bake_id(const Model& surface, const GBuffer& gbuffer, const std::vector<TexelSample>& hits,
                   IdSource source = IdSource::Object);

}  // namespace kiln
