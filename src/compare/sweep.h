// `glint compare`: render the reference and every variant of a sweep (the cartesian product of
// --vary lists, each value a -D override) once for their images, then time each N times,
// interleaved round-robin in shuffled order (compare/timing.h), and measure each against the
// reference. Results go to DIR: results.csv, results.json, EXRs,
// heatmaps and report.html.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "compare/image_metrics.h"
#include "compare/timing.h"
#include "compare/worst_region.h"
#include "scene/scene.h"

namespace glint {

struct SweepOptions {
  std::string scenePath;
  std::vector<std::pair<std::string, std::vector<std::string>>> vary;  // --vary: one unnamed group, first
  std::vector<SweepGroup> groups;                                     // --variants FILE; with vary empty too: the scene's "compare" block
  std::vector<std::pair<std::string, std::string>> baseOverrides;     // compare -D: under every variant and the reference
  int repeat = 0;                                                     // 0: the scene's (default 3)
  double threshold = -1.0;                                            // < 0: the scene's (default 0.05)
  std::string outDir = "compare-out";
  int threads = 0;
  bool quiet = false;
  uint64_t maxMemoryBytes = 0;  // --max-memory for every variant's load and render; 0: 90 % of RAM
  // --channel: measure this film channel instead of RGB — V.<light> (the visibility AOV: shadow
  // techniques on visibility alone), A or Z — turned on in every render. Empty: RGB.
  std::string channel;
};


// The rounds' shuffles: a fixed seed ("glint"), so that a sweep's order is reproducible.
constexpr uint64_t kSweepOrderSeed = 0x676c696e74ull;

struct VariantResult {
  std::string label;                                    // "lights.key.shadow=none, render.max_depth=2"
  std::vector<std::pair<std::string, std::string>> overrides;
  double seconds = 0;                                   // median total render time (timing.median)
  TimingSummary timing;                                 // every timed repeat, quartiles, the median's 95 % interval
  std::vector<std::pair<std::string, double>> phases;   // median per phase
  ImageErrors errors;
  ErrorRegion worst;                                    // the FLIP map's worst window (report crops)
  std::string exr, heatmap, preview;                    // file names inside the output folder
  bool pareto = false;
  // Off the front, but a variant that dominates it has an overlapping interval of the median:
  // it may not really be slower.
  bool withinNoise = false;
  int lightmapsShared = 0;                              // lights whose bake came from an earlier variant (its time holds no bake)
  // A distributed sweep (compare/sweep_tasks.h) times each task on its own node, beside a
  // calibration frame. `normalizedSeconds` is `seconds` × (the reference task's calibration ÷ this
  // task's): the time on the reference's node, comparable across nodes. A local run has one machine
  // and nothing to correct: no node, no calibration (0), normalizedSeconds = seconds.
  std::string node;
  double calibrationSeconds = 0;
  double normalizedSeconds = 0;
  // The times the Pareto front compares: normalizedSeconds where measured, else seconds.
  double comparableSeconds() const { return normalizedSeconds > 0 ? normalizedSeconds : seconds; }
};

// Where a distributed sweep's task ran: its node, CPU, threads and the calibration frame's median.
struct TaskNode {
  int task = 0;
  std::string node, cpu;
  int threads = 0;
  double calibrationSeconds = 0;
};

// A BVH built by one untimed first render (the reference's, or a variant's whose geometry or eye
// differs) and read by every later render of that geometry: its build time is in no timed render.
struct SharedBuild {
  std::string builtBy;  // "reference" or the variant's label
  double seconds = 0;
};

struct SweepResult {
  std::string channel;          // SweepOptions::channel (empty: RGB)
  double referenceSeconds = 0;  // the reference's median
  TimingSummary referenceTiming;
  MachineInfo machine;
  int threads = 0;              // worker threads every render used
  uint64_t orderSeed = 0;       // the rounds' shuffles
  std::string referenceExr, referencePreview;
  std::vector<VariantResult> variants;
  double threshold = 0.05;
  int repeat = 3;
  // What the variants shared instead of redoing: image files decoded once for the whole sweep,
  // and the loads that reused them.
  size_t imagesDecoded = 0, imageLoadsShared = 0;
  // Likewise glTF files read (their meshes, materials and images) and the loads that reused them.
  size_t modelsRead = 0, modelLoadsShared = 0;
  // Light-map bakes reused by a later variant with the same bake inputs (e.g. a material sweep).
  size_t lightmapBakesShared = 0;
  std::vector<SharedBuild> bvhBuilds;  // who paid for each BVH the sweep shared
  // Scenes with area lights: the reference's own noise, measured as the error of a second
  // reference whose stratified jitter is independent (every area light's seed + 1). Its RMSE is
  // √2 times either reference's own.
  bool referenceNoiseMeasured = false;
  ImageErrors referenceNoise;
  int referenceAreaSamples = 0;  // the largest area light's samples per side
  std::vector<TaskNode> nodes;   // a distributed sweep's tasks (empty: a local run)
};

SweepResult runSweep(const SweepOptions& options);

// Splits "KEY=V1,V2,…" (commas inside [] or {} do not split).
std::pair<std::string, std::vector<std::string>> parseVary(const std::string& arg);

// Marks the variants on the lower-left front of (median seconds, mean FLIP): no other variant is
// both faster and more accurate; and, off the front, those within noise of a variant that
// dominates them (their intervals of the median overlap).
void markPareto(std::vector<VariantResult>& variants);

}  // namespace glint
