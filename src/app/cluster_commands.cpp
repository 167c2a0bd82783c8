// The commands that run on a Slurm cluster or join its results: `glint render --slurm --tiles N`,
// `glint merge`, and `glint compare --slurm | --task | --collect | --resume`.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "cluster/slurm_job.h"
#include "cluster/slurm_render.h"
#include "compare/sweep_tasks.h"
#include "core/diagnostics.h"
#include "core/output_file.h"
#include "film/exr_merge.h"
#include "scene/scene_parser.h"

namespace fs = std::filesystem;

namespace glint {

namespace {

// What every strip's glint render is given of this command's options.
std::vector<std::string> tileRenderArgs(const RenderCommand& c) {
  std::vector<std::string> args;
  for (const std::string& d : c.defines) args.insert(args.end(), {"-D", d});
  if (c.threads > 0) args.insert(args.end(), {"--threads", std::to_string(c.threads)});
  if (c.reference) args.push_back("--reference");
  if (c.sandbox) args.push_back("--sandbox");
  if (!c.maxMemory.empty()) args.insert(args.end(), {"--max-memory", c.maxMemory});
  if (c.noLightmapCache) args.push_back("--no-lightmap-cache");
  else if (!c.lightmapCache.empty()) args.insert(args.end(), {"--lightmap-cache", fs::absolute(c.lightmapCache).string()});
  return args;
}

void printSubmitted(const SubmittedJobs& jobs, const std::string& arrayWhat, const std::string& afterWhat) {
  if (jobs.arrayJob.empty()) return;  // a dry run printed its sbatch lines instead
  std::cout << printable(fmt::format("submitted {} as Slurm job {} and {} as job {} (after every task succeeded)\n", arrayWhat, jobs.arrayJob, afterWhat,
                                     jobs.afterJob));
}

}  // namespace

int runRenderOnSlurm(const RenderCommand& c) {
  if (!c.slurm) throw InputError("--tiles renders the frame as Slurm array tasks: add --slurm (or render windows with --crop and join them with glint merge)");
  if (c.tiles < 1) throw InputError("--slurm renders the frame in strips: give --tiles N (e.g. --tiles 8)");
  if (!c.crop.empty() || !c.preview.empty() || !c.stats.empty())
    throw InputError("--slurm renders whole frames: --crop, --preview and --stats are for single-process renders (a strip's own render takes them)");
  checkOutputPath(c.output, ".exr", "the merged frame of a --slurm render (-o)");
  // The scene is loaded here once, so that a bad scene is refused before anything is submitted.
  ParseOptions opts;
  for (const std::string& d : c.defines) opts.overrides.push_back(parseOverride(d));
  opts.sandbox = c.sandbox;
  opts.maxMemoryBytes = parseMemorySize(c.maxMemory);
  const Scene scene = loadScene(c.scene, opts);
  refuseOutputsOverInputs({{c.output, "the output (-o)"}}, scene.inputFiles);
  SlurmSettings settings;
  settings.partition = c.partition;
  settings.threads = c.threads;
  settings.dryRun = c.dryRun;
  const TileRender job{c.scene, c.output, tileRenderArgs(c), c.tiles};
  const SubmittedJobs jobs = submitTileRender(job, scene.film.width, scene.film.height, settings, std::cout);
  printSubmitted(jobs, fmt::format("{} strips of {}", c.tiles, c.scene), "their merge into " + c.output);
  if (!c.quiet) std::cerr << printable(fmt::format("strips, scripts and logs: {}\n", tileFolder(c.output)));
  return kExitOk;
}

int runMerge(const MergeCommand& c) {
  checkOutputPath(c.output, ".exr", "the merged frame (-o)");
  const MergeSummary m = allocating("merging into " + c.output, [&] { return mergeExrTiles(c.tiles, c.output); });
  if (!c.quiet) std::cout << printable(fmt::format("wrote {} ({}×{}, {} channels, from {} tiles)\n", c.output, m.width, m.height, m.channels, m.tiles));
  return kExitOk;
}

namespace {

// Writes the sweep's job scripts and submits `tasks` and a collect job after them.
SubmittedJobs submitSweepTasks(const std::string& dir, const std::vector<int>& tasks, const SlurmSettings& settings, bool quiet) {
  const std::string glint = glintExecutable(), abs = fs::absolute(dir).string();
  const fs::path slurm = fs::path(abs) / "slurm";
  BatchScript run{(slurm / "tasks.sbatch").string(), "glint-compare", (slurm / "logs").string(),
                  shellCommand({glint, "compare", "-o", abs, "--quiet"}) + " --task \"$SLURM_ARRAY_TASK_ID\"", true};
  writeBatchScript(run, settings);
  BatchScript collect{(slurm / "collect.sbatch").string(), "glint-collect", (slurm / "logs").string(),
                      shellCommand({glint, "compare", "--collect", abs}) + (quiet ? " --quiet" : ""), false};
  writeBatchScript(collect, settings);
  return submitArrayThen(run.path, arraySpec(tasks), collect.path, settings, std::cout);
}

SlurmSettings slurmSettings(const CompareCommand& c, int threads) {
  SlurmSettings s;
  s.partition = c.partition;
  s.threads = threads;
  s.dryRun = c.dryRun;
  return s;
}

}  // namespace

int runCompareOnSlurm(const CompareCommand& c) {
  if (c.task >= 0) {
    runSweepTask(c.sweep.outDir, c.task, c.sweep.quiet);
    return kExitOk;
  }
  if (!c.resume.empty()) {
    const SweepPlan plan = readSweepPlan(c.resume);
    const std::vector<int> missing = missingTasks(plan, c.resume);
    if (missing.empty()) {
      std::cout << printable(fmt::format("{}: every task has its results; collect them with glint compare --collect {}\n", c.resume, c.resume));
      return kExitOk;
    }
    for (int t : missing) std::cout << printable("resubmitting " + describeTask(plan, t)) << "\n";
    printSubmitted(submitSweepTasks(c.resume, missing, slurmSettings(c, plan.threads), c.sweep.quiet), fmt::format("{} task(s)", missing.size()),
                   "the collect");
    return kExitOk;
  }
  // The plan keeps --max-memory as given: 0 lets each node apply 90 % of its own memory.
  SweepOptions sweep = c.sweep;
  sweep.maxMemoryBytes = parseMemorySize(c.maxMemory);
  const SweepPlan plan = allocating("planning the sweep of " + c.sweep.scenePath, [&] { return planSweep(sweep, c.maxTasks); });
  std::cout << printable(fmt::format("planned {} variants of {} as {} tasks (task 0: the reference) in {}\n", plan.variants.size(), c.sweep.scenePath,
                                     plan.tasks.size(), c.sweep.outDir));
  std::vector<int> all(plan.tasks.size());
  for (size_t t = 0; t < all.size(); ++t) all[t] = int(t);
  printSubmitted(submitSweepTasks(c.sweep.outDir, all, slurmSettings(c, plan.threads), c.sweep.quiet), fmt::format("{} tasks", all.size()),
                 "the collect");
  return kExitOk;
}

}  // namespace glint
