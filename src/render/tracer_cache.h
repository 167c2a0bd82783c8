// BVHs shared between the renders of one process — a `glint compare` sweep, whose reference and
// variants usually trace the same geometry from the same eye. Keyed by a hash of everything a
// RayTracer is built from: every mesh's positions and indices, every instance's mesh and
// placement, and the render-space origin (the eye: rays and BVH live in render space). A tracer
// copies its geometry into Embree, so it outlives the scene it was built from. Owned by the
// sweep (no global state); thread-safe.
#pragma once
#include <memory>
#include <mutex>
#include <unordered_map>

#include "scene/view.h"
#include "trace/ray_tracer.h"

namespace glint {

class TracerCache {
 public:
  // The tracer for `scene` seen from `view`: built now (built = true) or an earlier one.
  std::shared_ptr<const RayTracer> get(const Scene& scene, const View& view, bool& built);
  size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<uint64_t, std::shared_ptr<const RayTracer>> tracers_;
};

}  // namespace glint
