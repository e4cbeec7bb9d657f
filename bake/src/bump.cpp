#include "kiln/bake/bump.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "kiln/mesh/error.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

namespace {

// dh/du, dh/dv (per unit of u and v) at texel (x, y), v pointing up (image rows go down).
void height_gradient(const Image& h, int x, int y, double& hu, double& hv) {
  auto at = [&](int xx, int yy) { return double(*h.at(std::clamp(xx, 0, h.width - 1), std::clamp(yy, 0, h.height - 1))); };
  const int xl = std::max(x - 1, 0), xr = std::min(x + 1, h.width - 1);
  const int yu = std::max(y - 1, 0), yd = std::min(y + 1, h.height - 1);
  hu = xr > xl ? (at(xr, y) - at(xl, y)) / (double(xr - xl) / h.width) : 0.0;
  hv = yd > yu ? (at(x, yu) - at(x, yd)) / (double(yd - yu) / h.height) : 0.0;
}

void encode(float* px, Vec3 n, bool y_down) {
  if (y_down) n.y = -n.y;
  px[0] = float(0.5 * n.x + 0.5), px[1] = float(0.5 * n.y + 0.5), px[2] = float(0.5 * n.z + 0.5);
}

// The world-space gradients of u and v on a triangle (in its plane), and its unit face normal.
struct UvGradients {
  Vec3 gu, gv, face;
  bool ok = false;
};

UvGradients uv_gradients(const Object& o, size_t t, int set) {
  UvGradients g;
  const Vec3 p0 = o.corner_position(t, 0), e1 = o.corner_position(t, 1) - p0, e2 = o.corner_position(t, 2) - p0;
  const Vec2 t0 = o.uvs[set].at(t, 0), d1 = o.uvs[set].at(t, 1) - t0, d2 = o.uvs[set].at(t, 2) - t0;
  const Vec3 n = cross(e1, e2);
  const double a2 = dot(n, n);
  if (!(a2 > 0) || !std::isfinite(a2)) return g;
  // u(p0 + x) = u0 + grad u . x for x in the plane: grad u = (d1.x (e2 x n) + d2.x (n x e1)) / |n|^2.
  const Vec3 c2 = cross(e2, n) * (1 / a2), c1 = cross(n, e1) * (1 / a2);
  g.gu = c2 * d1.x + c1 * d2.x;
  g.gv = c2 * d1.y + c1 * d2.y;
  g.face = n * (1 / std::sqrt(a2));
  g.ok = std::isfinite(dot(g.gu, g.gu) + dot(g.gv, g.gv));
  return g;
}

}  // namespace

Image bump_to_normal(const Model& low_in, const Image& height, const BumpSettings& st) {
  if (height.width < 1 || height.height < 1 || height.channels < 1) throw Error("height map: empty image");
  if (!std::isfinite(st.height_scale)) throw Error("height scale must be finite");
  Model low = low_in;
  size_t with_uvs = 0;
  for (Object& o : low.objects) {
    if (!o.has_uvs(st.uv_set)) continue;
    ++with_uvs;
    if (o.normals.empty()) compute_vertex_normals(o);
    if (o.tangents.empty() || st.uv_set != 0) compute_tangents(o, st.uv_set);
  }
  if (!with_uvs) throw Error((low.source.empty() ? std::string("low mesh") : low.source.string()) + ": no UV set " +
                             std::to_string(st.uv_set) + " to read the height map in");
  RasterOptions ro;
  ro.width = height.width;
  ro.height = height.height;
  ro.uv_set = st.uv_set;
  ro.supersample = st.supersample;
  const GBuffer g = rasterize(low, ro);
  std::vector<std::vector<UvGradients>> grads(low.objects.size());
  for (size_t o = 0; o < low.objects.size(); ++o)
    if (low.objects[o].has_uvs(st.uv_set))
      for (size_t t = 0; t < low.objects[o].triangles.size(); ++t) grads[o].push_back(uv_gradients(low.objects[o], t, st.uv_set));

  Image out(height.width, height.height, 3);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      double hu, hv;
      height_gradient(height, x, y, hu, hv);
      Vec3 sum{};
      int n = 0;
      for (int s = 0; s < g.samples_per_texel; ++s) {
        const TexelSample& ts = g.sample(x, y, s);
        if (!ts.covered()) continue;
        const Object& o = low.objects[ts.object];
        const UvGradients& ug = grads[ts.object][ts.triangle];
        if (!ug.ok) continue;
        const double b1 = ts.b1, b2 = ts.b2, b0 = 1 - b1 - b2;
        auto lerp = [&](Vec3 a, Vec3 b, Vec3 c) { return a * b0 + b * b1 + c * b2; };
        const Vec3 N = normalize(lerp(o.normals.at(ts.triangle, 0), o.normals.at(ts.triangle, 1), o.normals.at(ts.triangle, 2)));
        const Vec4 &t0 = o.tangents.at(ts.triangle, 0), &t1 = o.tangents.at(ts.triangle, 1), &t2 = o.tangents.at(ts.triangle, 2);
        const Vec3 T = lerp(t0.xyz(), t1.xyz(), t2.xyz());
        const double sign = (t0.w * b0 + t1.w * b1 + t2.w * b2) < 0 ? -1.0 : 1.0;
        const Vec3 B = cross(N, T) * sign;
        // The surface gradient lies in the face's plane; take it into the shading normal's plane.
        Vec3 grad = ug.gu * hu + ug.gv * hv;
        grad = grad - N * dot(grad, N);
        const Vec3 np = normalize(N - grad * st.height_scale);
        // n_t = [T B N]^-1 n' by Cramer's rule, as the normal baker decodes.
        const Vec3 BxN = cross(B, N);
        const double det = dot(T, BxN);
        if (!(std::abs(det) > 1e-12) || !std::isfinite(det)) continue;
        Vec3 nt = Vec3{dot(np, BxN), dot(T, cross(np, N)), dot(T, cross(B, np))} * (1 / det);
        const double l = length(nt);
        if (!(l > 0) || !std::isfinite(l)) continue;
        sum += nt * (1 / l);
        ++n;
      }
      Vec3 v = n ? normalize(sum) : Vec3{0, 0, 1};
      if (!std::isfinite(v.x + v.y + v.z)) v = {0, 0, 1};
      encode(out.at(x, y), v, st.normal_y_down);
    }
  });
  return out;
}

Image bump_to_normal_image(const Image& height, double strength, bool y_down) {
  if (height.width < 1 || height.height < 1 || height.channels < 1) throw Error("height map: empty image");
  if (!std::isfinite(strength)) throw Error("strength must be finite");
  Image out(height.width, height.height, 3);
  tbb::parallel_for(0, height.height, [&](int y) {
    for (int x = 0; x < height.width; ++x) {
      double hu, hv;
      height_gradient(height, x, y, hu, hv);
      // Per texel, not per unit of u: strength 1 tilts a slope of one height unit per texel by 45°.
      encode(out.at(x, y), normalize(Vec3{-strength * hu / height.width, -strength * hv / height.height, 1}), y_down);
    }
  });
  return out;
}

Image two_channel_normal(const Image& normal) {
  if (normal.channels < 3) throw Error("a two-channel normal map is made from a 3-channel one, not " + std::to_string(normal.channels));
  Image rg(normal.width, normal.height, 2);
  rg.color_space = normal.color_space;
  for (size_t i = 0, n = size_t(normal.width) * normal.height; i < n; ++i) {
    rg.pixels[2 * i] = normal.pixels[i * normal.channels];
    rg.pixels[2 * i + 1] = normal.pixels[i * normal.channels + 1];
  }
  return rg;
}

Image two_channel_normal_file(const Image& rg, const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".exr" || rg.channels != 2) return rg;
  Image rgb(rg.width, rg.height, 3);
  rgb.color_space = rg.color_space;
  for (size_t i = 0, n = size_t(rg.width) * rg.height; i < n; ++i) {
    rgb.pixels[3 * i] = rg.pixels[2 * i];
    rgb.pixels[3 * i + 1] = rg.pixels[2 * i + 1];
  }
  return rgb;
}

double rebuilt_normal_b(double r, double g) {
  const double x = 2 * r - 1, y = 2 * g - 1;
  return 0.5 * std::sqrt(std::max(0.0, 1 - x * x - y * y)) + 0.5;
}

}  // namespace kiln
