#include "app/renderer.h"

#include "core/checked_math.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <memory>

#include "app/environment_pass.h"
#include "app/lightmap_pass.h"
#include "app/tracer_cache.h"
#include "core/memory.h"
#include "raster/rasterizer.h"
#include "raster/screen_shadows.h"
#include "raster/triangle_setup.h"
#include "shading/shade_batch.h"
#include "shading/shade_pass.h"
#include "trace/primary_pass.h"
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
  return result;
}

namespace {
// Box filter of factor×factor blocks: the supersampled reference's pixel is the mean of its
// samples (every channel, depth and normal included).
void downsampleInto(const Film& big, int factor, const FilmSettings& settings, Film& film) {
  film = Film(settings);
  const float inv = 1.0f / float(factor * factor);
  tbb::parallel_for(0, film.height, [&](int y) {
    for (int x = 0; x < film.width; ++x) {
      Rgb c(0.0f);
      float z = 0.0f;
      Vec3 n(0.0f);
      for (int j = 0; j < factor; ++j)
        for (int i = 0; i < factor; ++i) {
          const size_t k = big.index(x * factor + i, y * factor + j);
          c += big.color[k];
          if (!big.depth.empty()) z += big.depth[k];
          if (!big.normal.empty()) n += big.normal[k];
        }
      const size_t o = film.index(x, y);
      film.color[o] = c * inv;
      if (!film.depth.empty()) film.depth[o] = z * inv;
      if (!film.normal.empty()) film.normal[o] = n * inv;
    }
  });
}
}  // namespace

RenderStats renderInto(const Scene& scene, const RenderOptions& options, Film& film) {
  if (scene.render.supersample > 1) {
    const int n = scene.render.supersample;
    Scene big = scene;
    big.render.supersample = 1;
    big.film.width *= n;
    big.film.height *= n;
    Film bigFilm;
    RenderStats stats = renderInto(big, options, bigFilm);
    Stopwatch sw;
    int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    tbb::task_arena(threads).execute([&] { downsampleInto(bigFilm, n, scene.film, film); });
    film.nonFiniteRepaired = bigFilm.nonFiniteRepaired;
    stats.addPhase("downsample", sw.lap());
    return stats;
  }
  RenderStats stats;
  int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  stats.threads = threads;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    Stopwatch sw;
    RenderPlan plan = makeRenderPlan(scene);
    stats.passes = plan.passes;
    stats.rayTracing = plan.rayTracingReason;
    stats.techniques = plan.techniques;
    stats.instancesCulled = plan.instancesCulled;
    stats.addPhase("plan", sw.lap());
    const uint64_t limit = options.maxMemoryBytes ? options.maxMemoryBytes : defaultMemoryLimit();
    // What loading holds (decoded images, meshes) and what the frame will allocate.
    const uint64_t need = saturatingAdd(estimateFrameBytes(scene, plan), scene.loadedBytes);
    if (limit && need > limit)
      throw InputError(fmt::format("the render would need about {} ({}×{} film, {} triangles in view{}, {} loaded), more than the {} allowed (--max-memory)",
                                   formatBytes(need), scene.film.width, scene.film.height, scene.triangleCount(), plan.needsRayTracing ? ", a BVH" : "",
                                   formatBytes(scene.loadedBytes), formatBytes(limit)));

    // Environment maps that reflections read: converted environments and rendered probes.
    ReflectionMaps reflectionMaps = buildReflectionMaps(scene, plan, options);
    if (!reflectionMaps.maps.empty()) stats.addPhase("envmap", sw.lap());

    // The BVH exists only when some pass traces rays; a sweep shares it between its renders.
    auto makeTracer = [&]() {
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

    SetupCounters counters;
    TriangleBins ownBins;
    TriangleBins& bins = options.reuseBins ? *options.reuseBins : ownBins;
    if (!plan.rayTracedPrimary) {
      setupAndBinInto(plan.draws, plan.visibilityState, plan.viewport, counters, bins);
      if (!options.reuseBins) bins.releaseScratch();  // a single render: not held through rasterization
      stats.trianglesIn = counters.trianglesIn;
      stats.frustumCulled = counters.frustumCulled;
      stats.backfaceCulled = counters.backfaceCulled;
      stats.degenerate = counters.degenerate;
      stats.clipped = counters.clipped;
      stats.trianglesSetup = counters.setup;
      stats.addPhase("setup+bin", sw.lap());
    } else {
      bins.grid = TileGrid(scene.film.width, scene.film.height);
      stats.trianglesIn = scene.triangleCount();
    }

    const size_t pixels = size_t(scene.film.width) * scene.film.height;
    if (film.width != scene.film.width || film.height != scene.film.height || film.depth.size() != (scene.film.depthAov ? pixels : 0) ||
        film.normal.size() != (scene.film.normalAov ? pixels : 0))
      film = Film(scene.film);
    ShadeContext shading = prepareShading(scene, plan, tracer.get());
    shading.batchedShading = options.batchedShading;
    shading.envmapReflection = reflectionMaps.perMaterial;
    // Shadow maps: one depth-only pass per light that asks for one, over every instance.
    std::vector<ShadowMap> shadowMaps;
    shadowMaps.reserve(scene.lights.size());
    if (std::find(plan.shadowMapped.begin(), plan.shadowMapped.end(), 1) != plan.shadowMapped.end()) {
      std::vector<ShadowCaster> casters;
      Bounds3 bounds;
      for (size_t k = 0; k < shading.instances.size(); ++k) {
        const InstanceShading& inst = shading.instances[k];
        casters.push_back({inst.mesh, inst.renderFromObject, plan.instanceAlphaMask[k]});
        bounds.extend(transformBounds(inst.renderFromObject, inst.mesh->bounds));
      }
      TriangleBins shadowBins;  // shared by every light's faces: their pages are faulted once
      for (size_t i = 0; i < scene.lights.size(); ++i) {
        if (!plan.shadowMapped[i]) continue;
        shadowMaps.push_back(renderShadowMap(scene.lights[i], Vec3(shading.lights[i].position), casters, bounds, &shadowBins));
        shading.shadowMaps[i] = &shadowMaps.back();
        shading.anyShadowMap = true;
        stats.shadowMapFragments += shadowMaps.back().fragments;
      }
      stats.addPhase("shadowmap", sw.lap());
    }
    // Stencil shadow volumes and projected planar shadows: geometry built and set up once, the
    // stencil passes run per tile after the tile's visibility.
    ScreenShadows screenShadows;
    if (plan.screenShadows && !plan.rayTracedPrimary) {
      screenShadows = prepareScreenShadows(scene, plan.view, plan.viewport, plan.shadowTechnique);
      shading.screenShadowSlot = screenShadows.slotOfLight;
      shading.anyScreenShadow = !screenShadows.empty();
      for (const ScreenShadowLight& slot : screenShadows.lights) {
        const std::string pass = slot.technique == ShadowTechnique::Stencil ? "shadow.stencil" : "shadow.projective";
        for (PlannedPass& p : stats.passes)
          if (p.name == pass && p.light == int(slot.light)) p.reason += ": " + slot.summary;
      }
      stats.addPhase("shadow.screen.setup", sw.lap());
    }
    // Light maps: atlases, then the disk cache, then a bake of what it lacked (with a BVH of its
    // own when no other pass needs one).
    std::vector<LightmapJob> lightmaps;
    std::shared_ptr<const RayTracer> bakeTracer;
    if (std::find(plan.shadowTechnique.begin(), plan.shadowTechnique.end(), ShadowTechnique::Lightmap) != plan.shadowTechnique.end()) {
      lightmaps = prepareLightmaps(scene, plan, shading, options);
      bool bake = false;
      for (const LightmapJob& j : lightmaps) {
        bake |= !j.loaded;
        stats.lightmapsLoaded += j.loaded;
        stats.lightmapsShared += j.shared;
        for (const auto& m : j.maps->perInstance) stats.lightmapTexels += m ? m->texels.size() : 0;
      }
      stats.addPhase("lightmap.prepare", sw.lap());
      if (bake) {
        const RayTracer* t = tracer.get();
        if (!t) {
          bakeTracer = makeTracer();
          t = bakeTracer.get();
        }
        stats.lightmapRays = bakeLightmaps(lightmaps, scene, shading, *t, options);
        for (const LightmapJob& j : lightmaps) stats.lightmapsBaked += !j.loaded;
        stats.addPhase("lightmap.bake", sw.lap());
      }
      bakeTracer.reset();  // the bake's BVH is not needed by the raster passes
      for (const LightmapJob& j : lightmaps) shading.lightmaps[j.light] = j.maps.get();
      shading.anyLightmap = !lightmaps.empty();
      int own = 0, rejected = 0;
      for (const LightmapJob& j : lightmaps) { own += j.texcoord1Used; rejected += j.texcoord1Rejected; }
      for (PlannedPass& p : stats.passes)
        if (p.name == "shadow.lightmap")
          p.reason += fmt::format(": {} texels; {} light(s) from the cache, {} baked; {} object(s) on their TEXCOORD_1 unwrap{}", stats.lightmapTexels,
                                  stats.lightmapsLoaded, stats.lightmapsBaked, own,
                                  rejected ? fmt::format(", {} TEXCOORD_1 set(s) not an unwrap (overlapping or outside [0, 1]²): automatic charts", rejected) : "");
    }
    stats.addPhase("allocate", sw.lap());

    decideMaterialShading(shading);  // the passes are final: light maps, screen shadows
    // Rasterize and shade tile by tile: a tile's depth and ids are still in cache when shaded.
    std::atomic<uint64_t> rasterized{0}, shaded{0}, batched{0}, nonFinite{0}, shadowRays{0}, reflectionRays{0}, primaryRays{0}, stencilFragments{0};
    std::atomic<int> tilesDone{0};
    const int tiles = bins.grid.count();
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& range) {
      std::unique_ptr<TileTarget> vis;  // 32 KiB, reused for the tiles of this range
      ScreenShadowTile screenTile;
      for (int tile = range.begin(); tile != range.end(); ++tile) {
        ShadeCounts c;
        if (plan.rayTracedPrimary) {
          c = tracePrimaryTile(shading, tileRect(bins.grid, tile), film);
        } else if (bins.tileIsEmpty(tile)) {
          fillBackground(shading, tileRect(bins.grid, tile), film);
        } else {
          if (!vis) vis = std::make_unique<TileTarget>();
          rasterized += rasterizeTile(bins, tile, plan.visibilityState, *vis, plan.alphaMasks.empty() ? nullptr : &plan.draws);
          const uint8_t* lit = nullptr;
          if (!screenShadows.empty()) {
            stencilFragments += resolveScreenShadows(screenShadows, bins, shading.drawInstance, tile, *vis, screenTile);
            lit = screenTile.lit.data();
          }
          c = options.doubleShading ? shadeTileInDouble(shading, bins, *vis, film) : shadeTile(shading, bins, *vis, film, lit);
        }
        shaded += c.shaded;
        batched += c.batched;
        nonFinite += c.nonFinite;
        shadowRays += c.rays.shadowRays;
        reflectionRays += c.rays.reflectionRays;
        primaryRays += c.rays.primaryRays;
        int done = ++tilesDone;
        if (options.progress) options.progress(static_cast<double>(done) / tiles);
      }
    });
    stats.fragmentsRasterized = rasterized;
    stats.stencilFragments = stencilFragments;
    stats.fragmentsShaded = shaded;
    stats.fragmentsBatched = batched;
    stats.nonFinitePixels = nonFinite;
    stats.shadowRays = shadowRays;
    stats.reflectionRays = reflectionRays;
    stats.primaryRays = primaryRays;
    film.nonFiniteRepaired = nonFinite;
    stats.addPhase(plan.rayTracedPrimary ? "trace+shade" : "raster+shade", sw.lap());
    // Handing the frame's set-up storage back to the system is not free (unmapping ~1 GiB at
    // 10 M triangles): timed as its own phase so that the phases add up to the render.
    ownBins = TriangleBins();
    stats.addPhase("release", sw.lap());
  });
  return stats;
}

}  // namespace glint
