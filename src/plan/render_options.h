// What a render is asked to do beyond the scene (threads, memory, caches shared across renders)
// and what it reports (--stats): the types the render API, the techniques and their callers share.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/pixel_window.h"
#include "film/film_precision.h"
#include "plan/planned_pass.h"

namespace glint {

struct TechniqueEntry;  // plan/technique.h

struct RenderOptions {
  int threads = 0;                                 // 0: all hardware threads
  uint64_t maxMemoryBytes = 0;                     // 0: 90 % of the machine's memory
  // The phase under way ("bvh", "setup+bin", a technique's step such as "shadow.shadowmap" or
  // "lightmap.bake", "raster+shade") and the fraction of it done: 0 when a phase starts, then as
  // it advances where it can tell (the tiles, a bake's charts). Called from worker threads;
  // the callee throttles.
  std::function<void(const std::string& phase, double fraction)> progress;
  std::string lightmapCache;                       // folder for baked light maps; empty: no disk cache
  bool doubleShading = false;                      // the precision reference: shadeTileInDouble (tests, R5)
  bool batchedShading = true;                      // SIMD batches for plain Blinn-Phong (shade_batch.h); off: per pixel, same bits
  class TracerCache* tracers = nullptr;            // share BVHs with other renders (glint compare); null: build each
  struct TriangleBins* reuseBins = nullptr;        // storage for the visibility pass's bins kept across renders (repeated frames)
  const class LightmapMemory* lightmapsFrom = nullptr;  // light-map bakes of earlier renders (glint compare); null: none
  class LightmapMemory* lightmapsInto = nullptr;        // where this render keeps the bakes it makes; null: nowhere
  const std::vector<TechniqueEntry>* techniques = nullptr;  // the technique table; null: the built-in one (technique/registry.h)
  // Only the tiles that share a pixel with this window are rasterized and shaded; the film's
  // other pixels are left unwritten. Whole (the default): every tile. Techniques' own renders
  // (maps, probes, bakes) are never cropped, so the window's pixels equal the full frame's.
  PixelWindow crop;
  // How the film keeps colour and coverage (film/film.h). Half only where the film's one reader is
  // the half EXR writer (glint render -o X.exr without --preview): the same file, half the memory.
  FilmPrecision filmPrecision = FilmPrecision::Float;
};

struct RenderStats {
  std::vector<std::pair<std::string, double>> phaseSeconds;  // in execution order
  uint64_t trianglesIn = 0, instancesCulled = 0, frustumCulled = 0, backfaceCulled = 0, degenerate = 0, clipped = 0,
           trianglesSetup = 0, fragmentsRasterized = 0, fragmentsShaded = 0, nonFinitePixels = 0;
  uint64_t fragmentsBatched = 0;  // of fragmentsShaded: through SIMD batches (shade_batch.h)
  // The shade pass's triangle set-ups (a tile sets up each triangle it meets, at least once), and
  // of those the ones whose interpolation planes were set up in lanes (a single-sample tile's all).
  uint64_t shadingSetups = 0, shadingSetupsInLanes = 0;
  int msaaSamples = 1;            // render.msaa
  uint64_t edgePixels = 0;        // multisampled: pixels whose samples differ, shaded by fragment
  uint64_t shadowRays = 0, reflectionRays = 0, primaryRays = 0, shadowMapFragments = 0, stencilFragments = 0;
  uint64_t lightmapTexels = 0, lightmapRays = 0;  // texels baked or loaded; rays spent baking (0 on a cache hit)
  int lightmapsLoaded = 0, lightmapsBaked = 0;     // per light: from the disk cache (or an earlier render's bake), or baked now
  int lightmapsShared = 0;                         // of lightmapsLoaded: from RenderOptions::lightmapsFrom
  int threads = 0;
  bool embreeDeviceCreated = false;
  bool bvhReused = false;  // the BVH came from RenderOptions::tracers, built by an earlier render
  FilmPrecision filmPrecision = FilmPrecision::Float;  // how the film kept colour and coverage
  std::vector<PlannedPass> passes;
  std::string rayTracing;
  std::string techniques;  // RenderPlan::techniqueSummary
  double bvhSeconds = 0.0;
  // Counters a technique reports under its own names (Technique::report), in --stats "counters".
  std::map<std::string, uint64_t> counters;

  void addPhase(const std::string& name, double seconds) { phaseSeconds.emplace_back(name, seconds); }
  double phase(const std::string& name) const;
};

}  // namespace glint
