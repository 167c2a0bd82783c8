#include "compare/sweep.h"
#include "compare/sweep_steps.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "technique/lightmap_bake.h"
#include "render/renderer.h"
#include "render/tracer_cache.h"
#include "compare/image_files.h"
#include "compare/report_html.h"
#include "compare/timing.h"
#include "core/checked_math.h"
#include "core/output_file.h"
#include "film/exr_writer.h"
#include "scene/scene_parser.h"
#include "scene/gltf_cache.h"
#include "texture/image_cache.h"

namespace fs = std::filesystem;

namespace glint {

std::pair<std::string, std::vector<std::string>> parseVary(const std::string& arg) {
  auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--vary expects KEY=V1,V2,…, found \"" + arg + "\"");
  std::vector<std::string> values;
  std::string cur;
  int nesting = 0;
  for (char c : arg.substr(eq + 1)) {
    if (c == '[' || c == '{') ++nesting;
    if (c == ']' || c == '}') --nesting;
    if (c == ',' && nesting == 0) { values.push_back(cur); cur.clear(); }
    else cur += c;
  }
  values.push_back(cur);
  for (const auto& v : values)
    if (v.empty()) throw InputError("--vary " + arg + ": empty value");
  return {arg.substr(0, eq), values};
}

void markPareto(std::vector<VariantResult>& variants) {
  // A normalised time's interval is the raw one scaled alike (the calibration's own spread is not
  // in it: docs/SCALE_OUT.md).
  auto scale = [](const VariantResult& v) { return v.seconds > 0 ? v.comparableSeconds() / v.seconds : 1.0; };
  for (auto& v : variants) {
    v.pareto = true;
    bool everyDominatorOverlaps = true;
    const double vs = v.comparableSeconds();
    for (const auto& o : variants) {
      const double os = o.comparableSeconds();
      if (&o != &v && os <= vs && o.errors.flip <= v.errors.flip && (os < vs || o.errors.flip < v.errors.flip)) {
        v.pareto = false;
        // v could be faster than o (their medians' intervals overlap), and then o would not
        // dominate it. v is within noise of the front when that holds for every o.
        everyDominatorOverlaps = everyDominatorOverlaps && o.timing.ciHigh * scale(o) >= v.timing.ciLow * scale(v);
      }
    }
    v.withinNoise = !v.pareto && everyDominatorOverlaps;
  }
}

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

Scene loadVariant(const std::string& path, const Combination& overrides, bool reference, ImageCache& images, GltfCache& models, uint64_t maxMemory) {
  ParseOptions opts;
  opts.maxMemoryBytes = maxMemory;
  opts.images = &images;
  opts.models = &models;
  for (const auto& [k, v] : overrides) opts.overrides.push_back(parseOverride(k + "=" + v));
  Scene s = loadScene(path, opts);
  s.render.reference = reference;
  return s;
}

TimedRender renderOnce(const Scene& scene, int threads, uint64_t maxMemory, TracerCache& tracers, Film& film, const LightmapMemory* earlierBakes,
                       LightmapMemory* ownBakes) {
  RenderOptions o;
  o.threads = threads;
  o.maxMemoryBytes = maxMemory;
  o.tracers = &tracers;
  o.lightmapsFrom = earlierBakes;
  o.lightmapsInto = ownBakes;
  TimedRender t;
  const auto t0 = std::chrono::steady_clock::now();
  const RenderStats st = renderInto(scene, o, film);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.phases = st.phaseSeconds;
  t.lightmapsShared = st.lightmapsShared;
  t.bvhBuildSeconds = st.bvhSeconds;
  return t;
}

std::vector<std::pair<std::string, double>> medianPhases(const std::vector<TimedRender>& runs) {
  std::map<std::string, std::vector<double>> perPhase;
  std::vector<std::string> order;
  for (const TimedRender& r : runs)
    for (const auto& [name, sec] : r.phases) {
      if (!perPhase.count(name)) order.push_back(name);
      perPhase[name].push_back(sec);
    }
  std::vector<std::pair<std::string, double>> out;
  for (const auto& name : order) out.emplace_back(name, median(perPhase[name]));
  return out;
}

RgbImage imageOf(const Film& f, const std::string& channel) {
  RgbImage img;
  img.width = f.width;
  img.height = f.height;
  img.rgb.resize(f.color.size() * 3);
  if (channel.empty()) {
    for (size_t i = 0; i < f.color.size(); ++i)
      for (int c = 0; c < 3; ++c) img.rgb[3 * i + c] = f.color[i][c];
    return img;
  }
  const FrameVector<float>* plane = channel == "A" ? &f.alpha : channel == "Z" ? &f.depth : nullptr;
  for (size_t l = 0; l < f.visibility.size(); ++l)
    if ("V." + f.visibilityNames[l] == channel) plane = &f.visibility[l];
  if (!plane || plane->size() != f.color.size()) throw RenderError("the render has no channel " + channel);  // requestChannel turned it on
  for (size_t i = 0; i < f.color.size(); ++i) img.rgb[3 * i] = img.rgb[3 * i + 1] = img.rgb[3 * i + 2] = (*plane)[i];
  return img;
}

void requestChannel(Scene& s, const std::string& channel, const std::string& scenePath) {
  if (channel.empty()) return;
  if (channel == "A") { s.film.alpha = true; return; }
  if (channel == "Z") { s.film.depthAov = true; return; }
  std::string choices = "A, Z";
  const std::vector<std::string> names = visibilityChannelNames(s.lights);  // what the film will call them
  for (size_t l = 0; l < s.lights.size(); ++l) {
    if (s.lights[l].type == LightType::Ambient) continue;
    if (channel == "V." + names[l]) { s.film.visibilityAov = true; return; }
    choices += ", V." + names[l];
  }
  throw InputError(fmt::format("{}: --channel {}: expected one of {}", scenePath, printable(channel), choices));
}

namespace {

// The cartesian product of the varied keys' values; its size is counted first (checked: 10⁴ × 10⁴
// values would be 10⁸ variants, gigabytes of labels).
std::vector<Combination> variantProduct(const std::string& scenePath, const std::vector<std::pair<std::string, std::vector<std::string>>>& vary) {
  uint64_t variants = 1;
  for (const auto& [key, values] : vary) variants = saturatingMul(variants, values.size());
  if (variants > kMaxSweepVariants)
    throw InputError(fmt::format("{}: the sweep is {} variants ({}); Glint runs at most {} in one compare: split it", scenePath,
                                 variants == UINT64_MAX ? std::string("more than 2^64") : std::to_string(variants),
                                 [&] { std::string d; for (const auto& [k, v] : vary) d += (d.empty() ? "" : " × ") + std::to_string(v.size()) + " " + k; return d; }(),
                                 kMaxSweepVariants));
  std::vector<std::vector<std::pair<std::string, std::string>>> combos = {{}};
  for (const auto& [key, values] : vary) {
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& c : combos)
      for (const auto& v : values) {
        auto e = c;
        e.emplace_back(key, v);
        next.push_back(e);
      }
    combos = next;
  }
  return combos;
}

// A JSON value as a label: an object's entries as "key=value" (its "technique" first, bare),
// without quotes or braces; any other value as written. `object` says which it was.
std::string readableValue(const std::string& text, bool& object) {
  const nlohmann::json v = nlohmann::json::parse(text, nullptr, false);
  object = v.is_object();
  if (!object) return text;
  std::string out;
  if (v.contains("technique") && v["technique"].is_string()) out = v["technique"].get<std::string>();
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (it.key() == "technique") continue;
    out += (out.empty() ? "" : " ") + it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
  }
  return out;
}

// "resolution=512, pcf=3", "shadow: pcss resolution=1024": each varied key by its last segment.
std::string readableLabel(const Combination& varied) {
  std::string label;
  for (const auto& [key, value] : varied) {
    const std::string leaf = key.substr(key.find_last_of('.') == std::string::npos ? 0 : key.find_last_of('.') + 1);
    bool object = false;
    const std::string shown = readableValue(value, object);
    label += (label.empty() ? "" : ", ") + leaf + (object ? ": " : "=") + shown;
  }
  return label;
}

}  // namespace

std::vector<Variant> sweepVariants(const std::string& scenePath, const std::vector<SweepGroup>& groups, const Combination& base) {
  std::vector<Variant> out;
  for (const SweepGroup& g : groups) {
    for (const Combination& varied : variantProduct(scenePath, g.vary)) {
      Variant v;
      v.overrides = base;
      v.overrides.insert(v.overrides.end(), g.set.begin(), g.set.end());
      v.overrides.insert(v.overrides.end(), varied.begin(), varied.end());
      const std::string keys = readableLabel(varied);
      v.label = g.name.empty() ? keys : keys.empty() ? g.name : g.name + ": " + keys;
      if (v.label.empty()) v.label = readableLabel(g.set);
      out.push_back(std::move(v));
    }
    if (out.size() > kMaxSweepVariants)
      throw InputError(fmt::format("{}: the sweep is more than {} variants; Glint runs at most {} in one compare: split it", scenePath, kMaxSweepVariants,
                                   kMaxSweepVariants));
  }
  return out;
}

// `-o .` beside a scene called results.json.
void refuseSweepOutputsOverInputs(const std::string& outDir, size_t variants, const std::vector<FileIdentity>& inputs) {
  std::vector<PlannedOutput> outputs;
  for (const char* name : {"results.csv", "results.json", "report.html", "reference.exr", "reference.png"})
    outputs.push_back({(fs::path(outDir) / name).string(), "the sweep's output"});
  for (size_t i = 0; i < variants; ++i)
    for (const char* suffix : {".exr", ".png", "-flip.png"})
      outputs.push_back({(fs::path(outDir) / fmt::format("variant-{:02}{}", i, suffix)).string(), "the sweep's output"});
  refuseOutputsOverInputs(outputs, inputs);
}

namespace {
// RFC 4180: a quoted field doubles its quotes (labels hold JSON values such as {"technique": …}).
std::string csvField(const std::string& f) {
  std::string q = "\"";
  for (char ch : f) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

}  // namespace

void writeSweepResults(const SweepOptions& opt, const SweepResult& res) {
  std::string csv =
      "variant,seconds,rmse,psnr_db,relmse,max_abs,percent_above,flip,ssim,pareto,seconds_min,seconds_q1,seconds_q3,seconds_ci_low,seconds_ci_high,"
      "within_noise,seconds_each,node,calibration_seconds,seconds_normalized\n";
  nlohmann::ordered_json j;
  j["scene"] = opt.scenePath;
  j["machine"] = {{"cpu", res.machine.cpu}, {"hardware_threads", res.machine.hardwareThreads}, {"threads_used", res.threads},
                  {"glint_version", GLINT_VERSION}, {"build_type", GLINT_BUILD_TYPE}};
  j["timing"] = {{"method", "one untimed render of the reference and of each variant first (their images); then `repeat` rounds, each timing every "
                            "render once, in an order shuffled per round from order_seed; per render the median, quartiles and a bootstrap 95 % "
                            "interval of the median (2000 resamples)"},
                 {"order_seed", res.orderSeed}};
  j["reference"] = {{"exr", res.referenceExr}, {"seconds", res.referenceSeconds}, {"timing", timingJson(res.referenceTiming)}};
  if (res.referenceNoiseMeasured) {
    const auto& e = res.referenceNoise;
    j["reference"]["area_samples"] = res.referenceAreaSamples;
    j["reference"]["independent_reference_error"] = {{"rmse", e.rmse}, {"psnr_db", e.psnr}, {"relmse", e.relMse}, {"max_abs", e.maxAbs},
                                                     {"percent_above", e.percentAbove}, {"flip", e.flip}, {"ssim", e.ssim}};
  }
  j["repeat"] = res.repeat;
  j["threshold"] = res.threshold;
  j["channel"] = res.channel.empty() ? "RGB" : res.channel;
  j["relmse_epsilon"] = kRelMseEpsilon;
  j["shared"] = {{"images_decoded", res.imagesDecoded}, {"image_loads_shared", res.imageLoadsShared}, {"gltf_files_read", res.modelsRead},
               {"gltf_loads_shared", res.modelLoadsShared}, {"lightmap_bakes_shared", res.lightmapBakesShared},
               {"bvh_builds", nlohmann::ordered_json::array()}};
  for (const SharedBuild& b : res.bvhBuilds) j["shared"]["bvh_builds"].push_back({{"built_by", b.builtBy}, {"seconds", b.seconds}});
  if (!res.nodes.empty()) {
    j["nodes"] = nlohmann::ordered_json::array();
    for (const TaskNode& n : res.nodes)
      j["nodes"].push_back({{"task", n.task}, {"node", n.node}, {"cpu", n.cpu}, {"threads", n.threads}, {"calibration_seconds", n.calibrationSeconds}});
  }
  j["variants"] = nlohmann::ordered_json::array();
  for (const auto& v : res.variants) {
    const auto& e = v.errors;
    std::string each;
    for (double t : v.timing.samples) each += fmt::format("{}{:.6f}", each.empty() ? "" : ";", t);
    const TimingSummary& t = v.timing;
    csv += fmt::format("{},{:.6f},{:.6g},{:.3f},{:.6g},{:.6g},{:.4f},{:.6f},{:.6f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{},{},{},{:.6f}\n", csvField(v.label),
                       v.seconds, e.rmse, e.psnr, e.relMse, e.maxAbs, e.percentAbove, e.flip, e.ssim, v.pareto ? 1 : 0, t.min, t.q1, t.q3, t.ciLow, t.ciHigh,
                       v.withinNoise ? 1 : 0, each, csvField(v.node), v.calibrationSeconds > 0 ? fmt::format("{:.6f}", v.calibrationSeconds) : "",
                       v.comparableSeconds());
    nlohmann::ordered_json phases = nlohmann::ordered_json::object();
    for (const auto& [n, s] : v.phases) phases[n] = s;
    nlohmann::ordered_json ov = nlohmann::ordered_json::object();
    for (const auto& [k, val] : v.overrides) ov[k] = val;
    j["variants"].push_back({{"label", v.label}, {"overrides", ov}, {"seconds", v.seconds}, {"timing", timingJson(v.timing)},
                             {"within_noise", v.withinNoise}, {"phases", phases},
                             {"rmse", e.rmse}, {"psnr_db", e.psnr}, {"relmse", e.relMse}, {"max_abs", e.maxAbs},
                             {"percent_above", e.percentAbove}, {"flip", e.flip}, {"ssim", e.ssim}, {"pareto", v.pareto},
                             {"exr", v.exr}, {"heatmap", v.heatmap}, {"lightmaps_shared", v.lightmapsShared},
                             {"node", v.node}, {"calibration_seconds", v.calibrationSeconds > 0 ? nlohmann::ordered_json(v.calibrationSeconds) : nullptr},
                             {"seconds_normalized", v.comparableSeconds()},
                             {"worst_region", {{"x", v.worst.x}, {"y", v.worst.y}, {"size", v.worst.size}, {"mean_flip", v.worst.meanError}}}});
  }
  auto writeText = [&](const std::string& name, const std::string& text) { writeTextFile((fs::path(opt.outDir) / name).string(), text); };
  writeText("results.csv", csv);
  writeText("results.json", j.dump(2) + "\n");
  writeText("report.html", reportHtml(opt.scenePath, res, opt.outDir));
}

// A second reference with independent jitter, and its error against the first (the reference's
// own convergence, docs/SOFT_SHADOWS.md). Not timed.
void measureReferenceNoise(const SweepOptions& opt, const Scene& referenceScene, const RgbImage& ref, TracerCache& tracers, SweepResult& res) {
  auto soft = [](const Light& l) { return l.area.present() && l.shadow != ShadowTechnique::None; };
  if (std::none_of(referenceScene.lights.begin(), referenceScene.lights.end(), soft)) return;  // no copy of the scene for nothing
  Scene second = referenceScene;
  for (Light& l : second.lights)
    if (soft(l)) {
      ++l.area.seed;
      res.referenceNoiseMeasured = true;
      res.referenceAreaSamples = std::max(res.referenceAreaSamples, l.area.samples);
    }
  Film film;
  (void)renderOnce(second, opt.threads, opt.maxMemoryBytes, tracers, film);
  res.referenceNoise = compareImages(imageOf(film, opt.channel), ref, res.threshold);
  if (!opt.quiet)
    std::fprintf(stderr, "compare: two independent references at %d² rays per point differ by FLIP %.5f, RMSE %.3g\n", res.referenceAreaSamples,
                 res.referenceNoise.flip, res.referenceNoise.rmse);
}

void nameVariantFiles(VariantResult& v, size_t index) {
  v.exr = fmt::format("variant-{:02}.exr", index);
  v.preview = fmt::format("variant-{:02}.png", index);
  v.heatmap = fmt::format("variant-{:02}-flip.png", index);
}

void writeSweepImages(const Film& film, const Scene& scene, const std::string& exrPath, const std::string& pngPath, const std::string& label) {
  ExrMetadata meta;
  meta.strings.emplace_back(label == "reference" ? "glint:techniques" : "glint:overrides", label);
  writeExr(film, PixelType::Float, exrPath, meta);
  writePreviewPng(film, pngPath, {}, scene.film.view, scene.film.exposure);
}

void measureVariant(VariantResult& v, const RgbImage& image, const RgbImage& reference, double threshold, const std::string& outDir) {
  v.errors = compareImages(image, reference, threshold);
  const std::vector<float> flip = flipMap(toneMap(image), toneMap(reference));
  v.worst = worstRegion(flip, image.width, image.height, worstRegionSize(image.width, image.height));
  writeHeatmapPng(flip, image.width, image.height, (fs::path(outDir) / v.heatmap).string());
}

std::vector<std::vector<TimedRender>> timeRounds(const std::vector<TimedItem>& items, int repeat, uint64_t seed, int threads, uint64_t maxMemory,
                                                 TracerCache& tracers, bool quiet) {
  std::vector<std::vector<TimedRender>> runs(items.size());
  Film film;
  for (int r = 0; r < repeat; ++r) {
    if (!quiet) std::fprintf(stderr, "compare: timing, round %d of %d\n", r + 1, repeat);
    for (size_t k : roundOrder(items.size(), r, seed))
      runs[k].push_back(renderOnce(*items[k].scene, threads, maxMemory, tracers, film, items[k].bakes, nullptr));
  }
  return runs;
}

std::vector<double> secondsOf(const std::vector<TimedRender>& runs) {
  std::vector<double> t;
  for (const TimedRender& x : runs) t.push_back(x.seconds);
  return t;
}

std::vector<SweepGroup> sweepGroups(const SweepOptions& opt, const Scene& base) {
  std::vector<SweepGroup> groups = opt.groups;
  if (!opt.vary.empty()) groups.insert(groups.begin(), SweepGroup{"", {}, opt.vary});
  if (groups.empty()) groups = base.compare.groups;
  if (groups.empty())
    throw InputError(opt.scenePath + ": nothing to compare: give --vary KEY=V1,V2,…, --variants FILE or a \"compare\" block in the scene");
  return groups;
}

Combination referenceOverrides(const SweepOptions& opt, const Scene& base) {
  Combination o = opt.baseOverrides;
  o.insert(o.end(), base.compare.referenceOverrides.begin(), base.compare.referenceOverrides.end());
  return o;
}

namespace {

// The reference's image: its first render (which builds the shared BVH), written out.
RgbImage renderReference(const SweepOptions& opt, const Scene& referenceScene, TracerCache& tracers, SweepResult& res) {
  Film refFilm;
  const TimedRender first = renderOnce(referenceScene, opt.threads, opt.maxMemoryBytes, tracers, refFilm);
  if (first.bvhBuildSeconds > 0) res.bvhBuilds.push_back({"reference", first.bvhBuildSeconds});
  res.referenceExr = "reference.exr";
  res.referencePreview = "reference.png";
  writeSweepImages(refFilm, referenceScene, (fs::path(opt.outDir) / res.referenceExr).string(), (fs::path(opt.outDir) / res.referencePreview).string(),
                   "reference");
  return imageOf(refFilm, opt.channel);
}

// Each variant's first render, in sweep order: its image, errors and files, and which bakes it
// shares. Light-map bakes are shared by later variants whose bake inputs are the same (a material
// or fog sweep over light-mapped lights): returns, per variant, the bakes of the variants before
// it, which its timed renders read too (so that they bake exactly when this render did).
std::vector<LightmapMemory> renderVariants(const SweepOptions& opt, const std::vector<Variant>& combos, const std::vector<Scene>& scenes,
                                           const RgbImage& ref, TracerCache& tracers, SweepResult& res) {
  std::vector<LightmapMemory> readable(combos.size());
  LightmapMemory bakes;
  for (size_t i = 0; i < combos.size(); ++i) {
    VariantResult v;
    v.overrides = combos[i].overrides;
    v.label = combos[i].label;
    if (!opt.quiet) std::fprintf(stderr, "compare: [%zu/%zu] %s\n", i + 1, combos.size(), v.label.c_str());
    readable[i] = bakes;  // shares the texels: cheap
    LightmapMemory ownBakes;
    Film film;
    const TimedRender first = renderOnce(scenes[i], opt.threads, opt.maxMemoryBytes, tracers, film, &readable[i], &ownBakes);
    v.lightmapsShared = first.lightmapsShared;
    if (first.bvhBuildSeconds > 0) res.bvhBuilds.push_back({v.label, first.bvhBuildSeconds});
    bakes.merge(std::move(ownBakes));
    res.lightmapBakesShared += size_t(v.lightmapsShared);
    nameVariantFiles(v, i);
    writeSweepImages(film, scenes[i], (fs::path(opt.outDir) / v.exr).string(), (fs::path(opt.outDir) / v.preview).string(), v.label);
    measureVariant(v, imageOf(film, opt.channel), ref, res.threshold, opt.outDir);
    res.variants.push_back(v);
  }
  return readable;
}

// The timed renders, after every variant and the reference have rendered once (their warm-ups,
// not timed): the reference is the last item of the rounds (docs/COMPARE.md).
void timeSweep(const SweepOptions& opt, const std::vector<Scene>& scenes, const Scene& referenceScene, const std::vector<LightmapMemory>& readable,
               TracerCache& tracers, SweepResult& res) {
  const size_t n = scenes.size();
  std::vector<TimedItem> items;
  for (size_t k = 0; k < n; ++k) items.push_back({&scenes[k], &readable[k]});
  items.push_back({&referenceScene, nullptr});
  const auto runs = timeRounds(items, res.repeat, res.orderSeed, opt.threads, opt.maxMemoryBytes, tracers, opt.quiet);
  for (size_t i = 0; i < n; ++i) {
    VariantResult& v = res.variants[i];
    v.timing = summarizeTimes(secondsOf(runs[i]), res.orderSeed + i);
    v.seconds = v.timing.median;
    v.phases = medianPhases(runs[i]);
  }
  res.referenceTiming = summarizeTimes(secondsOf(runs[n]), res.orderSeed + n);
  res.referenceSeconds = res.referenceTiming.median;
}

}  // namespace

SweepResult runSweep(const SweepOptions& opt) {
  ParseOptions baseOptions;
  baseOptions.maxMemoryBytes = opt.maxMemoryBytes;
  Scene base = loadScene(opt.scenePath, baseOptions);
  const std::vector<SweepGroup> groups = sweepGroups(opt, base);
  SweepResult res;
  res.machine = machineInfo();
  res.threads = opt.threads > 0 ? opt.threads : int(res.machine.hardwareThreads);
  res.orderSeed = kSweepOrderSeed;
  res.repeat = opt.repeat > 0 ? opt.repeat : base.compare.repeat;
  res.threshold = opt.threshold >= 0 ? opt.threshold : base.compare.threshold;
  fs::create_directories(opt.outDir);

  // Every variant is parsed (and so validated) before anything renders.
  const std::vector<Variant> combos = sweepVariants(opt.scenePath, groups, opt.baseOverrides);
  refuseSweepOutputsOverInputs(opt.outDir, combos.size(), base.inputFiles);
  // Image and glTF files are read once for the whole sweep: every variant reads the same texels
  // and meshes.
  ImageCache images;
  GltfCache models;
  std::vector<Scene> scenes;
  for (const auto& c : combos) scenes.push_back(loadVariant(opt.scenePath, c.overrides, false, images, models, opt.maxMemoryBytes));
  Scene referenceScene = loadVariant(opt.scenePath, referenceOverrides(opt, base), true, images, models, opt.maxMemoryBytes);
  requestChannel(referenceScene, opt.channel, opt.scenePath);
  for (Scene& s : scenes) requestChannel(s, opt.channel, opt.scenePath);
  res.channel = opt.channel;
  // Their mip pyramids are shared too, and would be built lazily by the first render that filters
  // with them. They are built here, before anything is timed, so that no variant's time holds a
  // build another variant then reuses (the shared BVH is likewise built by the reference).
  buildMipPyramids(referenceScene);
  for (const Scene& s : scenes) buildMipPyramids(s);
  res.imagesDecoded = images.decoded();
  res.imageLoadsShared = images.reused();
  res.modelsRead = models.read();
  res.modelLoadsShared = models.reused();

  // One BVH per geometry and eye for the whole sweep: built by the reference's first render,
  // shared by every variant that traces the same scene (their times then hold no BVH build).
  TracerCache tracers;
  const RgbImage ref = renderReference(opt, referenceScene, tracers, res);
  measureReferenceNoise(opt, referenceScene, ref, tracers, res);
  const std::vector<LightmapMemory> readable = renderVariants(opt, combos, scenes, ref, tracers, res);
  timeSweep(opt, scenes, referenceScene, readable, tracers, res);
  markPareto(res.variants);

  writeSweepResults(opt, res);
  return res;
}

}  // namespace glint
