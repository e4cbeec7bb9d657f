// Projector lights (kiln/bake/scene.h, "Projectors"): a spot light's slide as a pinhole
// projection. The light is the centre of projection looking along its direction; the slide lies
// on the image plane one unit in front, tan(fov/2) wide to either side, so a point x at
// w = x - position lands at (w·r, w·u) / (w·d) on that plane: perspective-correct by
// construction (the division by depth), which no affine map of the receiver's UVs would be.
#include <cmath>
#include <filesystem>

#include "kiln/bake/scene.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/sample.h"
#include "plan_internal.h"

namespace kiln {

namespace {

// The projector's camera: unit axis d, image right r and up u (r = d × u, so with d = -Z and
// u = +Y, r = +X: the image's left is on the left seen from behind the light), and the
// half-extents of the image plane at unit depth.
struct ProjectorFrame {
  Vec3 d, r, u;
  double half_w = 0, half_h = 0;
};

ProjectorFrame frame_of(const Light& l) {
  const Light::Projector& p = *l.projector;
  ProjectorFrame f;
  f.d = l.direction;
  f.u = normalize(p.up - f.d * dot(p.up, f.d));
  f.r = cross(f.d, f.u);
  f.half_w = std::tan(p.fov_deg * M_PI / 360);
  const double aspect = p.slide.width > 0 ? double(p.slide.height) / p.slide.width : 1.0;
  f.half_h = f.half_w * aspect;
  return f;
}

std::string light_label(const Scene& s, size_t i) {
  return (s.source.empty() ? std::string("scene") : s.source.string()) + ": light " + std::to_string(i) + " ('" +
         s.lights[i].name + "')";
}

}  // namespace

std::optional<Vec2> projector_uv(const Light& l, Vec3 x) {
  if (!l.projector) return std::nullopt;
  const ProjectorFrame f = frame_of(l);
  const Vec3 w = x - l.position;
  const double z = dot(w, f.d);
  if (!(z > 0)) return std::nullopt;
  const double s = dot(w, f.r) / z, t = dot(w, f.u) / z;
  const Vec2 uv{0.5 + s / (2 * f.half_w), 0.5 + t / (2 * f.half_h)};
  if (!(uv.x >= 0 && uv.x <= 1 && uv.y >= 0 && uv.y <= 1)) return std::nullopt;
  return uv;
}

Vec3 projector_tint(const Light& l, Vec3 x) {
  if (!l.projector) return {1, 1, 1};
  const Image& slide = l.projector->slide;
  std::optional<Vec2> uv = projector_uv(l, x);
  if (!uv || slide.empty()) return {};
  float texel[4] = {0, 0, 0, 0};
  sample_bilinear(slide, *uv, Wrap::Clamp, Wrap::Clamp, texel);
  if (slide.channels < 3) return {texel[0], texel[0], texel[0]};
  return {texel[0], texel[1], texel[2]};
}

void load_projector_images(Scene& scene) {
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    Light& l = scene.lights[i];
    if (!l.projector || !l.projector->slide.empty()) continue;
    const std::string what = light_label(scene, i) + ": projector image '" + l.projector->image + "'";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(l.projector->file, ec))
      throw Error(what + ": " + l.projector->file.string() + ": file not found");
    try {
      l.projector->slide = read_image(l.projector->file);
    } catch (const Error& e) {
      throw Error(what + ": " + e.what());
    }
  }
}

namespace detail {

// The box is outside the frustum when all its corners are on the outer side of one of its
// planes: behind the light, or beyond one of the four edges of the image (conservative: a box
// that straddles two planes is kept).
bool outside_projector_frustum(const Light& l, const Bounds3& box) {
  if (!l.projector || box.empty()) return false;
  const ProjectorFrame f = frame_of(l);
  // Inward plane normals through the light: w·n >= 0 inside.
  const Vec3 planes[5] = {f.d, f.d * f.half_w + f.r, f.d * f.half_w - f.r, f.d * f.half_h + f.u, f.d * f.half_h - f.u};
  for (const Vec3& n : planes) {
    bool all_out = true;
    for (int c = 0; c < 8 && all_out; ++c) {
      Vec3 p{c & 1 ? box.hi.x : box.lo.x, c & 2 ? box.hi.y : box.lo.y, c & 4 ? box.hi.z : box.lo.z};
      all_out = dot(p - l.position, n) < 0;
    }
    if (all_out) return true;
  }
  return false;
}

}  // namespace detail

}  // namespace kiln
