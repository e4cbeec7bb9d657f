// Embree 3 scene construction and ray queries (see embree_scene.h).
#include "embree_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <mutex>

#include "kiln/mesh/error.h"
#include "kiln/mesh/memory.h"

namespace kiln::detail {

namespace {

// Embree reports errors through a callback in C; we keep the first message and throw it as
// kiln::Error once control is back in C++.
struct ErrorSink {
  std::mutex mutex;
  std::string message;
};

void on_embree_error(void* user, RTCError code, const char* str) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard lock(sink->mutex);
  if (sink->message.empty())
    sink->message = "Embree error " + std::to_string(int(code)) + ": " + (str ? str : "(no message)");
}

}  // namespace

struct EmbreeScene::Impl {
  ErrorSink errors;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCScene occlusion = nullptr;  // the fast occlusion BVH, when asked for
  bool native16 = false;         // Embree traces packets of 16 natively (AVX-512)

  void check(const std::string& what) {
    std::lock_guard lock(errors.mutex);
    if (!errors.message.empty()) throw Error(what + ": " + errors.message);
  }
  ~Impl() {
    if (occlusion) rtcReleaseScene(occlusion);
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

EmbreeScene::EmbreeScene(const Model& model, const std::string& what, const std::vector<unsigned>& masks,
                         bool fast_occlusion)
    : impl_(std::make_unique<Impl>()), model_(model) {
  world_.resize(model.objects.size());
  for (size_t o = 0; o < model.objects.size(); ++o) {
    const Object& obj = model.objects[o];
    world_[o].reserve(obj.positions.size());
    for (const Vec3& p : obj.positions) {
      Vec3 w = obj.transform.is_identity() ? p : transform_point(obj.transform, p);
      world_[o].push_back(w);
      bounds_.extend(w);
    }
  }
  if (bounds_.empty()) throw Error(what + ": no geometry to trace rays against");
  offset_ = bounds_.center();
  double far = std::max({std::abs(offset_.x), std::abs(offset_.y), std::abs(offset_.z)});
  double diag = bounds_.diagonal();
  // Float coordinates are relative to the offset, so they are at most diag/2 in size; the
  // offset subtraction itself is exact to double rounding of `far`.
  epsilon_ = 1e-5 * std::max(diag, 1e-30) + 8 * far * 1.1102230246251565e-16;

  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error(what + ": cannot create an Embree device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(impl_->device, on_embree_error, &impl_->errors);
  impl_->native16 = rtcGetDeviceProperty(impl_->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  if (fast_occlusion) {
    impl_->occlusion = rtcNewScene(impl_->device);
    rtcSetSceneBuildQuality(impl_->occlusion, RTC_BUILD_QUALITY_HIGH);
  }
  impl_->check(what);

  for (size_t o = 0; o < model.objects.size(); ++o) {
    const Object& obj = model.objects[o];
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // An object without triangles still gets a (empty) geometry so geomID == object index.
    size_t nv = std::max<size_t>(world_[o].size(), 1), nt = obj.triangles.size();
    auto* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    impl_->check(what);
    if (!v || (nt && !idx)) {
      rtcReleaseGeometry(geom);
      throw Error(what + ": Embree could not allocate geometry buffers");
    }
    // Embree's fresh buffers: faulted in at once rather than a page at a time as they are filled.
    if (nv * 3 * sizeof(float) >= kPopulateMin) touch_pages(v, nv * 3 * sizeof(float));
    if (nt * 3 * sizeof(unsigned) >= kPopulateMin) touch_pages(idx, nt * 3 * sizeof(unsigned));
    for (size_t i = 0; i < nv; ++i) {
      Vec3 p = i < world_[o].size() ? world_[o][i] - offset_ : Vec3{};
      v[3 * i] = float(p.x), v[3 * i + 1] = float(p.y), v[3 * i + 2] = float(p.z);
    }
    for (size_t t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c) idx[3 * t + c] = obj.triangles[t][c];
    if (o < masks.size()) rtcSetGeometryMask(geom, masks[o]);
    rtcCommitGeometry(geom);
    unsigned id = rtcAttachGeometry(impl_->scene, geom);
    if (impl_->occlusion) rtcAttachGeometryByID(impl_->occlusion, geom, id);  // shares the buffers
    rtcReleaseGeometry(geom);
    impl_->check(what);
    if (id != o) throw Error(what + ": Embree assigned geometry id " + std::to_string(id) + " to object " + std::to_string(o));
  }
  rtcCommitScene(impl_->scene);
  if (impl_->occlusion) rtcCommitScene(impl_->occlusion);
  impl_->check(what);
}

EmbreeScene::~EmbreeScene() = default;

Vec3 EmbreeScene::corner(uint32_t object, uint32_t triangle, int c) const {
  return world_[object][model_.objects[object].triangles[triangle][c]];
}

Vec3 EmbreeScene::point(const HitPoint& h) const {
  Vec3 a = corner(h.object, h.triangle, 0), b = corner(h.object, h.triangle, 1), c = corner(h.object, h.triangle, 2);
  return a * h.b0() + b * double(h.b1) + c * double(h.b2);
}

namespace {

void to_float(const Ray& r, Vec3 offset, float* o, float* d, float& tnear, float& tfar) {
  Vec3 p = r.origin - offset;
  o[0] = float(p.x), o[1] = float(p.y), o[2] = float(p.z);
  d[0] = float(r.dir.x), d[1] = float(r.dir.y), d[2] = float(r.dir.z);
  // A component far below float resolution of the others (a normal vertical to 1e-15) makes
  // Embree's reciprocal direction huge, and slab tests of a ray starting on a box plane can then
  // round the box away: such a ray through a shared edge found nothing. It changes no ray's
  // path by more than 1e-9 of its length, so it is dropped.
  const float big = std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])});
  for (int k = 0; k < 3; ++k)
    if (std::abs(d[k]) < 1e-9f * big) d[k] = 0.0f;
  tnear = float(std::max(0.0, r.tnear));
  tfar = std::isfinite(r.tfar) ? float(r.tfar) : INFINITY;
}

Hit from_embree(unsigned geom, unsigned prim, float u, float v, float tfar) {
  Hit h;
  if (geom == RTC_INVALID_GEOMETRY_ID) return h;
  h.object = geom;
  h.triangle = prim;
  h.b1 = u;
  h.b2 = v;
  h.t = tfar;
  return h;
}

}  // namespace

Hit EmbreeScene::intersect(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  float o[3], d[3];
  to_float(ray, offset_, o, d, rh.ray.tnear, rh.ray.tfar);
  rh.ray.org_x = o[0], rh.ray.org_y = o[1], rh.ray.org_z = o[2];
  rh.ray.dir_x = d[0], rh.ray.dir_y = d[1], rh.ray.dir_z = d[2];
  rh.ray.mask = ray.mask;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  return from_embree(rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar);
}

namespace {

static_assert(sizeof(RayPacket) == sizeof(RTCRay16) && alignof(RayPacket) >= alignof(RTCRay16));
static_assert(offsetof(RayPacket, dir_x) == offsetof(RTCRay16, dir_x) &&
              offsetof(RayPacket, tfar) == offsetof(RTCRay16, tfar) && offsetof(RayPacket, flags) == offsetof(RTCRay16, flags));

// The lanes' fixed fields, and to_float's guard against direction components far below float
// resolution of the others, for lanes [0, n). Unused lanes are masked off in `valid` and still
// get a well-formed empty ray: Debian's Embree is built with assertions, and its coherent
// packet path checks lanes outside `valid` too.
void prepare(RayPacket& r, int n, int* valid) {
  for (int k = n; k < kPacket; ++k) {
    r.org_x[k] = r.org_y[k] = r.org_z[k] = 0.0f;
    r.dir_x[k] = r.dir_y[k] = 0.0f, r.dir_z[k] = 1.0f;
    r.tnear[k] = r.tfar[k] = 0.0f;
    r.mask[k] = 0;
  }
  for (int k = 0; k < kPacket; ++k) {
    const float ax = std::fabs(r.dir_x[k]), ay = std::fabs(r.dir_y[k]), az = std::fabs(r.dir_z[k]);
    const float big = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
    const float tiny = 1e-9f * big;
    r.dir_x[k] = std::fabs(r.dir_x[k]) < tiny ? 0.0f : r.dir_x[k];
    r.dir_y[k] = std::fabs(r.dir_y[k]) < tiny ? 0.0f : r.dir_y[k];
    r.dir_z[k] = std::fabs(r.dir_z[k]) < tiny ? 0.0f : r.dir_z[k];
    r.time[k] = 0;
    r.id[k] = unsigned(k);
    r.flags[k] = 0;
    valid[k] = k < n ? -1 : 0;
  }
}

// Embree's packets are structures of arrays: each 4-byte field a run of its lanes. Eight lanes
// of each of `fields` fields, from lane from_lane of a packet from_width wide into lane to_lane
// of one to_width wide: the halves of a packet of 16 as packets of 8, and back.
void copy_8_lanes(const void* from, int from_width, int from_lane, void* to, int to_width, int to_lane,
                  size_t fields) {
  const auto* src = static_cast<const uint32_t*>(from);
  auto* dst = static_cast<uint32_t*>(to);
  for (size_t f = 0; f < fields; ++f)
    std::memcpy(dst + size_t(to_width) * f + to_lane, src + size_t(from_width) * f + from_lane, 8 * sizeof(uint32_t));
}
constexpr size_t kRayFields = sizeof(RTCRay8) / (8 * sizeof(uint32_t));
constexpr size_t kHitFields = sizeof(RTCHit8) / (8 * sizeof(uint32_t));
static_assert(sizeof(RTCRay16) == 2 * sizeof(RTCRay8) && sizeof(RTCHit16) == 2 * sizeof(RTCHit8));

}  // namespace

void EmbreeScene::intersect(RayPacket& rays, int n, Hit* hits, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  prepare(rays, n, valid);
  std::memcpy(&rh.ray, &rays, sizeof(RTCRay16));
  for (int k = 0; k < kPacket; ++k) rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  if (impl_->native16) {
    rtcIntersect16(valid, impl_->scene, &ctx, &rh);
  } else {
    for (int half = 0; half < 2 && 8 * half < n; ++half) {
      alignas(32) RTCRayHit8 h8;
      copy_8_lanes(&rh.ray, 16, 8 * half, &h8.ray, 8, 0, kRayFields);
      copy_8_lanes(&rh.hit, 16, 8 * half, &h8.hit, 8, 0, kHitFields);
      rtcIntersect8(valid + 8 * half, impl_->scene, &ctx, &h8);
      copy_8_lanes(&h8.ray, 8, 0, &rh.ray, 16, 8 * half, kRayFields);
      copy_8_lanes(&h8.hit, 8, 0, &rh.hit, 16, 8 * half, kHitFields);
    }
  }
  for (int k = 0; k < n; ++k)
    hits[k] = from_embree(rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k], rh.ray.tfar[k]);
}

void EmbreeScene::intersect(const Ray* rays, Hit* hits, size_t n, bool coherent) const {
  size_t i = 0;
  // Full packets, and a last partial one with the unused lanes masked off when it has more than
  // two rays (fewer are cheaper one at a time).
  for (; n - i > 2; i += std::min<size_t>(kPacket, n - i)) {
    const int m = int(std::min<size_t>(kPacket, n - i));
    RayPacket packet;
    for (int k = 0; k < m; ++k) {
      const Ray& r = rays[i + k];
      float o[3], d[3];
      to_float(r, offset_, o, d, packet.tnear[k], packet.tfar[k]);
      packet.org_x[k] = o[0], packet.org_y[k] = o[1], packet.org_z[k] = o[2];
      packet.dir_x[k] = d[0], packet.dir_y[k] = d[1], packet.dir_z[k] = d[2];
      packet.mask[k] = r.mask;
    }
    intersect(packet, m, hits + i, coherent);
  }
  for (; i < n; ++i) hits[i] = intersect(rays[i]);
}

uint32_t EmbreeScene::occluded(RayPacket& rays, int n) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(64) int valid[kPacket];
  prepare(rays, n, valid);
  RTCScene scene = impl_->occlusion ? impl_->occlusion : impl_->scene;
  if (impl_->native16) {
    rtcOccluded16(valid, scene, &ctx, reinterpret_cast<RTCRay16*>(&rays));
  } else {
    for (int half = 0; half < 2 && 8 * half < n; ++half) {
      alignas(32) RTCRay8 r8;
      copy_8_lanes(&rays, 16, 8 * half, &r8, 8, 0, kRayFields);
      rtcOccluded8(valid + 8 * half, scene, &ctx, &r8);
      copy_8_lanes(&r8, 8, 0, &rays, 16, 8 * half, kRayFields);
    }
  }
  // Embree marks a blocked ray by setting its tfar to -inf.
  uint32_t blocked = 0;
  for (int k = 0; k < n; ++k) blocked |= uint32_t(rays.tfar[k] == -INFINITY) << k;
  return blocked;
}

}  // namespace kiln::detail
