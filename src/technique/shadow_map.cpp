// Shadow maps ("shadowmap", docs/SHADOWS.md): per light, a depth-only pass over every instance
// from the light's view — one perspective map (spot), six faces (point, wide spot) or an
// orthographic map fitted to the scene (directional) — drawn by raster/shadow_map.cpp. The
// shader's lookup: ShadeContext::shadowMaps[light] (shadowMapVisibility, with bias and PCF).
// The soft techniques ("pcss", "vsm": their own modules) draw the same maps through
// makeDepthMapShadows and read them by raster/soft_shadow.cpp.
#include <fmt/format.h>

#include "core/checked_math.h"
#include "raster/shadow_map.h"
#include "technique/depth_map_shadows.h"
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
  ShadowMaps(std::vector<uint32_t> lights, const Scene& scene, SoftShadow::Kind soft) : lights_(std::move(lights)), soft_(soft) {
    if (soft_ != SoftShadow::Kind::None && soft_ != SoftShadow::Kind::LightPcf) {
      for (uint32_t i : lights_) passes_.push_back(softPass(scene.lights[i], int(i), soft_));
      return;
    }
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
      const std::string pcf = l.shadowMap.pcfFromLight ? fmt::format("pcf as wide as the light ({:.3g} at the receiver, up to {}² bilinear taps)",
                                                                     l.area.squareSide(), l.shadowMap.filterTaps)
                                                       : fmt::format("pcf {}", l.shadowMap.pcf);
      passes_.push_back({"shadow.map", fmt::format("light {} casts shadow-mapped shadows: {}² per map, {}, {}", l.name, l.shadowMap.resolution, maps, pcf), int(i)});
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
      const uint64_t perTexel = soft_ == SoftShadow::Kind::Vsm ? 4 + 16 : 4;  // vsm: the moment sums, two doubles
      bytes = saturatingAdd(bytes, saturatingMul(saturatingMul(res + 1, res + 1), perTexel * faces) + triangles * (64 + 4));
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
      const Light& light = frame.scene.lights[i];
      out->maps.push_back(renderShadowMap(light, Vec3(shading.lights[i].position), casters, bounds, &bins, &view));
      const SoftShadow::Kind kind = soft_ == SoftShadow::Kind::None && light.shadowMap.pcfFromLight ? SoftShadow::Kind::LightPcf : soft_;
      if (kind != SoftShadow::Kind::None) prepareSoftShadow(out->maps.back(), {kind, light.area.squareSide()});
      shading.shadowMaps[i] = &out->maps.back();
      shading.anyShadowMap = true;
    }
    frame.endPhase(soft_ == SoftShadow::Kind::Pcss ? "pcss" : soft_ == SoftShadow::Kind::Vsm ? "vsm" : "shadowmap");
    return out;
  }

 private:
  // PCSS's and VSM's pass: the map and what the lookup does with it.
  static PlannedPass softPass(const Light& l, int index, SoftShadow::Kind kind) {
    const std::string faces = shadowMapFaceCount(l) == 1 ? "one depth map" : "six depth maps (a cube; kernels stop at the faces' edges)";
    const std::string how = kind == SoftShadow::Kind::Pcss
                                ? fmt::format("PCSS: a {}² blocker search, then a penumbra-wide kernel of up to {}² bilinear taps", l.shadowMap.blockerSearch,
                                              l.shadowMap.filterTaps)
                                : fmt::format("variance shadow map: z and z² summed-area tables in double, a kernel as wide as the light, light bleeding cut below {:g}",
                                              l.shadowMap.lightBleeding);
    return {kind == SoftShadow::Kind::Pcss ? "shadow.pcss" : "shadow.vsm",
            fmt::format("light {} casts soft shadows (light side {:.3g}): {}² per map, {}; {}", l.name, l.area.squareSide(), l.shadowMap.resolution, faces, how), index};
  }

  std::vector<uint32_t> lights_;
  SoftShadow::Kind soft_;
  std::vector<PlannedPass> passes_;
};

}  // namespace

std::shared_ptr<const Technique> makeDepthMapShadows(const Scene& scene, std::vector<uint32_t> lights, SoftShadow::Kind soft) {
  return lights.empty() ? nullptr : std::make_shared<ShadowMaps>(std::move(lights), scene, soft);
}

std::shared_ptr<const Technique> makeShadowMaps(const Scene& scene, const RenderPlan& plan) {
  return makeDepthMapShadows(scene, lightsUsing(plan, ShadowTechnique::ShadowMap), SoftShadow::Kind::None);
}

}  // namespace glint
