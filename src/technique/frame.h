// What the renderer hands a technique's frame-time steps (plan/technique.h): the scene, its plan,
// the render's options, the shading context whose lookups the technique binds, the frame's stats,
// and the services a technique may call — the frame's BVH, a nested render (probes), timing.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "film/film.h"
#include "plan/render_options.h"
#include "plan/render_plan.h"
#include "raster/rasterizer.h"
#include "shading/surface_shader.h"
#include "trace/ray_tracer.h"

namespace glint {

struct Frame {
  const Scene& scene;
  const RenderPlan& plan;
  const RenderOptions& options;
  ShadeContext& shading;  // the lookups the shader reads: a technique binds its own here
  // The frame's BVH when the plan needs one (built before any step runs); otherwise one built
  // for the caller on demand (a light-map bake), which the caller releases when it is done.
  std::function<std::shared_ptr<const RayTracer>()> tracer;
  // A nested render of another scene with this render's options (a probe's six views).
  std::function<Film(const Scene&)> render;
  // Ends the --stats phase that has run since the last call, under `name`.
  std::function<void(const std::string& name)> endPhase;

  // Screen-space shadow slots: a technique with a tile step takes `n` lit masks per tile (one per
  // light it serves); the shade pass reads light i's mask at shading.screenShadowSlot[i].
  int screenSlots = 0;
  int takeScreenSlots(int n) {
    const int first = screenSlots;
    screenSlots += n;
    return first;
  }
};

// One tile for a per-tile step, after its visibility pass.
struct TileStep {
  const TriangleBins& visibility;             // the frame's visibility bins (triangle → draw)
  const std::vector<uint32_t>& drawInstance;  // draw → scene instance
  int tile = 0;
  const TileTarget& vis;                      // the tile's depth and triangle ids
  uint32_t* stencil = nullptr;                // TileTarget::kPixels of scratch
  uint8_t* lit = nullptr;                     // the tile's lit masks, slot-major, kPixels per slot
  SampleOffset sample;                        // where in each pixel `vis` was rasterized (render.msaa: one step per sample)
};

}  // namespace glint
