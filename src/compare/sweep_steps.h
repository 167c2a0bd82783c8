// The steps of a sweep (compare/sweep.h), shared by the local `glint compare` (runSweep) and the
// distributed one (compare/sweep_tasks.h): the variants' overrides and labels, one render, the
// measurement of one image against the reference, and the results files. Every step is the same
// code on both paths, so that a collected sweep's metrics are a local run's bit for bit.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "compare/sweep.h"
#include "film/film.h"
#include "render/tracer_cache.h"
#include "shading/mip_pyramids.h"
#include "scene/gltf_cache.h"
#include "technique/lightmap_bake.h"
#include "texture/image_cache.h"

namespace glint {

using Combination = std::vector<std::pair<std::string, std::string>>;

struct Variant {
  Combination overrides;
  std::string label;
};

// The groups a sweep runs: --vary first, then --variants; with neither, the scene's compare block.
// Throws InputError when there is nothing to compare.
std::vector<SweepGroup> sweepGroups(const SweepOptions& opt, const Scene& base);
// Every group's variants in order, each with its overrides (the base overrides, the group's "set",
// then its varied keys) and its label.
std::vector<Variant> sweepVariants(const std::string& scenePath, const std::vector<SweepGroup>& groups, const Combination& base);
// The reference's overrides: compare -D, then the scene's compare.reference block.
Combination referenceOverrides(const SweepOptions& opt, const Scene& base);

Scene loadVariant(const std::string& path, const Combination& overrides, bool reference, ImageCache& images, GltfCache& models, uint64_t maxMemory);
// Turns on what --channel measures in a scene to be rendered, or says which channels there are.
void requestChannel(Scene& s, const std::string& channel, const std::string& scenePath);
// What is measured of a film: its RGB, or one channel (SweepOptions::channel) as grey.
RgbImage imageOf(const Film& f, const std::string& channel);

// One render with the sweep's options: its total and per-phase seconds. Light-map bakes are read
// from `earlierBakes` and kept into `ownBakes`.
struct TimedRender {
  double seconds = 0;
  std::vector<std::pair<std::string, double>> phases;
  int lightmapsShared = 0;
  double bvhBuildSeconds = 0;  // > 0: this render built a BVH that later renders share
};
TimedRender renderOnce(const Scene& scene, int threads, uint64_t maxMemory, TracerCache& tracers, Film& film,
                       const LightmapMemory* earlierBakes = nullptr, LightmapMemory* ownBakes = nullptr);

// One thing timed in the rounds: a scene and the bakes its renders may read.
struct TimedItem {
  const Scene* scene = nullptr;
  const LightmapMemory* bakes = nullptr;
};
// `repeat` rounds, each rendering every item once in an order shuffled per round from `seed`
// (compare/timing.h): every item's renders, in measured order.
std::vector<std::vector<TimedRender>> timeRounds(const std::vector<TimedItem>& items, int repeat, uint64_t seed, int threads, uint64_t maxMemory,
                                                 TracerCache& tracers, bool quiet);
// The median of each phase over a variant's timed renders, in the order phases first appear.
std::vector<std::pair<std::string, double>> medianPhases(const std::vector<TimedRender>& runs);
// The total seconds of each render.
std::vector<double> secondsOf(const std::vector<TimedRender>& runs);

// A variant's image against the reference's: its errors, its FLIP heatmap (written to outDir) and
// the heatmap's worst region.
void measureVariant(VariantResult& v, const RgbImage& image, const RgbImage& reference, double threshold, const std::string& outDir);
// The variant's and the reference's files inside the output folder: variant-NN.exr/.png/-flip.png.
void nameVariantFiles(VariantResult& v, size_t index);
// Writes a variant's or the reference's EXR (float, every channel) and preview PNG.
void writeSweepImages(const Film& film, const Scene& scene, const std::string& exrPath, const std::string& pngPath, const std::string& label);
// The reference's own noise where it has area lights (a second, independently jittered reference).
void measureReferenceNoise(const SweepOptions& opt, const Scene& referenceScene, const RgbImage& ref, TracerCache& tracers, SweepResult& res);

// Nothing the sweep writes may be one of the files the scene was read from.
void refuseSweepOutputsOverInputs(const std::string& outDir, size_t variants, const std::vector<FileIdentity>& inputs);
// results.csv, results.json and report.html in the output folder.
void writeSweepResults(const SweepOptions& opt, const SweepResult& res);

}  // namespace glint
