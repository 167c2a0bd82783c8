// Environment-mapped reflections ("envmap", docs/ENVMAPS.md): the mirror direction looks up a map
// at infinity. The map is the scene's environment itself (nothing to prepare), the environment
// converted to another layout, or a probe: six 90° views rendered by the renderer itself
// (technique/reflection_maps.h). The shader's lookup: ShadeContext::envmapReflection[material].
#include <fmt/format.h>

#include "core/checked_math.h"
#include "technique/frame.h"
#include "technique/reflection_maps.h"
#include "texture/texture_loader.h"

namespace glint {

namespace {

class PreparedReflectionMaps : public PreparedTechnique {
 public:
  ReflectionMaps maps;
};

// Whether material `m` reads a map this module makes (a probe, or a conversion of the environment).
bool makesMap(const Scene& scene, const Material& m) { return m.envmap.probe || (m.envmap.convert && scene.environment.image); }

class EnvmapReflections : public Technique {
 public:
  EnvmapReflections(const Scene& scene, const RenderPlan& plan) {
    std::vector<char> used(scene.materials.size(), 0);
    for (const Instance& inst : scene.instances) used[inst.material] = 1;
    for (size_t i = 0; i < scene.materials.size(); ++i) {
      const Material& m = scene.materials[i];
      if (!plan.envmapReflection[i] || !used[i] || !makesMap(scene, m)) continue;
      if (m.envmap.probe)
        passes_.push_back({"envmap.probe", fmt::format("material {} reflects a cube map rendered from ({:g}, {:g}, {:g}), {} per face{}", m.name,
                                                       m.envmap.probePosition.x, m.envmap.probePosition.y, m.envmap.probePosition.z, m.envmap.size,
                                                       m.envmap.layout == EnvLayout::Cube ? "" : fmt::format(", converted to {}", layoutName(m.envmap.layout)))});
      else
        passes_.push_back({"envmap.convert", fmt::format("material {} reflects the environment converted to {} at {}", m.name, layoutName(m.envmap.layout), m.envmap.size)});
    }
  }
  std::vector<PlannedPass> passes() const override { return passes_; }

  // A converted environment or a rendered probe (its six faces' films while it is resampled),
  // with the mips the lookup builds. Up to 8192² × 6 texels of float RGB each; counted once per
  // material, which may overcount maps that materials share.
  uint64_t frameBytes(const Scene& scene, const RenderPlan&) const override {
    uint64_t bytes = 0;
    for (const Material& m : scene.materials) {
      if (effectiveReflection(m, scene.render) != ReflectionTechnique::EnvMap || !(m.envmap.convert || m.envmap.probe)) continue;
      int w = 0, h = 0;
      environmentImageSize(m.envmap.layout, m.envmap.size, w, h);
      bytes = saturatingAdd(bytes, textureBytesWithMips(w, h, 3, TexelFormat::Float));
      if (m.envmap.probe) bytes = saturatingAdd(bytes, 6 * uint64_t(m.envmap.size) * uint64_t(m.envmap.size) * 16);
    }
    return bytes;
  }

  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    auto out = std::make_unique<PreparedReflectionMaps>();
    out->maps = buildReflectionMaps(frame.scene, frame.plan, frame.render);
    frame.shading.envmapReflection = out->maps.perMaterial;
    if (!out->maps.maps.empty()) frame.endPhase("envmap");
    return out;
  }

 private:
  std::vector<PlannedPass> passes_;
};

}  // namespace

std::shared_ptr<const Technique> makeEnvmapReflections(const Scene& scene, const RenderPlan& plan) {
  for (size_t i = 0; i < scene.materials.size(); ++i)
    if (plan.envmapReflection[i] && makesMap(scene, scene.materials[i])) return std::make_shared<EnvmapReflections>(scene, plan);
  return nullptr;
}

}  // namespace glint
