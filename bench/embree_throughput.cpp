// The baker's ray throughput against raw Embree 3 on the same rays (issue 5: the baker's overhead
// around Embree should stay under 30%).
//
//   embree_throughput [SIZE=1024] [AO_SAMPLES=32]
//
// On the golden bunny pair (tests/data/golden, Blender's ray settings): the primary rays of a
// SIZE² bake (coherent closest hits, one per covered texel) and AO rays (incoherent occlusion,
// cosine-distributed about the high's normal, 0.05 long). "raw" traces precomputed float rays
// in a tight loop (rtcIntersect1 / 8 / 16, rtcOccluded1 / 8 / 16) on scenes
// built like the baker's (robust for primary rays, the non-robust occlusion BVH for AO); "kiln" is the baker's own pass (detail::trace_primary,
// detail::bake_occlusion) with its ray generation, hit decoding and accumulation. Each on one
// thread and on every core; each figure is the fastest of five interleaved rounds.
#include <embree3/rtcore.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "../bake/src/embree_scene.h"
#include "../bake/src/primary_rays.h"
#include "../bake/src/ray_maps.h"
#include "../bake/src/sampling.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/tangents.h"
#include "kiln/raster/rasterize.h"

using namespace kiln;

namespace {

// The fastest of five rounds of each contender, the rounds interleaved: each pass is short (tens
// of milliseconds for primary rays), the first run of a pass also pays for cold caches and fresh
// pages, and this machine's speed drifts by tens of percent from minute to minute.
std::vector<double> fastest(const std::vector<std::function<void()>>& contenders) {
  std::vector<double> best(contenders.size(), INFINITY);
  for (int round = 0; round < 5; ++round)
    for (size_t c = 0; c < contenders.size(); ++c) {
      auto t0 = std::chrono::steady_clock::now();
      contenders[c]();
      best[c] = std::min(best[c], std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  return best;
}

// Rays in Embree's float layout, relative to the scene's centre.
struct FloatRay {
  float o[3], d[3], tfar;
};

struct RawScene {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  Vec3 offset;
  // robust: as the baker's primary-ray BVH; otherwise as its occlusion BVH (embree_scene.h).
  RawScene(const Model& m, bool robust) {
    Bounds3 b;
    for (const Object& o : m.objects)
      for (const Vec3& p : o.positions) b.extend(p);
    offset = b.center();
    if (robust) rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    for (const Object& o : m.objects) {
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, o.positions.size()));
      auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, o.triangles.size()));
      for (size_t i = 0; i < o.positions.size(); ++i) {
        Vec3 p = o.positions[i] - offset;
        v[3 * i] = float(p.x), v[3 * i + 1] = float(p.y), v[3 * i + 2] = float(p.z);
      }
      for (size_t t = 0; t < o.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) idx[3 * t + c] = o.triangles[t][c];
      rtcCommitGeometry(g);
      rtcAttachGeometry(scene, g);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
  }
  ~RawScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
  FloatRay ray(Vec3 o, Vec3 d, double tfar) const {
    Vec3 p = o - offset;
    return {{float(p.x), float(p.y), float(p.z)}, {float(d.x), float(d.y), float(d.z)}, float(tfar)};
  }
};

// One packet of `width` (8 or 16) rays from rays[first, first + n) through Embree's
// rtcIntersect<width> / rtcOccluded<width>.
template <int width, class RayHit>
void packet(const RawScene& s, const std::vector<FloatRay>& rays, size_t first, size_t n, bool occlusion,
            RTCIntersectContext& ctx) {
  alignas(64) RayHit rh;
  alignas(64) int valid[width];
  for (size_t k = 0; k < width; ++k) {
    const FloatRay& fr = rays[first + std::min(k, n - 1)];
    valid[k] = k < n ? -1 : 0;
    rh.ray.org_x[k] = fr.o[0], rh.ray.org_y[k] = fr.o[1], rh.ray.org_z[k] = fr.o[2];
    rh.ray.dir_x[k] = fr.d[0], rh.ray.dir_y[k] = fr.d[1], rh.ray.dir_z[k] = fr.d[2];
    rh.ray.tnear[k] = 0, rh.ray.tfar[k] = fr.tfar, rh.ray.time[k] = 0;
    rh.ray.mask[k] = ~0u, rh.ray.id[k] = unsigned(k), rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  }
  if constexpr (width == 16) {
    if (occlusion) rtcOccluded16(valid, s.scene, &ctx, &rh.ray);
    else rtcIntersect16(valid, s.scene, &ctx, &rh);
  } else {
    if (occlusion) rtcOccluded8(valid, s.scene, &ctx, &rh.ray);
    else rtcIntersect8(valid, s.scene, &ctx, &rh);
  }
}

// Traces rays [0, n) in blocks of 16: single rays (width 1) or packets of 8 or 16.
void trace_raw(const RawScene& s, const std::vector<FloatRay>& rays, bool occlusion, int width, bool coherent) {
  const size_t blocks = (rays.size() + 15) / 16;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks, 64), [&](const tbb::blocked_range<size_t>& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (size_t b = r.begin(); b != r.end(); ++b) {
      const size_t first = b * 16, n = std::min<size_t>(16, rays.size() - first);
      if (width == 16) {
        packet<16, RTCRayHit16>(s, rays, first, n, occlusion, ctx);
      } else if (width == 8) {
        packet<8, RTCRayHit8>(s, rays, first, std::min<size_t>(n, 8), occlusion, ctx);
        if (n > 8) packet<8, RTCRayHit8>(s, rays, first + 8, n - 8, occlusion, ctx);
      } else {
        for (size_t k = 0; k < n; ++k) {
          const FloatRay& fr = rays[first + k];
          RTCRayHit rh;
          rh.ray.org_x = fr.o[0], rh.ray.org_y = fr.o[1], rh.ray.org_z = fr.o[2];
          rh.ray.dir_x = fr.d[0], rh.ray.dir_y = fr.d[1], rh.ray.dir_z = fr.d[2];
          rh.ray.tnear = 0, rh.ray.tfar = fr.tfar, rh.ray.time = 0, rh.ray.mask = ~0u, rh.ray.id = 0, rh.ray.flags = 0;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          if (occlusion)
            rtcOccluded1(s.scene, &ctx, &rh.ray);
          else
            rtcIntersect1(s.scene, &ctx, &rh);
        }
      }
    }
  });
}

void row(const char* what, int threads, size_t rays, double sec, double raw_best) {
  double rate = rays / sec / 1e6;
  std::printf("%-34s %7d %11zu %8.3f %9.2f", what, threads, rays, sec, rate);
  if (raw_best > 0) std::printf("   %5.1f%%", 100.0 * (1.0 - rate / raw_best));
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int size = argc > 1 ? std::atoi(argv[1]) : 1024;
  const int ao_samples = argc > 2 ? std::atoi(argv[2]) : 32;
  const std::filesystem::path data = KILN_TEST_DATA;
  Model low = load_mesh(data / "golden/bunny_low.obj");
  Model high = load_mesh(data / "meshes/stanford-bunny.obj");
  RasterOptions ro;
  ro.width = ro.height = size;
  GBuffer g = rasterize(low, ro);
  detail::EmbreeScene scene(high, "high", {}, true);  // as a bake with AO builds it
  RawScene raw(high, true), raw_occlusion(high, false);
  RaySettings rs;
  rs.mode = RayMode::Extrusion;
  rs.extrusion = 0.005;
  rs.max_distance = 0.01;
  OcclusionSettings os;
  os.samples = ao_samples;
  os.distance = 0.05;

  // The rays the baker traces, precomputed (the same construction as primary_rays.cpp and
  // occlusion_maps.cpp, without the terminator lift, which changes no ray's cost).
  std::vector<FloatRay> primary, ao;
  const double eps = scene.epsilon();
  for (const TexelSample& s : g.samples) {
    if (!s.covered()) continue;
    detail::LowPoint lp = detail::low_point(low, s);
    primary.push_back(raw.ray(lp.p + lp.n * (rs.extrusion + eps), -lp.n, rs.max_distance + eps));
  }
  detail::PrimaryTrace tr = detail::trace_primary(low, g, scene, rs, nullptr);
  for (size_t i = 0; i < tr.hits.size(); ++i) {
    if (!tr.hits[i].hit()) continue;
    detail::Surface sf = detail::surface_at(high, scene, tr.hits[i]);
    Vec3 t, b;
    detail::orthonormal_basis(sf.n, t, b);
    // The baker's points in the baker's order (Morton order of the points, sampling.h).
    const detail::OwenSeeds seeds(detail::hash_combine(detail::hash32(uint32_t(i) ^ 0x5bd1e995U), 0));
    std::vector<uint32_t> ux(ao_samples), uy(ao_samples), order(ao_samples);
    for (int j = 0; j < ao_samples; ++j) detail::sobol_owen_2d_bits(uint32_t(j), seeds, ux[j], uy[j]);
    detail::morton_order(ux.data(), uy.data(), ao_samples, order.data());
    for (int j = 0; j < ao_samples; ++j) {
      Vec3 l = detail::cosine_hemisphere(Vec2{ux[order[j]] / 4294967296.0, uy[order[j]] / 4294967296.0});
      ao.push_back(raw.ray(sf.p + sf.ng * eps, t * l.x + b * l.y + sf.n * l.z, os.distance));
    }
  }

  std::printf("golden bunny pair, %d², %zu primary rays, %d AO rays per texel (%zu); %u hardware threads\n", size,
              primary.size(), ao_samples, ao.size(), std::thread::hardware_concurrency());
  std::printf("%-34s %7s %11s %8s %9s   %s\n", "pass", "threads", "rays", "seconds", "Mrays/s", "overhead vs best raw");
  for (int threads : {1, int(std::thread::hardware_concurrency())}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    detail::PrimaryTrace t2;
    std::vector<double> s = fastest({[&] { trace_raw(raw, primary, false, 1, true); },
                                     [&] { trace_raw(raw, primary, false, 8, true); },
                                     [&] { trace_raw(raw, primary, false, 16, true); },
                                     [&] { t2 = detail::trace_primary(low, g, scene, rs, nullptr); }});
    double best = 0;
    for (int c = 0; c < 3; ++c) best = std::max(best, primary.size() / s[c] / 1e6);
    row("raw closest hit, rtcIntersect1", threads, primary.size(), s[0], 0);
    row("raw closest hit, rtcIntersect8", threads, primary.size(), s[1], 0);
    row("raw closest hit, rtcIntersect16", threads, primary.size(), s[2], 0);
    row("kiln primary rays (trace_primary)", threads, t2.rays, s[3], best);

    size_t rays = 0;
    s = fastest({[&] { trace_raw(raw_occlusion, ao, true, 1, false); },
                 [&] { trace_raw(raw_occlusion, ao, true, 8, false); },
                 [&] { trace_raw(raw_occlusion, ao, true, 16, false); },
                 [&] { rays = detail::bake_occlusion(high, scene, low, g, tr, os).ao.stats.rays; }});
    best = 0;
    for (int c = 0; c < 3; ++c) best = std::max(best, ao.size() / s[c] / 1e6);
    row("raw occlusion, rtcOccluded1", threads, ao.size(), s[0], 0);
    row("raw occlusion, rtcOccluded8", threads, ao.size(), s[1], 0);
    row("raw occlusion, rtcOccluded16", threads, ao.size(), s[2], 0);
    row("kiln AO (bake_occlusion)", threads, rays, s[3], best);
  }
}
