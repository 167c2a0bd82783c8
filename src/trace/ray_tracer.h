// The ray-traced reference (Embree 3): an immutable BVH over every instance of the scene, in
// render space, built only when the render plan needs rays. Alpha-masked materials cut their
// holes through filter functions (scene/alpha_mask.h), as the rasterizer does per fragment. Meshes become Embree scenes shared
// by their instances (instancing is kept). Committed with RTC_SCENE_FLAG_ROBUST so that rays
// along shared edges do not slip between triangles. Rays with a NaN/Inf origin or direction
// are never traced: they count as unoccluded misses (callers count them).
#pragma once
#include <embree3/rtcore.h>

#include <string>
#include <vector>

#include <optional>

#include "scene/view.h"
#include "scene/alpha_mask.h"
#include "scene/scene.h"
#include "trace/embree_library.h"

namespace glint {

struct RayHit {
  uint32_t instance = 0;   // index into Scene::instances
  uint32_t primitive = 0;  // triangle of the instance's mesh
  float u = 0.0f, v = 0.0f;  // barycentrics of corners 1 and 2
  float t = 0.0f;
};

class RayTracer {
 public:
  RayTracer(const Scene& scene, const View& view);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  // True if anything lies on the open segment origin + t·dir, 0 < t < tFar (dir need not be unit).
  bool occluded(const Vec3& origin, const Vec3& dir, float tFar) const;
  // occluded() for up to 8 rays at once (an Embree packet, rtcOccluded8): for coherent rays,
  // such as the shadow rays of neighbouring pixels towards one light. Rays with a non-finite
  // origin or direction, or NaN tFar, are not traced and count as unoccluded, as in occluded().
  void occluded8(int count, const Vec3* origins, const Vec3* dirs, const float* tFar, bool* blocked) const;
  // Nearest hit along origin + t·dir, t > 0.
  bool intersect(const Vec3& origin, const Vec3& dir, RayHit& hit) const;

  double buildSeconds() const { return buildSeconds_; }

 private:
  const EmbreeLibrary* rtc_ = nullptr;  // Embree's functions (trace/embree_library.h)
  RTCDevice device_ = nullptr;
  RTCScene top_ = nullptr;
  // Per scene instance, its alpha mask (opaque: none): Embree's filter functions on the meshes of
  // masked instances reject hits where the mask cuts the surface out, for every kind of ray.
  std::vector<std::optional<AlphaMask>> masks_;
  std::vector<RTCScene> meshScenes_;
  double buildSeconds_ = 0.0;
  std::string error_;  // set by Embree's error callback
};

// Moves a ray origin off the surface it starts on, along the geometric normal n (unit, pointing
// to the side the ray leaves from). After Wächter and Binder, "A Fast and Robust Method for
// Avoiding Self-Intersection" (Ray Tracing Gems ch. 6): 256 ulps of each coordinate, and, for
// coordinates near 0 whose ulps are tiny, a fixed fraction of the surface's scale instead. The
// book fixes that floor at 1/65536 below |p| < 1/32, which assumes unit-sized scenes (at 1e−4
// scale it is 15 % of an object); here both are relative to `scale`, the largest coordinate
// magnitude of the triangle the point lies on, since the error of an interpolated point is
// relative to its vertices. No fixed epsilon: scenes at 1e−4 and 1e4 behave alike.
Vec3 offsetRayOrigin(const Vec3& p, const Vec3& n, float scale);

}  // namespace glint
