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
  std::vector<uint32_t> lights;  // maps[k] is lights[k]'s
  // Fragments into the stats; each cascade's depth range and texel density (texels per scene
  // unit, and the texel's size) into its light's pass reason and the counters.
  void report(RenderStats& stats, std::vector<PlannedPass>& ownPasses) const override {
    for (size_t k = 0; k < maps.size(); ++k) {
      const ShadowMap& m = maps[k];
      stats.shadowMapFragments += m.fragments;
      if (m.cascadeFar.empty()) continue;
      std::string what;
      for (size_t c = 0; c < m.faces.size(); ++c) {
        const ShadowMapFace& f = m.faces[c];
        const double texel = 2.0 * double(f.halfExtent) / f.resolution;
        what += fmt::format("{}cascade {} to depth {:.4g}: {:.4g} texels per unit", c ? "; " : "", c, m.cascadeFar[c], 1.0 / texel);
        stats.counters[fmt::format("shadow.map.light{}.cascade{}.texels_per_unit", lights[k], c)] = uint64_t(std::llround(1.0 / texel));
      }
      for (PlannedPass& p : ownPasses)
        if (p.light == int(lights[k])) p.reason += ": " + what;
    }
  }
};

class ShadowMaps : public Technique {
 public:
  ShadowMaps(std::vector<uint32_t> lights, const Scene& scene) : lights_(std::move(lights)) {
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      const bool directional = l.type == LightType::Directional, view = directional && l.shadowMap.fit == ShadowMapSettings::Fit::View;
      const std::string maps = view && l.shadowMap.cascades > 1
                                   ? fmt::format("{} cascades (split λ {:g}{}) fitted to the view", l.shadowMap.cascades, l.shadowMap.splitLambda,
                                                 l.shadowMap.cascadeBlend > 0.0f ? fmt::format(", blend band {:g}", l.shadowMap.cascadeBlend) : "")
                               : view                          ? std::string("one depth map fitted to the view")
                               : directional                   ? std::string("one depth map fitted to the scene")
                               : shadowMapFaceCount(l) == 1    ? std::string("one depth map")
                                                               : std::string("six depth maps (a cube)");
      passes_.push_back({"shadow.map", fmt::format("light {} casts shadow-mapped shadows: {}² per map, {}, pcf {}", l.name, l.shadowMap.resolution, maps,
                                                   l.shadowMap.pcf), int(i)});
    }
  }

  std::vector<PlannedPass> passes() const override { return passes_; }

  // One float per texel and face, and the casters set up like the camera pass's triangles.
  uint64_t frameBytes(const Scene& scene, const RenderPlan&) const override {
    const uint64_t triangles = scene.triangleCount();
    uint64_t bytes = 0;
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      const uint64_t res = uint64_t(l.shadowMap.resolution);
      const uint64_t faces = l.type == LightType::Directional ? uint64_t(l.shadowMap.cascades) : uint64_t(shadowMapFaceCount(l));
      bytes = saturatingAdd(bytes, res * res * 4 * faces + triangles * (64 + 4));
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
    out->lights = lights_;
    const ShadowView view = shadowViewOf(frame.scene.camera, frame.plan.view, frame.scene.film.width, frame.scene.film.height);
    TriangleBins bins;  // shared by every light's faces: their pages are faulted once
    for (uint32_t i : lights_) {
      out->maps.push_back(renderShadowMap(frame.scene.lights[i], Vec3(shading.lights[i].position), casters, bounds, &bins, &view));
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
  std::vector<uint32_t> lights = lightsUsing(plan, ShadowTechnique::ShadowMap);
  return lights.empty() ? nullptr : std::make_shared<ShadowMaps>(std::move(lights), scene);
}

}  // namespace glint
