// A compare sweep split into tasks that can run anywhere, each on its own node (cluster/
// slurm_sweep submits them as a Slurm job array):
//  - planSweep validates every variant exactly as a local run does, then writes DIR/sweep-plan.json:
//    the scene, every variant's overrides and label, the options, and which task runs what —
//    task 0 the reference, each other task a contiguous group of variants;
//  - runSweepTask renders its part once for the images (DIR/reference.exr, DIR/variant-NN.exr and
//    their previews, as a local run names them), then times it in interleaved rounds beside a
//    calibration frame (the scene as written, rasterized on the same node), and writes
//    DIR/tasks/task-K.json: node, CPU, threads, every timed repeat;
//  - collectSweep measures every variant's EXR against the reference's with the local run's own
//    code (compare/sweep_steps.h) — the EXRs are float, so the metrics are the local run's bit for
//    bit — and writes the same results.csv, results.json and report.html, with each variant's node,
//    its task's calibration and its time normalised to the reference task's node.
// A task's results name the plan they belong to (a random id written with it), so results of an
// earlier plan in the same folder are never collected.
#pragma once
#include <string>
#include <vector>

#include "compare/sweep.h"
#include "compare/sweep_steps.h"

namespace glint {

struct SweepPlan {
  std::string id;                // random, per plan: task results carry it
  std::string scenePath;         // as given (the report shows it)
  std::string sceneAbsolute;     // what the tasks load, from any folder
  Combination baseOverrides, referenceOverrides;
  std::vector<Variant> variants;
  std::vector<std::vector<int>> tasks;  // [0]: the reference (no variants); then variant indices
  int repeat = 3, threads = 0;
  double threshold = 0.05;
  std::string channel;
  uint64_t maxMemoryBytes = 0;
};

// Loads and validates the sweep as runSweep does (every variant parsed, outputs not over inputs),
// splits its variants into at most `maxTasks` tasks (0: one per variant) and writes the plan.
SweepPlan planSweep(const SweepOptions& opt, int maxTasks);
SweepPlan readSweepPlan(const std::string& dir);

// Runs task `task` of the plan in `dir` on this machine. Throws InputError for a task the plan
// does not have.
void runSweepTask(const std::string& dir, int task, bool quiet);

// The tasks whose results are missing (or belong to another plan), in order.
std::vector<int> missingTasks(const SweepPlan& plan, const std::string& dir);
// "task 2 (variants 3–4: shadow=pcf, shadow=pcss)": what a missing task would have run.
std::string describeTask(const SweepPlan& plan, int task);

// Measures and writes the results of a complete sweep. Throws InputError listing the missing tasks
// (and how to resume them) when any is missing.
SweepResult collectSweep(const std::string& dir, bool quiet);

}  // namespace glint
