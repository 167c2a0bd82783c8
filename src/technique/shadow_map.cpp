// Shadow maps ("shadowmap", docs/SHADOWS.md): per light, a depth-only pass over every instance
// from the light's view — one perspective map (spot), six faces (point, wide spot) or an
// orthographic map fitted to the scene (directional) — drawn by raster/shadow_map.cpp. The
// shader's lookup: ShadeContext::shadowMaps[light] (shadowMapVisibility, with bias and PCF).
#include <fmt/format.h>

#include "core/checked_math.h"
#include "raster/shadow_map.h"
#include "technique/frame.h"

namespace glint {

namespace {

class PreparedShadowMaps : public PreparedTechnique {
 public:
  std::vector<ShadowMap> maps;  // reserved up front: ShadeContext points into it
  void report(RenderStats& stats, std::vector<PlannedPass>&) const override {
    for (const ShadowMap& m : maps) stats.shadowMapFragments += m.fragments;
  }
};

class ShadowMaps : public Technique {
 public:
  ShadowMaps(std::vector<uint32_t> lights, const Scene& scene) : lights_(std::move(lights)) {
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      passes_.push_back({"shadow.map", fmt::format("light {} casts shadow-mapped shadows: {} of {}², pcf {}", l.name,
                                                   shadowMapFaceCount(l) == 1 ? "one depth map" : "six depth maps (a cube)", l.shadowMap.resolution,
                                                   l.shadowMap.pcf), int(i)});
    }
  }

  std::vector<PlannedPass> passes() const override { return passes_; }

  // One float per texel and face, and the casters set up like the camera pass's triangles.
  uint64_t frameBytes(const Scene& scene, const RenderPlan&) const override {
    uint64_t triangles = 0, bytes = 0;
    for (const Instance& inst : scene.instances) triangles += scene.meshes[inst.mesh]->triangleCount();
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      const uint64_t res = uint64_t(l.shadowMap.resolution);
      bytes = saturatingAdd(bytes, res * res * 4 * uint64_t(shadowMapFaceCount(l)) + triangles * (64 + 4));
    }
    return bytes;
  }

  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    auto out = std::make_unique<PreparedShadowMaps>();
    ShadeContext& shading = frame.shading;
    std::vector<ShadowCaster> casters;
    Bounds3 bounds;
    for (size_t k = 0; k < shading.instances.size(); ++k) {
      const InstanceShading& inst = shading.instances[k];
      casters.push_back({inst.mesh, inst.renderFromObject, frame.plan.instanceAlphaMask[k]});
      bounds.extend(transformBounds(inst.renderFromObject, inst.mesh->bounds));
    }
    out->maps.reserve(lights_.size());
    TriangleBins bins;  // shared by every light's faces: their pages are faulted once
    for (uint32_t i : lights_) {
      out->maps.push_back(renderShadowMap(frame.scene.lights[i], Vec3(shading.lights[i].position), casters, bounds, &bins));
      shading.shadowMaps[i] = &out->maps.back();
      shading.anyShadowMap = true;
    }
    frame.endPhase("shadowmap");
    return out;
  }

 private:
  std::vector<uint32_t> lights_;
  std::vector<PlannedPass> passes_;
};

}  // namespace

std::shared_ptr<const Technique> makeShadowMaps(const Scene& scene, const RenderPlan& plan) {
  std::vector<uint32_t> lights;
  for (uint32_t i = 0; i < plan.shadowMapped.size(); ++i)
    if (plan.shadowMapped[i]) lights.push_back(i);
  return lights.empty() ? nullptr : std::make_shared<ShadowMaps>(std::move(lights), scene);
}

}  // namespace glint
