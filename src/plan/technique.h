// The interface every technique module implements (docs/ADDING_A_TECHNIQUE.md). A technique is
// an approximation or a reference method for one effect — a shadow technique, a reflection
// technique, a whole-frame mode — with everything it needs in one place:
//
//   plan time (Technique, immutable, made by its registry entry from the Scene and the plan's
//   effective technique per light and material): its passes and their reasons, whether it needs
//   the frame's BVH (and why), its memory estimate;
//   frame time (prepare → PreparedTechnique): the per-frame step (build a map, bake, set up
//   volumes), which binds what the shader reads (its lookup) into the ShadeContext; an optional
//   per-tile step; its report (stats counters, details appended to its own passes' reasons).
//
// The registry (technique/registry.cpp) lists the modules; makeRenderPlan asks each entry, and the
// plan's list is what the renderer runs, what --stats prints and what the memory estimate sums.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "plan/planned_pass.h"
#include "scene/scene.h"

namespace glint {

struct RenderPlan;
struct RenderStats;
struct Frame;     // technique/frame.h: what the renderer hands a technique's prepare step
struct TileStep;  // technique/frame.h: one tile's visibility, for a per-tile step

// One technique's work in one frame. Its tile step runs concurrently on many tiles: const.
class PreparedTechnique {
 public:
  virtual ~PreparedTechnique() = default;
  // Per tile, after the tile's visibility pass and before it is shaded (screen-space shadows
  // write their lit masks). Returns the fragments it drew.
  virtual bool hasTileStep() const { return false; }
  virtual uint64_t tileStep(const TileStep&) const { return 0; }
  // After the frame: counters into `stats`, details appended to the reasons of the passes this
  // technique put in the plan (`ownPasses`, in the order Technique::passes gave them).
  virtual void report(RenderStats& stats, std::vector<PlannedPass>& ownPasses) const {
    (void)stats;
    (void)ownPasses;
  }
};

class Technique {
 public:
  virtual ~Technique() = default;
  // The plan's entries for this technique (one per light it serves, …), with their reasons.
  virtual std::vector<PlannedPass> passes() const = 0;
  // Non-empty: the frame's Embree BVH is built for this technique, for this reason.
  virtual std::string rayTracingReason() const { return {}; }
  // Bytes its frame-time step allocates (maps, volumes, atlases, a BVH of its own), estimated
  // before anything is allocated.
  virtual uint64_t frameBytes(const Scene& scene, const RenderPlan& plan) const {
    (void)scene;
    (void)plan;
    return 0;
  }
  // The per-frame step; null when the technique has nothing to do per frame.
  virtual std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const {
    (void)frame;
    return nullptr;
  }
};

// A registry line: the technique's name and its factory, which returns the technique for this
// scene and plan (effective techniques already decided) or null when the scene does not use it.
struct TechniqueEntry {
  std::string name;
  std::function<std::shared_ptr<const Technique>(const Scene&, const RenderPlan&)> make;
};
using TechniqueRegistry = std::vector<TechniqueEntry>;

}  // namespace glint
