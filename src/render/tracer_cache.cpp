#include "render/tracer_cache.h"

#include "core/hash.h"

namespace glint {

std::shared_ptr<const RayTracer> TracerCache::get(const Scene& scene, const View& view, bool& built) {
  Hasher h;
  h.value(view.renderFromWorld);
  h.value(scene.instances.size());
  for (const Instance& inst : scene.instances) {
    h.value(inst.mesh);
    h.value(inst.worldFromObject);
    // What an alpha-masked instance's filter reads: variants that differ in it need their own BVH.
    const Material& m = scene.materials[inst.material];
    h.value(m.alphaMode);
    if (m.alphaMode == AlphaMode::Mask) {
      h.value(m.alpha); h.value(m.alphaCutoff); h.value(m.alphaMap.coordinates); h.value(m.alphaMap.sampler.filter);
      h.value(m.alphaMap.sampler.wrapU); h.value(m.alphaMap.sampler.wrapV); h.value(m.alphaMap.transform.offset); h.value(m.alphaMap.transform.scale);
      h.value(m.alphaMap.transform.rotationRadians);
      const void* image = m.alphaMap.bound() ? scene.textures[size_t(m.alphaMap.texture)].image.get() : nullptr;
      h.value(reinterpret_cast<uintptr_t>(image));
    }
  }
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
