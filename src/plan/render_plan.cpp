#include "plan/render_plan.h"

#include "raster/shadow_map.h"

#include <fmt/format.h>

#include "raster/clipper.h"
#include "texture/environment.h"
#include "texture/texture_loader.h"

namespace glint {

uint64_t estimateFrameBytes(const Scene& scene, const RenderPlan& plan) {
  const uint64_t pixels = uint64_t(scene.film.width) * uint64_t(scene.film.height);
  const uint64_t channels = 3 + (scene.film.depthAov ? 1 : 0) + (scene.film.normalAov ? 3 : 0);
  uint64_t bytes = pixels * channels * 4;  // the film
  bytes += pixels * channels * (4 + 2);    // EXR staging (float) and the half copy the writer makes
  uint64_t drawTriangles = 0, drawVertices = 0;
  for (const DrawItem& d : plan.draws) {
    drawTriangles += d.mesh->triangleCount();
    drawVertices += d.mesh->positions.size();
  }
  bytes += drawVertices * 20 + drawTriangles * (64 + 4);  // screen vertices; setup triangles and bin entries
  if (plan.needsRayTracing) {
    std::vector<char> counted(scene.meshes.size(), 0);
    for (const Instance& inst : scene.instances) {
      if (counted[inst.mesh]) continue;
      counted[inst.mesh] = 1;
      const Mesh& m = *scene.meshes[inst.mesh];
      bytes += m.positions.size() * 16 + m.triangleCount() * (12 + 96);  // Embree's copy and its BVH
    }
    bytes += scene.instances.size() * 256;
  }
  // Shadow passes: maps (one float per texel and face), volumes (caps and sides: about four
  // triangles per caster triangle, set up like the camera pass's), flattened occluders, light-map
  // atlases (at most max_size² texels of 16 bytes per baked object, usually far fewer).
  uint64_t sceneTriangles = 0;
  for (const Instance& inst : scene.instances) sceneTriangles += scene.meshes[inst.mesh]->triangleCount();
  for (size_t i = 0; i < scene.lights.size() && i < plan.shadowTechnique.size(); ++i) {
    const Light& l = scene.lights[i];
    switch (plan.shadowTechnique[i]) {
      case ShadowTechnique::ShadowMap: {
        const uint64_t res = uint64_t(l.shadowMap.resolution);
        bytes += res * res * 4 * uint64_t(shadowMapFaceCount(l)) + sceneTriangles * (64 + 4);
        break;
      }
      case ShadowTechnique::Stencil: bytes += sceneTriangles * 4 * (64 + 4 + 2 * 16); break;
      case ShadowTechnique::Projective: bytes += sceneTriangles * 2 * (64 + 4 + 12 * 3); break;
      case ShadowTechnique::Lightmap: {
        // The bake needs a BVH of its own when the plan has none.
        if (!plan.needsRayTracing)
          for (const Instance& inst : scene.instances) bytes += scene.meshes[inst.mesh]->triangleCount() * (12 + 96) + 256;
        const uint64_t cap = uint64_t(l.lightmap.maxSize) * uint64_t(l.lightmap.maxSize) * 16;
        const uint64_t baked = l.lightmap.receivers.empty() ? scene.instances.size() : l.lightmap.receivers.size();
        // Automatic charts: at least 9 texels per triangle, and twice the area × density² (a
        // triangle's chart is its bounding rectangle), bounded by the cap.
        const double density2 = double(l.lightmap.density) * double(l.lightmap.density);
        for (size_t k = 0; k < baked; ++k) {
          const Instance& inst = scene.instances[l.lightmap.receivers.empty() ? uint32_t(k) : l.lightmap.receivers[k]];
          const Mesh& m = *scene.meshes[inst.mesh];
          double area = 0.0;
          for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
            const DVec3 a(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t]]), 1.0)), b(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t + 1]]), 1.0)),
                c(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t + 2]]), 1.0));
            area += 0.5 * glm::length(glm::cross(b - a, c - a));
          }
          const double texels = std::max(double(m.triangleCount()) * 9.0, 2.0 * area * density2);
          bytes += std::min<uint64_t>(cap, uint64_t(std::min(texels * 16.0, 1e18)));
        }
        break;
      }
      default: break;
    }
  }
  // Environment maps that reflections read: a converted environment or a rendered probe (its six
  // faces' films while it is resampled), with the mips the lookup builds. Up to 8192² × 6 texels of
  // float RGB each; counted once per material, which may overcount maps that materials share.
  for (const Material& m : scene.materials) {
    if (effectiveReflection(m, scene.render) != ReflectionTechnique::EnvMap || !(m.envmap.convert || m.envmap.probe)) continue;
    int w = 0, h = 0;
    environmentImageSize(m.envmap.layout, m.envmap.size, w, h);
    bytes += textureBytesWithMips(w, h, 3, TexelFormat::Float);
    if (m.envmap.probe) bytes += 6 * uint64_t(m.envmap.size) * uint64_t(m.envmap.size) * 16;
  }
  return bytes;
}

ShadowTechnique effectiveShadow(const Light& light, const RenderSettings& render) {
  if (light.type == LightType::Ambient || light.shadow == ShadowTechnique::None) return ShadowTechnique::None;
  return render.reference ? ShadowTechnique::RayTraced : light.shadow;
}

ReflectionTechnique effectiveReflection(const Material& material, const RenderSettings& render) {
  if (material.reflection == ReflectionTechnique::None) return ReflectionTechnique::None;
  return render.reference ? ReflectionTechnique::RayTraced : material.reflection;
}

RenderPlan makeRenderPlan(const Scene& scene) {
  RenderPlan plan;
  plan.viewport = {scene.film.width, scene.film.height};
  plan.view = makeView(scene.camera, scene.film.width, scene.film.height);

  plan.instanceAlphaMask.assign(scene.instances.size(), nullptr);
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    if (std::optional<AlphaMask> mask = alphaMaskOf(scene, scene.materials[inst.material], *scene.meshes[inst.mesh])) {
      plan.alphaMasks.push_back(*mask);
      plan.instanceAlphaMask[i] = &plan.alphaMasks.back();
    }
  }
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = *scene.meshes[inst.mesh];
    if (mesh.triangleCount() == 0) continue;
    Mat4 clipFromObject = Mat4(DMat4(plan.view.clipFromRender) * plan.view.renderFromWorld * inst.worldFromObject);
    // Whole-instance frustum culling: all 8 box corners outside one plane.
    uint32_t all = ~0u;
    const Bounds3& b = mesh.bounds;
    for (int k = 0; k < 8; ++k) {
      Vec3 c{(k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y, (k & 4) ? b.hi.z : b.lo.z};
      all &= frustumOutcode(clipFromObject * Vec4(c, 1.0f));
    }
    if (all != 0) { ++plan.instancesCulled; continue; }
    bool mirrored = glm::determinant(DMat3(inst.worldFromObject)) < 0.0;
    plan.draws.push_back({&mesh, clipFromObject, i, scene.materials[inst.material].twoSided, mirrored, nullptr, plan.instanceAlphaMask[i]});
  }

  // Which effects are ray traced, and so whether a BVH is needed at all.
  std::vector<std::string> whyRays;
  size_t shadowLights = 0, mirrorMaterials = 0;
  // Stencil volumes extrude the silhouettes of triangles and projected shadows flatten whole
  // triangles: neither sees texels, so an alpha-masked caster casts them as if opaque (shadow maps
  // and rays cut its holes). Said in those passes' reasons.
  const std::string opaqueCasters = plan.alphaMasks.empty() ? std::string()
      : fmt::format("; the {} alpha-masked instance(s) cast as opaque (a volume or a flattened occluder is made of triangles, not texels)", plan.alphaMasks.size());
  for (const Light& l : scene.lights) {
    const ShadowTechnique t = effectiveShadow(l, scene.render);
    plan.tracedShadow.push_back(t == ShadowTechnique::RayTraced);
    plan.shadowMapped.push_back(t == ShadowTechnique::ShadowMap && !scene.instances.empty());
    plan.shadowTechnique.push_back(scene.instances.empty() ? ShadowTechnique::None : t);
    const int li = int(&l - scene.lights.data());
    if (t == ShadowTechnique::Stencil && !scene.instances.empty()) {
      plan.screenShadows = true;
      plan.passes.push_back({"shadow.stencil", fmt::format("light {} casts stencil shadow volumes ({}, {}-bit wrapping counters){}", l.name,
                                                           l.stencil.mode == StencilMode::Auto ? "z-pass or z-fail chosen per frame"
                                                           : l.stencil.mode == StencilMode::ZPass ? "z-pass" : "z-fail", l.stencil.bits, opaqueCasters), li});
    }
    if (t == ShadowTechnique::Lightmap && !scene.instances.empty())
      plan.passes.push_back({"shadow.lightmap", fmt::format("light {} is light-mapped: diffuse lighting and shadows baked with Embree rays at {:g} texels per unit, {}×{} samples per texel, into {} (cached on disk)",
                                                            l.name, l.lightmap.density, l.lightmap.samples, l.lightmap.samples,
                                                            l.lightmap.receivers.empty() ? std::string("every object") : fmt::format("{} object part(s)", l.lightmap.receivers.size())), li});
    if (t == ShadowTechnique::Projective && !scene.instances.empty()) {
      plan.screenShadows = true;
      plan.passes.push_back({"shadow.projective", fmt::format("light {} casts projected planar shadows onto {}{}", l.name, l.projective.receiver, opaqueCasters), li});
    }
    shadowLights += t == ShadowTechnique::RayTraced;
    if (plan.shadowMapped.back())
      plan.passes.push_back({"shadow.map", fmt::format("light {} casts shadow-mapped shadows: {} of {}², pcf {}", l.name,
                                                       shadowMapFaceCount(l) == 1 ? "one depth map" : "six depth maps (a cube)",
                                                       l.shadowMap.resolution, l.shadowMap.pcf), li});
  }
  std::vector<char> materialUsed(scene.materials.size(), 0);
  for (const Instance& inst : scene.instances) materialUsed[inst.material] = 1;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    bool traced = effectiveReflection(m, scene.render) == ReflectionTechnique::RayTraced && m.reflectivity != Rgb(0.0f) &&
                  scene.render.maxDepth > 0;
    plan.tracedReflection.push_back(traced);
    mirrorMaterials += traced && materialUsed[i];
    const bool envmap = effectiveReflection(m, scene.render) == ReflectionTechnique::EnvMap && m.reflectivity != Rgb(0.0f);
    plan.envmapReflection.push_back(envmap);
    if (envmap && materialUsed[i]) {
      if (m.envmap.probe)
        plan.passes.push_back({"envmap.probe", fmt::format("material {} reflects a cube map rendered from ({:g}, {:g}, {:g}), {} per face{}", m.name,
                                                           m.envmap.probePosition.x, m.envmap.probePosition.y, m.envmap.probePosition.z, m.envmap.size,
                                                           m.envmap.layout == EnvLayout::Cube ? "" : fmt::format(", converted to {}", layoutName(m.envmap.layout)))});
      else if (m.envmap.convert && scene.environment.image)
        plan.passes.push_back({"envmap.convert", fmt::format("material {} reflects the environment converted to {} at {}", m.name, layoutName(m.envmap.layout), m.envmap.size)});
    }
  }
  plan.rayTracedPrimary = scene.render.rayTracedPrimary;
  if (shadowLights) whyRays.push_back(fmt::format("ray-traced shadows for {} light{}", shadowLights, shadowLights == 1 ? "" : "s"));
  if (mirrorMaterials) whyRays.push_back(fmt::format("ray-traced reflections on {} material{} (max depth {})", mirrorMaterials, mirrorMaterials == 1 ? "" : "s", scene.render.maxDepth));
  if (plan.rayTracedPrimary) whyRays.push_back("ray-traced primary visibility (render.primary)");
  plan.needsRayTracing = !whyRays.empty() && !scene.instances.empty();

  if (plan.rayTracedPrimary) {
    plan.passes.push_back({"trace.primary", "render.primary is raytraced: one camera ray per pixel instead of the rasterizer"});
  } else {
    plan.passes.push_back({"raster.visibility", fmt::format("primary visibility: {} of {} instances in view, depth test reversed-Z, back faces culled unless two-sided",
                                                          plan.draws.size(), scene.instances.size())});
  }
  plan.passes.push_back({"shade", fmt::format("Blinn-Phong with {} lights{}", scene.lights.size(),
                                              scene.fog.mode == FogMode::None ? "" : ", fog")});
  if (scene.film.depthAov) plan.passes.push_back({"aov.depth", "film.aovs asks for depth"});
  if (scene.film.normalAov) plan.passes.push_back({"aov.normal", "film.aovs asks for normal"});
  if (shadowLights) plan.passes.push_back({"trace.shadows", whyRays.front()});
  if (mirrorMaterials) plan.passes.push_back({"trace.reflections", fmt::format("{} material(s) with reflectivity and reflection \"raytraced\"", mirrorMaterials)});
  // "primary=raster; reference=false; shadow[key]=raytraced; reflection[mirror]=raytraced max_depth=4"
  plan.techniques = fmt::format("primary={}; reference={}", plan.rayTracedPrimary ? "raytraced" : "raster", scene.render.reference);
  for (size_t i = 0; i < scene.lights.size(); ++i)
    if (scene.lights[i].type != LightType::Ambient)
      plan.techniques += fmt::format("; shadow[{}]={}", scene.lights[i].name,
                                     plan.tracedShadow[i]   ? std::string("raytraced")
                                     : plan.shadowMapped[i] ? fmt::format("shadowmap({})", scene.lights[i].shadowMap.resolution)
                                     : plan.shadowTechnique[i] == ShadowTechnique::Stencil    ? std::string("stencil")
                                     : plan.shadowTechnique[i] == ShadowTechnique::Projective ? std::string("projective")
                                     : plan.shadowTechnique[i] == ShadowTechnique::Lightmap   ? fmt::format("lightmap({:g})", scene.lights[i].lightmap.density)
                                                                                              : std::string("none"));
  for (size_t i = 0; i < scene.materials.size(); ++i)
    if (materialUsed[i] && scene.materials[i].reflectivity != Rgb(0.0f))
      plan.techniques += fmt::format("; reflection[{}]={}", scene.materials[i].name,
                                     plan.tracedReflection[i] ? "raytraced" : plan.envmapReflection[i] ? "envmap" : "none");
  plan.techniques += fmt::format("; max_depth={}", scene.render.maxDepth);
  if (plan.needsRayTracing) {
    std::string why;
    for (const auto& w : whyRays) why += (why.empty() ? "" : "; ") + w;
    plan.rayTracingReason = "Embree BVH built: " + why;
  } else {
    plan.rayTracingReason = "no light or material asks for a ray-traced effect: no Embree device, no BVH";
  }
  return plan;
}

}  // namespace glint
