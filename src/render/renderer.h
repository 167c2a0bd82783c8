// The driver (the render API that the CLI, compare and the tests call): Scene → RenderPlan →
// its techniques prepared in order → tiles (visibility, the techniques' tile steps, shading) → Film,
// with timings and counters for --stats.
// Threads come from one oneTBB arena; the output does not depend on their number.
#pragma once
#include "film/film.h"
#include "plan/render_options.h"
#include "plan/render_plan.h"
#include "technique/registry.h"

namespace glint {

struct RenderResult {
  Film film;
  RenderStats stats;
};

RenderResult renderScene(const Scene& scene, const RenderOptions& options = {});
// Renders into `film`, reusing its storage when it already has the scene's size and channels
// (repeated frames then pay no page faults, as a GPU-style renderer reusing its framebuffer).
RenderStats renderInto(const Scene& scene, const RenderOptions& options, Film& film);

}  // namespace glint
