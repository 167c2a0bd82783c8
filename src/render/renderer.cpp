#include "render/renderer.h"

#include "core/checked_math.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <memory>

#include "core/memory.h"
#include "raster/rasterizer.h"
#include "raster/triangle_setup.h"
#include "shading/mip_pyramids.h"
#include "shading/shade_batch.h"
#include "shading/shade_pass.h"
#include "shading/surface_aovs.h"
#include "render/tracer_cache.h"
#include "technique/frame.h"
#include "technique/primary_pass.h"
#include "technique/registry.h"
#include "trace/ray_tracer.h"

namespace glint {

double RenderStats::phase(const std::string& name) const {
  for (const auto& [n, s] : phaseSeconds)
    if (n == name) return s;
  return 0.0;
}

namespace {
struct Stopwatch {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  double lap() {
    auto now = std::chrono::steady_clock::now();
    double s = std::chrono::duration<double>(now - start).count();
    start = now;
    return s;
  }
};
}  // namespace

RenderResult renderScene(const Scene& scene, const RenderOptions& options) {
  RenderResult result;
  result.stats = renderInto(scene, options, result.film);
  result.stats.filmPrecision = result.film.precision();
  return result;
}

namespace {
// The surface AOVs of one output pixel from its factor×factor block: position, UV and albedo
// averaged over the covered samples (a mean with the background's zeros would be no point of
// any surface), the ids of the block's centre sample (ids do not average).
// Whether sample k of the big film sees a surface: its coverage, or its ids without one (every
// sample when the film has neither).
bool sampleSeesSurface(const Film& big, size_t k) {
  if (!big.alpha.empty()) return big.alpha[k] > 0.0f;
  return !big.instanceId.empty() ? big.instanceId[k] != 0 : big.materialId.empty() || big.materialId[k] != 0;
}

SurfaceAovs downsampledSurfaceAovs(const Film& big, int factor, int x, int y) {
  SurfaceAovs a;
  int covered = 0;
  for (int j = 0; j < factor; ++j)
    for (int i = 0; i < factor; ++i) {
      const size_t k = big.index(x * factor + i, y * factor + j);
      if (!sampleSeesSurface(big, k)) continue;
      ++covered;
      if (!big.position.empty()) a.position += big.position[k];
      if (!big.uv.empty()) a.uv += big.uv[k];
      if (!big.albedo.empty()) a.albedo += big.albedo[k];
    }
  if (covered > 0) {
    const float inv = 1.0f / float(covered);
    a.position *= inv;
    a.uv *= inv;
    a.albedo *= inv;
  }
  const size_t centre = big.index(x * factor + factor / 2, y * factor + factor / 2);
  if (!big.instanceId.empty()) a.instanceId = big.instanceId[centre];
  if (!big.materialId.empty()) a.materialId = big.materialId[centre];
  return a;
}

// Light l's visibility AOV of one output pixel: the mean over the covered samples (the
// background's 0 is no visibility), 0 where none is covered.
float downsampledVisibility(const Film& big, int factor, int x, int y, size_t l) {
  float v = 0.0f;
  int covered = 0;
  for (int j = 0; j < factor; ++j)
    for (int i = 0; i < factor; ++i) {
      const size_t k = big.index(x * factor + i, y * factor + j);
      if (!sampleSeesSurface(big, k)) continue;
      v += big.visibility[l][k];
      ++covered;
    }
  return covered > 0 ? v / float(covered) : 0.0f;
}

// Box filter of factor×factor blocks: the supersampled reference's pixel is the mean of its
// samples (every channel: depth, normal and alpha, the pixel's covered fraction, included; the
// surface AOVs as downsampledSurfaceAovs says).
void downsampleInto(const Film& big, int factor, const Scene& scene, const PixelWindow& crop, FilmPrecision precision, Film& film) {
  film = Film(scene.film, scene.lights, precision);
  const float inv = 1.0f / float(factor * factor);
  const PixelWindow w = crop.within(film.width, film.height);  // only the pixels rendered
  tbb::parallel_for(w.y0, w.y1, [&](int y) {
    for (int x = w.x0; x < w.x1; ++x) {
      Rgb c(0.0f);
      float z = 0.0f;
      Vec3 n(0.0f);
      float a = 0.0f;
      for (int j = 0; j < factor; ++j)
        for (int i = 0; i < factor; ++i) {
          const size_t k = big.index(x * factor + i, y * factor + j);
          c += big.color[k];
          if (!big.depth.empty()) z += big.depth[k];
          if (!big.normal.empty()) n += big.normal[k];
          if (!big.alpha.empty()) a += big.alpha[k];
        }
      const size_t o = film.index(x, y);
      film.setColor(o, c * inv);
      if (!film.depth.empty()) film.depth[o] = z * inv;
      if (!film.normal.empty()) film.normal[o] = n * inv;
      film.setAlpha(o, a * inv);
      if (film.hasSurfaceAovs()) film.writeSurfaceAovs(o, downsampledSurfaceAovs(big, factor, x, y));
      for (size_t l = 0; l < film.visibility.size(); ++l)
        if (!film.visibility[l].empty()) film.visibility[l][o] = downsampledVisibility(big, factor, x, y, l);
    }
  });
}
}  // namespace

namespace {

// The supersampled frame: rendered at n× the size, box-filtered down.
RenderStats renderSupersampled(const Scene& scene, const RenderOptions& options, Film& film) {
  const int n = scene.render.supersample;
  Scene big = scene;
  big.render.supersample = 1;
  big.film.width *= n;
  big.film.height *= n;
  Film bigFilm;
  RenderOptions bigOptions = options;
  bigOptions.filmPrecision = FilmPrecision::Float;  // the samples are averaged: only the result is stored as the file will be
  bigOptions.crop = options.crop.whole() ? PixelWindow{} : options.crop.scaled(n);
  RenderStats stats = renderInto(big, bigOptions, bigFilm);
  Stopwatch sw;
  int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena(threads).execute([&] { downsampleInto(bigFilm, n, scene, options.crop, options.filmPrecision, film); });
  film.nonFiniteRepaired = bigFilm.nonFiniteRepaired;
  stats.addPhase("downsample", sw.lap());
  return stats;
}

// What loading holds (decoded images, meshes) and what the frame will allocate, against the limit.
void checkFrameMemory(const Scene& scene, const RenderPlan& plan, const RenderOptions& options) {
  const uint64_t limit = options.maxMemoryBytes ? options.maxMemoryBytes : defaultMemoryLimit();
  const uint64_t need = saturatingAdd(estimateFrameBytes(scene, plan, options.crop), scene.loadedBytes);
  const PixelWindow w = options.crop.within(scene.film.width, scene.film.height);
  if (limit && need > limit)
    throw InputError(fmt::format("the render would need about {} ({}×{} film{}, {} triangles in view{}, {} loaded), more than the {} allowed (--max-memory)",
                                 formatBytes(need), scene.film.width, scene.film.height,
                                 options.crop.whole() ? std::string() : fmt::format(", its {}×{} crop", w.width(), w.height()), scene.triangleCount(),
                                 plan.needsRayTracing ? ", a BVH" : "", formatBytes(scene.loadedBytes), formatBytes(limit)));
}

// The visibility pass's set-up: every drawn triangle through the vertex stage, clipped, snapped
// and binned into the frame's tiles (none with ray-traced primaries: only the tile grid).
void setupVisibility(const Scene& scene, const RenderPlan& plan, const RenderOptions& options, TriangleBins& bins, RenderStats& stats) {
  if (plan.rayTracedPrimary) {
    bins.grid = TileGrid(scene.film.width, scene.film.height);
    stats.trianglesIn = scene.triangleCount();
    return;
  }
  SetupCounters counters;
  setupAndBinInto(plan.draws, plan.visibilityState, plan.viewport, counters, bins);
  if (!options.reuseBins) bins.releaseScratch();  // a single render: not held through rasterization
  stats.trianglesIn = counters.trianglesIn;
  stats.frustumCulled = counters.frustumCulled;
  stats.backfaceCulled = counters.backfaceCulled;
  stats.degenerate = counters.degenerate;
  stats.clipped = counters.clipped;
  stats.trianglesSetup = counters.setup;
}

struct TileCounters {
  std::atomic<uint64_t> rasterized{0}, shaded{0}, batched{0}, setups{0}, setupsInLanes{0}, edgePixels{0}, nonFinite{0}, shadowRays{0}, reflectionRays{0}, primaryRays{0}, tileStepFragments{0};
  std::atomic<int> tilesDone{0};
};

// A tile's visibility pass and its techniques' tile steps (screen-space shadows): once at the
// pixel centres into `vis` and `lit`, or, multisampled, once per sample position into `ms`, then
// resolved into `vis` and the masks the shade pass reads. Returns those masks (null without).
const uint8_t* rasterizeTileAndSteps(const RenderPlan& plan, const ShadeContext& shading, const TriangleBins& bins, const Frame& frame,
                                     const std::vector<const PreparedTechnique*>& tileSteps, int tile, TileTarget& vis, std::vector<uint32_t>& stencil,
                                     std::vector<uint8_t>& lit, MultisampleTile* ms, TileCounters& n) {
  const std::vector<DrawItem>* masked = plan.alphaMasks.empty() ? nullptr : &plan.draws;
  if (!ms) {
    n.rasterized += rasterizeTile(bins, tile, plan.visibilityState, vis, masked);
    const TileStep step{bins, shading.drawInstance, tile, vis, stencil.data(), lit.data()};
    for (const PreparedTechnique* t : tileSteps) n.tileStepFragments += t->tileStep(step);
    return frame.screenSlots ? lit.data() : nullptr;
  }
  TileTarget* targets[SamplePattern::kMaxSamples];
  for (int s = 0; s < ms->pattern.count; ++s) targets[s] = ms->samples[size_t(s)].get();
  n.rasterized += rasterizeTileSamples(bins, tile, plan.visibilityState, targets, ms->pattern, masked);
  for (int s = 0; s < ms->pattern.count; ++s) {
    const TileStep step{bins, shading.drawInstance, tile, *targets[s], stencil.data(), ms->litOf(s), ms->pattern.at[size_t(s)]};
    for (const PreparedTechnique* t : tileSteps) n.tileStepFragments += t->tileStep(step);
  }
  resolveSamples(*ms, vis);
  return frame.screenSlots ? ms->resolved.lit.data() : nullptr;
}

// Rasterize and shade tile by tile: a tile's depth and ids are still in cache when its techniques'
// tile steps (screen-space shadows) run and when it is shaded.
void renderTiles(const RenderPlan& plan, const RenderOptions& options, const ShadeContext& shading, const TriangleBins& bins, const Frame& frame,
                 const std::vector<const PreparedTechnique*>& tileSteps, Film& film, TileCounters& n) {
  // The tiles the crop window touches (all of them without one); a tile is always processed whole,
  // so each pixel's computation is the same as in the full frame.
  std::vector<int> work;
  for (int tile = 0; tile < bins.grid.count(); ++tile) {
    const TileRect r = tileRect(bins.grid, tile);
    if (options.crop.overlaps(r.x0, r.y0, r.x1, r.y1)) work.push_back(tile);
  }
  const int tiles = int(work.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& range) {
    std::unique_ptr<TileTarget> vis;  // 32 KiB, reused for the tiles of this range
    std::unique_ptr<MultisampleTile> ms;  // render.msaa > 1: a target per sample
    std::vector<uint32_t> stencil;
    std::vector<uint8_t> lit;
    for (int k = range.begin(); k != range.end(); ++k) {
      const int tile = work[size_t(k)];
      ShadeCounts c;
      if (plan.rayTracedPrimary) {
        c = tracePrimaryTile(shading, tileRect(bins.grid, tile), film);
      } else if (bins.tileIsEmpty(tile)) {
        fillBackground(shading, tileRect(bins.grid, tile), film);
      } else {
        if (!vis) {
          vis = std::make_unique<TileTarget>();
          stencil.resize(TileTarget::kPixels);
          lit.resize(size_t(frame.screenSlots) * TileTarget::kPixels);
          if (plan.samplePattern.count > 1) ms = std::make_unique<MultisampleTile>(plan.samplePattern, frame.screenSlots);
        }
        const uint8_t* litMasks = rasterizeTileAndSteps(plan, shading, bins, frame, tileSteps, tile, *vis, stencil, lit, ms.get(), n);
        c = options.doubleShading ? shadeTileInDouble(shading, bins, *vis, film) : shadeTile(shading, bins, *vis, film, litMasks, ms.get());
        if (film.hasSurfaceAovs()) writeSurfaceAovTile(shading, bins, *vis, film);
        if (film.hasVisibility()) c.rays.add(writeVisibilityTile(shading, bins, *vis, film, litMasks));
      }
      n.shaded += c.shaded;
      n.batched += c.batched;
      n.setups += c.setups;
      n.setupsInLanes += c.setupsInLanes;
      n.edgePixels += c.edgePixels;
      n.nonFinite += c.nonFinite;
      n.shadowRays += c.rays.shadowRays;
      n.reflectionRays += c.rays.reflectionRays;
      n.primaryRays += c.rays.primaryRays;
      int done = ++n.tilesDone;
      if (options.progress) options.progress(plan.rayTracedPrimary ? "trace+shade" : "raster+shade", static_cast<double>(done) / tiles);
    }
  });
}

// Each prepared technique's report: counters into the stats, details into its own passes.
void reportTechniques(const RenderPlan& plan, const std::vector<std::unique_ptr<PreparedTechnique>>& prepared, RenderStats& stats) {
  stats.passes = plan.passes;
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    if (!prepared[i]) continue;
    const PlanStep& step = plan.steps[i];
    const auto first = stats.passes.begin() + std::ptrdiff_t(step.firstPass);
    std::vector<PlannedPass> own(first, first + std::ptrdiff_t(step.passCount));
    prepared[i]->report(stats, own);
    std::copy(own.begin(), own.end(), first);
  }
}

// One frame inside the render's arena: plan → BVH → visibility set-up → the plan's techniques
// prepared in order → tiles → stats.
void renderFrame(const Scene& scene, const RenderOptions& options, Film& film, RenderStats& stats) {
  Stopwatch sw;
  const RenderPlan plan = makeRenderPlan(scene, options.techniques ? *options.techniques : builtinTechniques());
  stats.rayTracing = plan.rayTracingReason;
  stats.techniques = plan.techniqueSummary;
  stats.instancesCulled = plan.instancesCulled;
  stats.addPhase("plan", sw.lap());
  checkFrameMemory(scene, plan, options);

  // The BVH exists only when some pass traces rays; a sweep shares it between its renders.
  auto makeTracer = [&]() {
    if (options.progress) options.progress("bvh", 0.0);
    bool built = true;
    std::shared_ptr<const RayTracer> t = options.tracers ? options.tracers->get(scene, plan.view, built) : std::make_shared<const RayTracer>(scene, plan.view);
    stats.embreeDeviceCreated = true;
    if (built) stats.bvhSeconds = t->buildSeconds();
    else stats.bvhReused = true;
    stats.addPhase("bvh", sw.lap());
    return t;
  };
  std::shared_ptr<const RayTracer> tracer;
  if (plan.needsRayTracing) tracer = makeTracer();

  TriangleBins ownBins;
  TriangleBins& bins = options.reuseBins ? *options.reuseBins : ownBins;
  if (options.progress && !plan.rayTracedPrimary) options.progress("setup+bin", 0.0);
  setupVisibility(scene, plan, options, bins, stats);
  if (!plan.rayTracedPrimary) stats.addPhase("setup+bin", sw.lap());

  if (!film.matches(scene.film, scene.lights, options.filmPrecision)) film = Film(scene.film, scene.lights, options.filmPrecision);
  ShadeContext shading = prepareShading(scene, plan, tracer.get());
  shading.batchedShading = options.batchedShading;
  stats.addPhase("allocate", sw.lap());
  if (buildMipPyramids(scene) > 0) stats.addPhase("mips", sw.lap());  // not inside the tiles: shading/mip_pyramids.h

  // The plan's techniques, in order: each binds its lookups into the shading context.
  RenderOptions nested = options;
  nested.progress = nullptr;
  nested.reuseBins = nullptr;  // a probe's views must not overwrite this frame's bins
  nested.crop = {};            // nor be cropped
  nested.filmPrecision = FilmPrecision::Float;  // techniques read their renders' films as floats
  Frame frame{scene, plan, options, shading,
              [&] { return tracer ? tracer : makeTracer(); },
              [&](const Scene& s) { return renderScene(s, nested).film; },
              [&](const std::string& name) { stats.addPhase(name, sw.lap()); }};
  std::vector<std::unique_ptr<PreparedTechnique>> prepared;
  std::vector<const PreparedTechnique*> tileSteps;
  for (const PlanStep& step : plan.steps) {
    if (options.progress) options.progress(step.name, 0.0);
    prepared.push_back(step.technique->prepare(frame));
    if (prepared.back() && prepared.back()->hasTileStep()) tileSteps.push_back(prepared.back().get());
  }
  decideMaterialShading(shading);  // the lookups are final: light maps, screen shadows

  TileCounters n;
  renderTiles(plan, options, shading, bins, frame, tileSteps, film, n);
  stats.fragmentsRasterized = n.rasterized;
  stats.stencilFragments = n.tileStepFragments;
  stats.fragmentsShaded = n.shaded;
  stats.fragmentsBatched = n.batched;
  stats.shadingSetups = n.setups;
  stats.shadingSetupsInLanes = n.setupsInLanes;
  stats.msaaSamples = plan.samplePattern.count;
  stats.edgePixels = n.edgePixels;
  stats.nonFinitePixels = n.nonFinite;
  stats.shadowRays = n.shadowRays;
  stats.reflectionRays = n.reflectionRays;
  stats.primaryRays = n.primaryRays;
  film.nonFiniteRepaired = n.nonFinite;
  stats.addPhase(plan.rayTracedPrimary ? "trace+shade" : "raster+shade", sw.lap());
  reportTechniques(plan, prepared, stats);
  // Handing the frame's set-up storage back to the system is not free (unmapping ~1 GiB at
  // 10 M triangles): timed as its own phase so that the phases add up to the render.
  prepared.clear();
  ownBins = TriangleBins();
  stats.addPhase("release", sw.lap());
}

}  // namespace

RenderStats renderInto(const Scene& scene, const RenderOptions& options, Film& film) {
  if (scene.render.supersample > 1) return renderSupersampled(scene, options, film);
  RenderStats stats;
  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  stats.threads = threads;
  tbb::task_arena(threads).execute([&] { renderFrame(scene, options, film, stats); });
  return stats;
}

}  // namespace glint
