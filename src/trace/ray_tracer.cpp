#include "trace/ray_tracer.h"

#include <bit>
#include <chrono>
#include <cstring>
#include <cmath>
#include <string>

#include "core/diagnostics.h"
#include "trace/embree_library.h"

namespace glint {

Vec3 offsetRayOrigin(const Vec3& p, const Vec3& n, float scale) {
  constexpr float kIntScale = 256.0f;
  // 256 ulps ≈ 3e−5 relative: below scale/32 a coordinate's own ulps are too small for the
  // error it carries, which is relative to `scale`; there the offset is scale/65536.
  const float kOrigin = scale / 32.0f;
  const float kFloatScale = scale / 65536.0f;
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    // Offset in ulps (integer), which scales with |p|; near the origin, where ulps are tiny,
    // a small absolute offset instead.
    int32_t ofi = static_cast<int32_t>(kIntScale * n[i]);
    int32_t bits = std::bit_cast<int32_t>(p[i]);
    float moved = std::bit_cast<float>(bits + (p[i] < 0.0f ? -ofi : ofi));
    out[i] = std::abs(p[i]) < kOrigin || !(scale > 0.0f) ? p[i] + kFloatScale * n[i] : moved;
  }
  return out;
}

namespace {
void errorCallback(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  *last = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
}
bool finite3(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Intersect and occlusion filter of a mesh some masked instance uses: a hit the instance's mask
// cuts out is not a hit (valid = 0), so the ray goes on to what lies behind.
void alphaFilter(const RTCFilterFunctionNArguments* args) {
  const auto& masks = *static_cast<const std::vector<std::optional<AlphaMask>>*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned instance = RTCHitN_instID(args->hit, args->N, i, 0);
    if (instance >= masks.size() || !masks[instance]) continue;
    const float u = RTCHitN_u(args->hit, args->N, i), v = RTCHitN_v(args->hit, args->N, i);
    if (!masks[instance]->keeps(RTCHitN_primID(args->hit, args->N, i), Vec3(1.0f - u - v, u, v))) args->valid[i] = 0;
  }
}
}  // namespace

RayTracer::RayTracer(const Scene& scene, const View& view) {
  auto start = std::chrono::steady_clock::now();
  rtc_ = &embreeLibrary();  // loaded now, by the first render that traces rays
  const EmbreeLibrary& rtc = *rtc_;
  device_ = rtc.rtcNewDevice("verbose=0");
  if (!device_) throw RenderError("cannot create an Embree device (error " + std::to_string(static_cast<int>(rtc.rtcGetDeviceError(nullptr))) + ")");
  rtc.rtcSetDeviceErrorFunction(device_, errorCallback, &error_);

  // One Embree scene per mesh; geometry is copied into Embree's padded buffers.
  meshScenes_.assign(scene.meshes.size(), nullptr);
  std::vector<char> used(scene.meshes.size(), 0), masked(scene.meshes.size(), 0);
  for (const auto& inst : scene.instances) used[inst.mesh] = 1;
  masks_.resize(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    masks_[i] = alphaMaskOf(scene, scene.materials[inst.material], *scene.meshes[inst.mesh]);
    if (masks_[i]) masked[inst.mesh] = 1;
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = *scene.meshes[m];
    if (!used[m] || mesh.triangleCount() == 0) continue;
    RTCScene s = rtc.rtcNewScene(device_);
    rtc.rtcSetSceneFlags(s, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry g = rtc.rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtc.rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    auto* ix = static_cast<uint32_t*>(rtc.rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangleCount()));
    if (!v || !ix) throw RenderError("Embree could not allocate geometry buffers: " + error_);
    std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(Vec3));
    std::memcpy(ix, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
    if (masked[m]) {
      rtc.rtcSetGeometryUserData(g, &masks_);
      rtc.rtcSetGeometryIntersectFilterFunction(g, alphaFilter);
      rtc.rtcSetGeometryOccludedFilterFunction(g, alphaFilter);
    }
    rtc.rtcCommitGeometry(g);
    rtc.rtcAttachGeometryByID(s, g, 0);
    rtc.rtcReleaseGeometry(g);
    rtc.rtcCommitScene(s);
    meshScenes_[m] = s;
  }
  // The top level: one instance per scene instance, geometry id = instance index.
  top_ = rtc.rtcNewScene(device_);
  rtc.rtcSetSceneFlags(top_, RTC_SCENE_FLAG_ROBUST);
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    if (!meshScenes_[inst.mesh]) continue;
    Mat4 renderFromObject = view.renderFrom(inst.worldFromObject);
    if (!isFinite(renderFromObject) || std::abs(glm::determinant(Mat3(renderFromObject))) < 1e-30f) continue;  // not invertible: not traceable
    RTCGeometry g = rtc.rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtc.rtcSetGeometryInstancedScene(g, meshScenes_[inst.mesh]);
    rtc.rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &renderFromObject[0][0]);
    rtc.rtcCommitGeometry(g);
    rtc.rtcAttachGeometryByID(top_, g, i);
    rtc.rtcReleaseGeometry(g);
  }
  rtc.rtcCommitScene(top_);
  if (!error_.empty()) throw RenderError(error_);
  buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

RayTracer::~RayTracer() {
  if (top_) rtc_->rtcReleaseScene(top_);
  for (RTCScene s : meshScenes_)
    if (s) rtc_->rtcReleaseScene(s);
  if (device_) rtc_->rtcReleaseDevice(device_);
}

bool RayTracer::occluded(const Vec3& origin, const Vec3& dir, float tFar) const {
  if (!finite3(origin) || !finite3(dir) || std::isnan(tFar)) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray{};
  ray.org_x = origin.x; ray.org_y = origin.y; ray.org_z = origin.z;
  ray.dir_x = dir.x; ray.dir_y = dir.y; ray.dir_z = dir.z;
  ray.tnear = 0.0f;
  ray.tfar = tFar;
  ray.mask = 0xffffffffu;
  ray.flags = 0;
  rtc_->rtcOccluded1(top_, &ctx, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to −inf on a hit
}

void RayTracer::occluded8(int count, const Vec3* origins, const Vec3* dirs, const float* tFar, bool* blocked) const {
  alignas(32) int valid[8];
  alignas(32) RTCRay8 rays;
  for (int k = 0; k < 8; ++k) {
    const bool use = k < count && finite3(origins[k]) && finite3(dirs[k]) && !std::isnan(tFar[k]);
    valid[k] = use ? -1 : 0;
    const Vec3 o = use ? origins[k] : Vec3(0.0f), d = use ? dirs[k] : Vec3(0.0f, 0.0f, 1.0f);
    rays.org_x[k] = o.x; rays.org_y[k] = o.y; rays.org_z[k] = o.z;
    rays.dir_x[k] = d.x; rays.dir_y[k] = d.y; rays.dir_z[k] = d.z;
    rays.tnear[k] = 0.0f;
    rays.tfar[k] = use ? tFar[k] : 0.0f;
    rays.mask[k] = 0xffffffffu;
    rays.flags[k] = 0;
    rays.time[k] = 0.0f;
    rays.id[k] = 0;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtc_->rtcOccluded8(valid, top_, &ctx, &rays);
  for (int k = 0; k < count; ++k) blocked[k] = valid[k] && rays.tfar[k] < 0.0f;
}

bool RayTracer::intersect(const Vec3& origin, const Vec3& dir, RayHit& hit) const {
  if (!finite3(origin) || !finite3(dir)) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = origin.x; rh.ray.org_y = origin.y; rh.ray.org_z = origin.z;
  rh.ray.dir_x = dir.x; rh.ray.dir_y = dir.y; rh.ray.dir_z = dir.z;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtc_->rtcIntersect1(top_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit.instance = rh.hit.instID[0];
  hit.primitive = rh.hit.primID;
  hit.u = rh.hit.u;
  hit.v = rh.hit.v;
  hit.t = rh.ray.tfar;
  return true;
}

}  // namespace glint
