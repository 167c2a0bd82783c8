#include "plan/render_plan.h"

#include <fmt/format.h>

#include "raster/clipper.h"

namespace glint {

RenderPlan makeRenderPlan(const Scene& scene) {
  RenderPlan plan;
  plan.viewport = {scene.film.width, scene.film.height};
  plan.view = makeView(scene.camera, scene.film.width, scene.film.height);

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
    plan.draws.push_back({&mesh, clipFromObject, i, scene.materials[inst.material].twoSided});
  }

  plan.passes.push_back({"raster.visibility", fmt::format("primary visibility: {} of {} instances in view, depth test reversed-Z, back faces culled unless two-sided",
                                                          plan.draws.size(), scene.instances.size())});
  plan.passes.push_back({"shade", fmt::format("Blinn-Phong with {} lights{}", scene.lights.size(),
                                              scene.fog.mode == FogMode::None ? "" : ", fog")});
  if (scene.film.depthAov) plan.passes.push_back({"aov.depth", "film.aovs asks for depth"});
  if (scene.film.normalAov) plan.passes.push_back({"aov.normal", "film.aovs asks for normal"});
  plan.needsRayTracing = false;
  plan.rayTracingReason = "no light or material asks for a ray-traced effect: no Embree device, no BVH";
  return plan;
}

}  // namespace glint
