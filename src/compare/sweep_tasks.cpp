#include "compare/sweep_tasks.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <thread>

#include "compare/image_files.h"
#include "core/input_file.h"
#include "core/json_nesting.h"
#include "core/output_file.h"
#include "scene/scene_parser.h"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace glint {

namespace {

constexpr int kCalibrationsPerRound = 3;
constexpr uint64_t kMaxTaskFileBytes = 64ull << 20;  // a plan or task file of 10⁴ variants is a few MB

std::string planPath(const std::string& dir) { return (fs::path(dir) / "sweep-plan.json").string(); }
std::string taskPath(const std::string& dir, int task) { return (fs::path(dir) / "tasks" / fmt::format("task-{:03}.json", task)).string(); }

ordered_json pairsJson(const Combination& c) {
  ordered_json a = ordered_json::array();
  for (const auto& [k, v] : c) a.push_back({k, v});
  return a;
}
Combination pairsFrom(const nlohmann::json& a) {
  Combination c;
  for (const auto& p : a) c.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
  return c;
}

// A JSON file this module wrote, read through core/input_file (a regular file, bounded).
nlohmann::json readJsonFile(const std::string& path) {
  const SourceLocation where{path, 0, 0, ""};
  const std::vector<unsigned char> bytes = InputFile::open(path, nullptr, where).readAll(kMaxTaskFileBytes, where);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (findExcessiveNesting(text) != std::string_view::npos) throw std::runtime_error(fmt::format("nested deeper than {} levels", kMaxJsonDepth));
  return nlohmann::json::parse(text);
}

std::string hostName() {
  char name[256] = {};
  return gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string("unknown");
}

// The cores this process may run on (a Slurm task's allocation where the node binds tasks).
int usableCores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

void writePlan(const SweepPlan& p, const std::string& dir) {
  ordered_json j;
  j["glint_sweep_plan"] = 1;
  j["id"] = p.id;
  j["glint_version"] = GLINT_VERSION;
  j["scene"] = p.scenePath;
  j["scene_absolute"] = p.sceneAbsolute;
  j["base_overrides"] = pairsJson(p.baseOverrides);
  j["reference_overrides"] = pairsJson(p.referenceOverrides);
  j["repeat"] = p.repeat;
  j["threads"] = p.threads;
  j["threshold"] = p.threshold;
  j["channel"] = p.channel;
  j["max_memory_bytes"] = p.maxMemoryBytes;
  j["variants"] = ordered_json::array();
  for (const Variant& v : p.variants) j["variants"].push_back({{"label", v.label}, {"overrides", pairsJson(v.overrides)}});
  j["tasks"] = p.tasks;
  writeTextFile(planPath(dir), j.dump(2) + "\n");
}

}  // namespace

SweepPlan planSweep(const SweepOptions& opt, int maxTasks) {
  ParseOptions baseOptions;
  baseOptions.maxMemoryBytes = opt.maxMemoryBytes;
  const Scene base = loadScene(opt.scenePath, baseOptions);
  SweepPlan p;
  p.scenePath = opt.scenePath;
  p.sceneAbsolute = fs::absolute(opt.scenePath).lexically_normal().string();
  p.baseOverrides = opt.baseOverrides;
  p.referenceOverrides = referenceOverrides(opt, base);
  p.variants = sweepVariants(opt.scenePath, sweepGroups(opt, base), opt.baseOverrides);
  p.repeat = opt.repeat > 0 ? opt.repeat : base.compare.repeat;
  p.threshold = opt.threshold >= 0 ? opt.threshold : base.compare.threshold;
  p.channel = opt.channel;
  p.threads = opt.threads;
  p.maxMemoryBytes = opt.maxMemoryBytes;
  refuseSweepOutputsOverInputs(opt.outDir, p.variants.size(), base.inputFiles);
  // Every variant is loaded here, as a local run would, so that a bad one is refused before
  // anything is submitted (not found by a task an hour later).
  ImageCache images;
  GltfCache models;
  for (const Variant& v : p.variants) {
    Scene s = loadVariant(opt.scenePath, v.overrides, false, images, models, opt.maxMemoryBytes);
    requestChannel(s, opt.channel, opt.scenePath);
  }
  Scene r = loadVariant(opt.scenePath, p.referenceOverrides, true, images, models, opt.maxMemoryBytes);
  requestChannel(r, opt.channel, opt.scenePath);
  const size_t n = p.variants.size(), groups = maxTasks > 0 ? std::min(n, size_t(maxTasks)) : n;
  p.tasks.assign(groups + 1, {});
  for (size_t i = 0; i < n; ++i) p.tasks[1 + i * groups / n].push_back(int(i));  // contiguous: neighbours share bakes
  p.id = fmt::format("{:016x}", (uint64_t(std::random_device{}()) << 32) ^ std::random_device{}());
  std::error_code ec;
  fs::create_directories(fs::path(opt.outDir) / "tasks", ec);
  if (ec) throw RenderError(fmt::format("cannot create {}: {}", (fs::path(opt.outDir) / "tasks").string(), ec.message()));
  writePlan(p, opt.outDir);
  return p;
}

SweepPlan readSweepPlan(const std::string& dir) {
  const std::string path = planPath(dir);
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(fmt::format("{} holds no sweep plan (sweep-plan.json): give the -o folder of a glint compare --slurm", dir));
  try {
    const nlohmann::json j = readJsonFile(path);
    if (j.value("glint_sweep_plan", 0) != 1) throw std::runtime_error("no \"glint_sweep_plan\": 1");
    SweepPlan p;
    p.id = j.at("id").get<std::string>();
    p.scenePath = j.at("scene").get<std::string>();
    p.sceneAbsolute = j.at("scene_absolute").get<std::string>();
    p.baseOverrides = pairsFrom(j.at("base_overrides"));
    p.referenceOverrides = pairsFrom(j.at("reference_overrides"));
    p.repeat = std::clamp(j.at("repeat").get<int>(), 1, 100);
    p.threads = std::clamp(j.at("threads").get<int>(), 0, 1024);
    p.threshold = j.at("threshold").get<double>();
    p.channel = j.at("channel").get<std::string>();
    p.maxMemoryBytes = j.at("max_memory_bytes").get<uint64_t>();
    for (const auto& v : j.at("variants")) p.variants.push_back({pairsFrom(v.at("overrides")), v.at("label").get<std::string>()});
    p.tasks = j.at("tasks").get<std::vector<std::vector<int>>>();
    for (size_t t = 0; t < p.tasks.size(); ++t)
      for (int i : p.tasks[t])
        if (t == 0 || i < 0 || size_t(i) >= p.variants.size()) throw std::runtime_error(fmt::format("task {} names variant {}, which the plan lacks", t, i));
    if (p.tasks.empty()) throw std::runtime_error("no tasks");
    return p;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: not a sweep plan that glint compare --slurm wrote: {}", path, printable(e.what())));
  }
}

std::string describeTask(const SweepPlan& plan, int task) {
  if (task == 0) return "task 0 (the reference)";
  const std::vector<int>& v = plan.tasks[size_t(task)];
  std::string labels;
  for (int i : v) labels += (labels.empty() ? "" : "; ") + plan.variants[size_t(i)].label;
  return v.size() == 1 ? fmt::format("task {} (variant {}: {})", task, v[0], labels)
                       : fmt::format("task {} (variants {}–{}: {})", task, v.front(), v.back(), labels);
}

}  // namespace glint

namespace glint {

namespace {

ordered_json runsJson(const std::vector<TimedRender>& runs) {
  ordered_json phases = ordered_json::array();
  for (const auto& [name, s] : medianPhases(runs)) phases.push_back({name, s});
  return {{"each", secondsOf(runs)}, {"phases", phases}};
}

// Task 0: the reference's image (and its own noise, with area lights), written as a local run does.
void renderReferenceTask(const SweepPlan& plan, const std::string& dir, const Scene& reference, int threads, TracerCache& tracers, bool quiet,
                         ordered_json& out) {
  Film film;
  const TimedRender first = renderOnce(reference, threads, plan.maxMemoryBytes, tracers, film);
  writeSweepImages(film, reference, (fs::path(dir) / "reference.exr").string(), (fs::path(dir) / "reference.png").string(), "reference");
  out["first_render"] = {{"bvh_seconds", first.bvhBuildSeconds}};
  SweepOptions o;
  o.threads = threads;
  o.maxMemoryBytes = plan.maxMemoryBytes;
  o.channel = plan.channel;
  o.quiet = quiet;
  SweepResult r;
  r.threshold = plan.threshold;
  measureReferenceNoise(o, reference, imageOf(film, plan.channel), tracers, r);
  if (r.referenceNoiseMeasured) {
    const ImageErrors& e = r.referenceNoise;
    out["reference_noise"] = {{"area_samples", r.referenceAreaSamples}, {"rmse", e.rmse}, {"psnr", e.psnr}, {"relmse", e.relMse},
                              {"max_abs", e.maxAbs}, {"percent_above", e.percentAbove}, {"flip", e.flip}, {"ssim", e.ssim},
                              {"mean_abs", e.meanAbs}, {"abs_p99", e.absP99}, {"flip_p99", e.flipP99}};
  }
}

}  // namespace

void runSweepTask(const std::string& dir, int task, bool quiet) {
  const SweepPlan plan = readSweepPlan(dir);
  if (task < 0 || size_t(task) >= plan.tasks.size())
    throw InputError(fmt::format("--task {}: the sweep planned in {} has tasks 0 to {}", task, dir, plan.tasks.size() - 1));
  ImageCache images;
  GltfCache models;
  const std::string& path = plan.sceneAbsolute;
  // The calibration frame: the scene as written (with compare -D), which every task renders alike.
  const Scene calibration = loadVariant(path, plan.baseOverrides, false, images, models, plan.maxMemoryBytes);
  std::vector<Scene> scenes;
  if (task == 0) scenes.push_back(loadVariant(path, plan.referenceOverrides, true, images, models, plan.maxMemoryBytes));
  for (int i : plan.tasks[size_t(task)]) scenes.push_back(loadVariant(path, plan.variants[size_t(i)].overrides, false, images, models, plan.maxMemoryBytes));
  for (Scene& s : scenes) requestChannel(s, plan.channel, plan.scenePath);
  buildMipPyramids(calibration);
  for (const Scene& s : scenes) buildMipPyramids(s);
  const int threads = plan.threads > 0 ? plan.threads : usableCores();
  TracerCache tracers;
  ordered_json out;
  out["plan"] = plan.id;
  out["task"] = task;
  out["node"] = hostName();
  out["cpu"] = machineInfo().cpu;
  out["hardware_threads"] = machineInfo().hardwareThreads;
  out["threads"] = threads;
  out["slurm_job"] = [] { const char* j = std::getenv("SLURM_JOB_ID"); return std::string(j ? j : ""); }();
  if (!quiet) std::fprintf(stderr, "compare: %s on %s, %d threads\n", describeTask(plan, task).c_str(), out["node"].get<std::string>().c_str(), threads);
  Film film;
  (void)renderOnce(calibration, threads, plan.maxMemoryBytes, tracers, film);  // its warm-up, untimed
  std::vector<LightmapMemory> readable(scenes.size());
  if (task == 0) renderReferenceTask(plan, dir, scenes[0], threads, tracers, quiet, out);
  LightmapMemory bakes;
  out["variants"] = ordered_json::array();
  const size_t first = task == 0 ? 1 : 0;  // task 0's scenes[0] is the reference, the rest are variants
  for (size_t k = first, j = 0; k < scenes.size(); ++k, ++j) {
    const int index = plan.tasks[size_t(task)][j];
    readable[k] = bakes;
    LightmapMemory own;
    const TimedRender first = renderOnce(scenes[k], threads, plan.maxMemoryBytes, tracers, film, &readable[k], &own);
    bakes.merge(std::move(own));
    VariantResult v;
    nameVariantFiles(v, size_t(index));
    writeSweepImages(film, scenes[k], (fs::path(dir) / v.exr).string(), (fs::path(dir) / v.preview).string(), plan.variants[size_t(index)].label);
    out["variants"].push_back({{"index", index}, {"lightmaps_shared", first.lightmapsShared}, {"bvh_seconds", first.bvhBuildSeconds}});
  }
  std::vector<TimedItem> items;
  for (size_t k = 0; k < scenes.size(); ++k) items.push_back({&scenes[k], &readable[k]});
  // The calibration frame is cheap and its median scales every time of the task: it is rendered
  // kCalibrationsPerRound times in each round, at shuffled places among the variants.
  for (int c = 0; c < kCalibrationsPerRound; ++c) items.push_back({&calibration, nullptr});
  const auto runs = timeRounds(items, plan.repeat, kSweepOrderSeed + uint64_t(task), threads, plan.maxMemoryBytes, tracers, quiet);
  if (task == 0) out["reference"] = runsJson(runs[0]);
  for (size_t k = first; k < scenes.size(); ++k) out["variants"][k - first]["timing"] = runsJson(runs[k]);
  std::vector<TimedRender> calibrations;
  for (size_t k = scenes.size(); k < runs.size(); ++k) calibrations.insert(calibrations.end(), runs[k].begin(), runs[k].end());
  out["calibration"] = runsJson(calibrations);
  writeTextFile(taskPath(dir, task), out.dump(2) + "\n");
}

std::vector<int> missingTasks(const SweepPlan& plan, const std::string& dir) {
  std::vector<int> missing;
  for (int t = 0; t < int(plan.tasks.size()); ++t) {
    bool ok = false;
    try {
      const nlohmann::json j = readJsonFile(taskPath(dir, t));
      ok = j.at("plan").get<std::string>() == plan.id && j.at("task").get<int>() == t && j.contains("calibration");
      std::error_code ec;
      if (t == 0) ok = ok && j.contains("reference") && fs::is_regular_file(fs::path(dir) / "reference.exr", ec);
      for (int i : plan.tasks[size_t(t)]) ok = ok && fs::is_regular_file(fs::path(dir) / fmt::format("variant-{:02}.exr", i), ec);
    } catch (const std::exception&) {
      ok = false;  // missing, unreadable or from another plan: run it again
    }
    if (!ok) missing.push_back(t);
  }
  return missing;
}

}  // namespace glint

namespace glint {

namespace {

std::vector<std::pair<std::string, double>> phasesFrom(const nlohmann::json& a) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& p : a) out.emplace_back(p.at(0).get<std::string>(), p.at(1).get<double>());
  return out;
}

ImageErrors noiseFrom(const nlohmann::json& n) {
  ImageErrors e;
  e.rmse = n.at("rmse"); e.psnr = n.at("psnr"); e.relMse = n.at("relmse"); e.maxAbs = n.at("max_abs"); e.percentAbove = n.at("percent_above");
  e.flip = n.at("flip"); e.ssim = n.at("ssim"); e.meanAbs = n.at("mean_abs"); e.absP99 = n.at("abs_p99"); e.flipP99 = n.at("flip_p99");
  return e;
}

// The reference task's fields of the result: machine, reference timing and noise.
void collectReference(const SweepPlan& plan, const nlohmann::json& t0, SweepResult& res) {
  res.machine.cpu = t0.at("cpu").get<std::string>();
  res.machine.hardwareThreads = t0.at("hardware_threads").get<unsigned>();  // the node's, not the threads the task used
  res.threads = t0.at("threads").get<int>();
  // The seeds of a local run's intervals: variant i's orderSeed + i, the reference's orderSeed + n.
  res.referenceTiming = summarizeTimes(t0.at("reference").at("each").get<std::vector<double>>(), res.orderSeed + plan.variants.size());
  res.referenceSeconds = res.referenceTiming.median;
  res.referenceExr = "reference.exr";
  res.referencePreview = "reference.png";
  if (t0.at("first_render").at("bvh_seconds").get<double>() > 0) res.bvhBuilds.push_back({"reference", t0["first_render"]["bvh_seconds"].get<double>()});
  if (t0.contains("reference_noise")) {
    res.referenceNoiseMeasured = true;
    res.referenceAreaSamples = t0["reference_noise"].at("area_samples").get<int>();
    res.referenceNoise = noiseFrom(t0["reference_noise"]);
  }
}

}  // namespace

namespace {

SweepResult collectTasks(const std::string& dir, bool quiet) {
  const SweepPlan plan = readSweepPlan(dir);
  const std::vector<int> missing = missingTasks(plan, dir);
  if (!missing.empty()) {
    std::string list;
    for (int t : missing) list += "\n  " + describeTask(plan, t);
    throw InputError(fmt::format("{}: {} of the sweep's {} tasks have no results:{}\nrun `glint compare --resume {}` to submit only those again "
                                 "(or run one here with `glint compare --task K -o {}`)",
                                 dir, missing.size(), plan.tasks.size(), list, dir, dir));
  }
  std::vector<nlohmann::json> tasks;
  for (int t = 0; t < int(plan.tasks.size()); ++t) {
    tasks.push_back(readJsonFile(taskPath(dir, t)));
    std::vector<int> ran;
    for (const nlohmann::json& v : tasks.back().at("variants")) ran.push_back(v.at("index").get<int>());
    if (ran != plan.tasks[size_t(t)])
      throw InputError(fmt::format("{}: ran other variants than the plan gives {}", taskPath(dir, t), describeTask(plan, t)));
  }
  SweepResult res;
  res.orderSeed = kSweepOrderSeed;
  res.repeat = plan.repeat;
  res.threshold = plan.threshold;
  res.channel = plan.channel;
  collectReference(plan, tasks[0], res);
  std::vector<double> calibration;
  for (const nlohmann::json& t : tasks) {
    calibration.push_back(summarizeTimes(t.at("calibration").at("each").get<std::vector<double>>(), 0).median);
    res.nodes.push_back({t.at("task").get<int>(), t.at("node").get<std::string>(), t.at("cpu").get<std::string>(), t.at("threads").get<int>(),
                         calibration.back()});
  }
  const RgbImage ref = readRgbImage((fs::path(dir) / res.referenceExr).string(), nullptr, ImageEncoding::Linear, nullptr, plan.channel);
  res.variants.resize(plan.variants.size());
  for (size_t t = 1; t < tasks.size(); ++t)
    for (const nlohmann::json& tv : tasks[t].at("variants")) {
      const size_t i = tv.at("index").get<size_t>();
      VariantResult& v = res.variants.at(i);
      v.label = plan.variants[i].label;
      v.overrides = plan.variants[i].overrides;
      if (!quiet) std::fprintf(stderr, "compare: measuring [%zu/%zu] %s\n", i + 1, plan.variants.size(), v.label.c_str());
      v.timing = summarizeTimes(tv.at("timing").at("each").get<std::vector<double>>(), res.orderSeed + i);
      v.seconds = v.timing.median;
      v.phases = phasesFrom(tv.at("timing").at("phases"));
      v.lightmapsShared = tv.at("lightmaps_shared").get<int>();
      res.lightmapBakesShared += size_t(v.lightmapsShared);
      if (tv.at("bvh_seconds").get<double>() > 0) res.bvhBuilds.push_back({v.label, tv["bvh_seconds"].get<double>()});
      v.node = tasks[t].at("node").get<std::string>();
      v.calibrationSeconds = calibration[t];
      // The time on the reference task's node: this task's time × (its calibration there ÷ here).
      // Guarded: a calibration of 0 s (a clock that did not advance) leaves the raw time.
      v.normalizedSeconds = calibration[t] > 0 ? v.seconds * calibration[0] / calibration[t] : v.seconds;
      nameVariantFiles(v, i);
      const RgbImage img = readRgbImage((fs::path(dir) / v.exr).string(), nullptr, ImageEncoding::Linear, nullptr, plan.channel);
      measureVariant(v, img, ref, res.threshold, dir);
    }
  markPareto(res.variants);
  SweepOptions opt;
  opt.scenePath = plan.scenePath;
  opt.outDir = dir;
  writeSweepResults(opt, res);
  return res;
}

}  // namespace

SweepResult collectSweep(const std::string& dir, bool quiet) {
  try {
    return collectTasks(dir, quiet);
  } catch (const nlohmann::json::exception& e) {  // a task file edited by hand, or forged in a shared folder
    throw InputError(fmt::format("{}: a task's results (tasks/task-K.json) are not what glint compare --task writes: {}", dir, printable(e.what())));
  }
}

}  // namespace glint
