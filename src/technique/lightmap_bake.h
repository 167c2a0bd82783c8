// The light-map pass: for each light whose technique is "lightmap", an atlas per baked object
// (texture/lightmap.h) whose texels hold the light's diffuse irradiance factor and visibility,
// baked with Embree shadow rays — or read from the disk cache when a bake with the same inputs
// exists. The key hashes everything the texels depend on: the light, the bake settings, every
// object's geometry and placement (all of them occlude), and the camera position (the bake runs
// in render space, so another viewpoint rounds differently; keying it keeps every render
// reproducible whatever the cache holds). Materials are not in the key: the diffuse colour is
// applied at shading, so material sweeps reuse the bake.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "plan/render_options.h"
#include "plan/render_plan.h"
#include "shading/surface_shader.h"

namespace glint {

struct LightmapJob {
  uint32_t light = 0;
  std::unique_ptr<LightLightmaps> maps;
  uint64_t key = 0;
  bool loaded = false;  // filled from the cache (the disk's, or a sweep's LightmapMemory)
  bool shared = false;  // … from the sweep's memory
  int texcoord1Used = 0, texcoord1Rejected = 0;  // objects baked on their TEXCOORD_1 unwrap, or not (overlapping / outside [0, 1]²)
};

// Bakes kept in memory by a compare sweep for its later variants: the texels of every baked
// instance, by bake key (the disk cache's key, which holds everything the texels depend on: a hit
// gives the bits a fresh bake would). Renders read RenderOptions::lightmapsFrom and add their own
// bakes to RenderOptions::lightmapsInto; the sweep gives each variant the bakes of the variants
// before it (a copy, cheap: the texels are shared), so that all its repeats bake, or all reuse
// an earlier variant's bake.
class LightmapMemory {
 public:
  // Fills job's texels from a kept bake of job.key with the same atlas; false if there is none.
  bool fill(LightmapJob& job) const;
  void keep(const LightmapJob& job);
  void merge(LightmapMemory&& other);

 private:
  using Texels = std::vector<std::vector<Vec4>>;  // per instance (empty: not baked)
  std::map<uint64_t, std::shared_ptr<const Texels>> bakes_;
};

// Atlases and keys for every light-mapped light, and the cached texels where the cache has them.
std::vector<LightmapJob> prepareLightmaps(const Scene& scene, const RenderPlan& plan, const ShadeContext& shading, const RenderOptions& options);

// Bakes the jobs the cache did not fill (parallel, deterministic), and stores them in the cache.
// Returns the shadow rays traced.
uint64_t bakeLightmaps(std::vector<LightmapJob>& jobs, const Scene& scene, const ShadeContext& shading, const RayTracer& tracer, const RenderOptions& options);

// The default cache folder: $XDG_CACHE_HOME/glint/lightmaps or ~/.cache/glint/lightmaps ("" if neither).
std::string defaultLightmapCache();

}  // namespace glint
