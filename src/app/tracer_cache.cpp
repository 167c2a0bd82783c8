#include "app/tracer_cache.h"

#include "core/hash.h"

namespace glint {

std::shared_ptr<const RayTracer> TracerCache::get(const Scene& scene, const View& view, bool& built) {
  Hasher h;
  h.value(view.renderFromWorld);
  h.value(scene.instances.size());
  for (const Instance& inst : scene.instances) { h.value(inst.mesh); h.value(inst.worldFromObject); }
  h.value(scene.meshes.size());
  for (const auto& m : scene.meshes) { h.vec(m->positions); h.vec(m->indices); }
  std::lock_guard<std::mutex> lock(mutex_);
  auto& slot = tracers_[h.h];
  built = !slot;
  if (!slot) slot = std::make_shared<const RayTracer>(scene, view);
  return slot;
}

size_t TracerCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tracers_.size();
}

}  // namespace glint
