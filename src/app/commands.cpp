#include "app/commands.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

#include "technique/lightmap_bake.h"
#include "app/progress.h"
#include "render/renderer.h"
#include "app/stats.h"
#include "compare/diff_gate.h"
#include "compare/image_files.h"
#include "compare/sweep_tasks.h"
#include "core/file_extension.h"
#include "core/checked_math.h"
#include "core/memory.h"
#include "core/output_file.h"
#include "film/exr_writer.h"
#include "scene/scene_from_model.h"
#include "scene/scene_parser.h"
#include "texture/environment.h"
#include "texture/environment_layout.h"
#include "texture/texture_loader.h"

namespace fs = std::filesystem;

namespace glint {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::vector<Override> parseDefines(const std::vector<std::string>& defines) {
  std::vector<Override> out;
  for (const auto& d : defines) out.push_back(parseOverride(d));
  return out;
}

void printWarnings(const Scene& scene, bool quiet) {
  if (quiet) return;
  for (const auto& w : scene.warnings.messages) std::cerr << "warning: " << printable(w) << "\n";
}

uint64_t limitOf(const std::string& maxMemory) {
  const uint64_t m = parseMemorySize(maxMemory);
  return m ? m : defaultMemoryLimit();
}

// What the EXR records of how it was made: version, scene, overrides, time, techniques, crop, and
// the names the id AOVs' values index.
ExrMetadata renderMetadata(const RenderCommand& c, const Scene& scene, const RenderResult& result, double renderSeconds, const PixelWindow& crop) {
  ExrMetadata meta;
  meta.strings.emplace_back("glint:version", GLINT_VERSION);
  meta.strings.emplace_back("glint:scene", c.scene);
  std::string settings;
  for (const auto& d : c.defines) {  // appended piece by piece: GCC 12's false -Wrestrict (bug 105329) on "-D " + d
    if (!settings.empty()) settings += ' ';
    settings += "-D ";
    settings += d;
  }
  meta.strings.emplace_back("glint:overrides", settings);
  meta.floats.emplace_back("glint:renderSeconds", static_cast<float>(renderSeconds));
  meta.strings.emplace_back("glint:techniques", result.stats.techniques);
  if (!crop.whole()) meta.strings.emplace_back("glint:crop", fmt::format("{},{},{},{}", crop.x0, crop.x1, crop.y0, crop.y1));
  // What the id AOVs' values name: id − 1 indexes these JSON arrays of names.
  if (scene.film.instanceIdAov) {
    nlohmann::json names = nlohmann::json::array();
    for (const Instance& i : scene.instances) names.push_back(i.name);
    meta.strings.emplace_back("glint:instances", names.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  if (scene.film.materialIdAov) {
    nlohmann::json names = nlohmann::json::array();
    for (const Material& m : scene.materials) names.push_back(m.name);
    meta.strings.emplace_back("glint:materials", names.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  return meta;
}

// Writes `path` as the phase `phase` of --stats; running out of memory names the file.
template <class Write>
void timedWrite(const char* phase, const std::string& path, std::vector<std::pair<std::string, double>>& phases, Write&& write) {
  const auto t0 = std::chrono::steady_clock::now();
  allocating("writing " + path, write);
  phases.emplace_back(phase, secondsSince(t0));
}

// The output (-o), then the preview (--preview), each timed as its own phase.
void writeRenderOutputs(const RenderCommand& c, const Scene& scene, const RenderResult& result, double renderSeconds, const PixelWindow& crop,
                        std::vector<std::pair<std::string, double>>& phases) {
  const ExrMetadata meta = renderMetadata(c, scene, result, renderSeconds, crop);
  timedWrite("write", c.output, phases, [&] { writeRenderImage(result.film, scene.film, c.output, meta, crop); });
  if (c.preview.empty()) return;
  timedWrite("preview", c.preview, phases, [&] { writePreviewPng(result.film, c.preview, crop, scene.film.view, scene.film.exposure); });
}

}  // namespace

void checkOutputPath(const std::string& path, const std::vector<std::string>& extensions, const std::string& what) {
  fs::path p(path);
  const std::string e = lowerExtension(path);
  if (std::find(extensions.begin(), extensions.end(), e) == extensions.end())
    throw InputError(fmt::format("{} must end in {}: {}", what, fmt::join(extensions, ", "), path));
  fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(fmt::format("the folder for {} does not exist: {}", what, dir.string()));
}

void checkOutputPath(const std::string& path, const std::string& extension, const std::string& what) {
  checkOutputPath(path, std::vector<std::string>{extension}, what);
}

PixelWindow parseCrop(const std::string& text, int width, int height) {
  const std::string expected = fmt::format("--crop expects x0,x1,y0,y1: integer pixels with 0 ≤ x0 < x1 ≤ {} and 0 ≤ y0 < y1 ≤ {} (half-open, "
                                           "the film is {}×{}), found \"{}\"", width, height, width, height, text);
  int v[4];
  size_t at = 0;
  for (int k = 0; k < 4; ++k) {
    size_t used = 0;
    try { v[k] = std::stoi(text.substr(at), &used); } catch (...) { throw InputError(expected); }
    if (used == 0 || !std::isdigit(static_cast<unsigned char>(text[at])) ) throw InputError(expected);
    at += used;
    if (k < 3 && (at >= text.size() || text[at++] != ',')) throw InputError(expected);
  }
  if (at != text.size()) throw InputError(expected);
  const PixelWindow w{v[0], v[1], v[2], v[3]};
  if (w.x0 < 0 || w.x1 > width || w.x0 >= w.x1 || w.y0 < 0 || w.y1 > height || w.y0 >= w.y1) throw InputError(expected);
  return w;
}

uint64_t parseMemorySize(const std::string& text) {
  if (text.empty()) return 0;
  size_t used = 0;
  double v = 0;
  try { v = std::stod(text, &used); } catch (...) { used = 0; }
  std::string unit = text.substr(used);
  double mult = unit.empty() || unit == "B" ? 1 : unit == "k" || unit == "K" ? 1024.0 : unit == "M" ? 1048576.0 : unit == "G" ? 1073741824.0 : -1;
  if (used == 0 || mult < 0 || !(v > 0) || v * mult > 1.8e19)
    throw InputError("--max-memory expects a size such as 8G, 512M or 1000000, found \"" + text + "\"");
  return static_cast<uint64_t>(v * mult);
}

int runRender(const RenderCommand& c) {
  if (c.slurm || c.tiles > 0) return runRenderOnSlurm(c);
  if (c.dryRun || !c.partition.empty()) throw InputError("--dry-run and --partition are for --slurm renders (with --tiles N)");
  checkOutputPath(c.output, renderOutputExtensions(), "the output (-o)");
  if (!c.preview.empty()) checkOutputPath(c.preview, ".png", "the preview (--preview)");
  if (!c.stats.empty()) checkOutputPath(c.stats, ".json", "the statistics file (--stats)");
  // --threads N holds for the whole command (loading, the render and the writers), not only for
  // the render's arena: someone running N renders side by side expects each to keep to its share.
  std::optional<tbb::global_control> threadLimit;
  if (c.threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, size_t(c.threads));
  std::vector<std::pair<std::string, double>> phases;
  auto t0 = std::chrono::steady_clock::now();
  ParseOptions opts{parseDefines(c.defines), c.sandbox};
  opts.maxMemoryBytes = limitOf(c.maxMemory);
  Scene scene = allocating("parsing and loading " + c.scene, [&] { return loadScene(c.scene, opts); });
  refuseOutputsOverInputs({{c.output, "the output (-o)"}, {c.preview, "the preview (--preview)"}, {c.stats, "the statistics file (--stats)"}},
                          scene.inputFiles);
  scene.render.reference = c.reference;
  phases.emplace_back("parse+load", secondsSince(t0));
  printWarnings(scene, c.quiet);

  Progress progress("render", !c.quiet);
  RenderOptions ro;
  ro.threads = c.threads;
  ro.maxMemoryBytes = opts.maxMemoryBytes;
  ro.lightmapCache = c.noLightmapCache ? "" : c.lightmapCache;
  ro.progress = [&](const std::string& phase, double f) { progress.update(phase, f); };
  ro.crop = c.crop.empty() ? PixelWindow{} : parseCrop(c.crop, scene.film.width, scene.film.height);
  // The output alone decides the film's precision (a half EXR: half); a preview reads it as floats.
  if (c.preview.empty()) ro.filmPrecision = filmPrecisionFor(c.output, scene.film);
  auto tr = std::chrono::steady_clock::now();
  RenderResult result = allocating("rendering " + c.scene, [&] { return renderScene(scene, ro); });
  double renderSeconds = secondsSince(tr);

  progress.update("write", 0.0);
  writeRenderOutputs(c, scene, result, renderSeconds, ro.crop, phases);
  progress.update("write", 1.0);
  progress.finish();
  if (!c.stats.empty()) writeTextFile(c.stats, statsToJson(result.stats, phases).dump(2) + "\n");
  if (!c.quiet)
    std::cerr << printable(fmt::format("wrote {} ({}×{}, {} triangles, {:.3f}s)\n", c.output, scene.film.width, scene.film.height,
                                       result.stats.trianglesIn, renderSeconds));
  return kExitOk;
}

int runValidate(const ValidateCommand& c) {
  ParseOptions opts{parseDefines(c.defines), c.sandbox};
  opts.maxMemoryBytes = limitOf(c.maxMemory);
  Scene scene = allocating("parsing and loading " + c.scene, [&] { return loadScene(c.scene, opts); });
  printWarnings(scene, c.quiet);
  if (!c.quiet)
    std::cout << printable(fmt::format("{}: valid ({} instances, {} triangles, {} lights, {} materials)\n", c.scene, scene.instances.size(),
                                       scene.triangleCount(), scene.lights.size(), scene.materials.size()));
  return kExitOk;
}

int runSceneFrom(const SceneFromCommand& c) {
  checkOutputPath(c.output, ".json", "the scene (-o)");
  std::vector<FileIdentity> inputs{InputFile::open(c.model, nullptr, SourceLocation{c.model, 0, 0, ""}).identity()};
  if (!c.environment.empty()) inputs.push_back(InputFile::open(c.environment, nullptr, SourceLocation{c.environment, 0, 0, ""}).identity());
  refuseOutputsOverInputs({{c.output, "the scene (-o)"}}, inputs);
  const fs::path outDir = fs::absolute(fs::path(c.output)).parent_path();
  SceneFromOptions o;
  o.modelPathFromScene = fs::relative(fs::absolute(c.model), outDir).generic_string();
  o.camera = c.frame ? -1 : c.camera;
  o.ground = !c.noGround;
  o.maxMemoryBytes = limitOf(c.maxMemory);
  if (!c.environment.empty()) {
    o.environmentPath = c.environment;
    o.environmentPathFromScene = fs::relative(fs::absolute(c.environment), outDir).generic_string();
  }
  // "$schema": the schema beside this Glint's sources, relative to the scene so that editors resolve it.
  std::error_code ec;
  if (fs::exists(GLINT_SCHEMA_FILE, ec)) o.schemaPathFromScene = fs::relative(GLINT_SCHEMA_FILE, outDir, ec).generic_string();
  SceneFromResult r = allocating("loading " + c.model, [&] { return sceneFromModel(c.model, o); });
  writeTextFile(c.output, r.scene.dump(2) + "\n");
  for (const std::string& line : r.summary) std::cout << printable(line) << "\n";
  std::cout << printable("wrote " + c.output) << "\n";
  return kExitOk;
}

namespace {
std::string formatErrors(const ImageErrors& e) {
  return fmt::format("RMSE {:.6g}  PSNR {:.2f} dB  relMSE {:.6g}  max|Δ| {:.6g}  above-threshold {:.3f} %  FLIP {:.5f}  SSIM {:.5f}", e.rmse, e.psnr,
                     e.relMse, e.maxAbs, e.percentAbove, e.flip, e.ssim);
}
}  // namespace

// The metrics as one JSON object (`glint diff --json`), with the gate's verdicts.
std::string diffJson(const DiffCommand& c, const ImageErrors& e, bool srgb[2], const std::vector<std::string>& failed, const std::vector<std::string>& warned) {
  nlohmann::ordered_json j;
  j["test"] = {{"path", c.test}, {"decoded_from_srgb", srgb[0]}, {"non_finite_pixels", e.nonFiniteTest}};
  j["reference"] = {{"path", c.reference}, {"decoded_from_srgb", srgb[1]}, {"non_finite_pixels", e.nonFiniteReference}};
  j["threshold"] = c.threshold;
  nlohmann::ordered_json m;
  for (const std::string& name : metricNames()) m[name] = metricValue(e, name);
  j["metrics"] = m;
  j["non_finite_mismatch"] = e.nonFiniteMismatch;
  j["failed"] = failed;
  j["warned"] = warned;
  return j.dump(2);
}

int runDiff(const DiffCommand& c) {
  if (!c.heatmap.empty()) checkOutputPath(c.heatmap, ".png", "the heatmap (--heatmap)");
  std::vector<MetricLimit> fails, warns;
  for (const std::string& f : c.fail) fails.push_back(parseMetricLimit(f, "--fail"));
  for (const std::string& w : c.warn) warns.push_back(parseMetricLimit(w, "--warn"));
  const ImageEncoding encoding = c.colorspace == "linear" ? ImageEncoding::Linear : c.colorspace == "srgb" ? ImageEncoding::Srgb : ImageEncoding::Auto;
  std::vector<FileIdentity> inputs;
  for (const std::string& p : {c.test, c.reference}) inputs.push_back(InputFile::open(p, nullptr, SourceLocation{p, 0, 0, ""}).identity());
  refuseOutputsOverInputs({{c.heatmap, "the heatmap (--heatmap)"}}, inputs);
  MemoryBudget budget(limitOf(c.maxMemory));
  bool srgb[2] = {false, false};
  RgbImage ia = allocating("reading " + c.test, [&] { return readRgbImage(c.test, &budget, encoding, &srgb[0], c.channel); });
  RgbImage ib = allocating("reading " + c.reference, [&] { return readRgbImage(c.reference, &budget, encoding, &srgb[1], c.channel); });
  if (ia.width != ib.width || ia.height != ib.height)
    throw InputError(fmt::format("image sizes differ: {} is {}×{}, {} is {}×{}", c.test, ia.width, ia.height, c.reference, ib.width, ib.height));
  ImageErrors e = allocating("comparing the images", [&] { return compareImages(ia, ib, c.threshold); });
  std::vector<std::string> failed, warned;
  for (const MetricLimit& l : fails)
    if (exceeds(e, l)) failed.push_back(describeExceeded(e, l));
  for (const MetricLimit& l : warns)
    if (exceeds(e, l)) warned.push_back(describeExceeded(e, l));
  if (!c.heatmap.empty()) allocating("writing " + c.heatmap, [&] { writeHeatmapPng(flipMap(toneMap(ia), toneMap(ib)), ia.width, ia.height, c.heatmap); });
  if (c.json) {
    std::cout << diffJson(c, e, srgb, failed, warned) << "\n";
    return failed.empty() ? kExitOk : kExitRenderFailure;
  }
  for (int k = 0; k < 2; ++k)
    if (srgb[k]) std::cout << printable(fmt::format("{}: integer pixels, decoded from sRGB to linear (--colorspace linear to read them as they are)\n", k ? c.reference : c.test));
  std::cout << formatErrors(e) << "\n";
  std::cout << fmt::format("mean |Δ| {:.6g}  99th percentile |Δ| {:.6g}  99th percentile FLIP {:.5f}\n", e.meanAbs, e.absP99, e.flipP99);
  if (e.nonFiniteTest || e.nonFiniteReference)
    std::cout << fmt::format("non-finite pixels (NaN or ±Inf): {} in {}, {} in {}; {} pixels differ only in that (counted as maximally wrong by "
                             "PSNR, above-threshold, FLIP and SSIM; left out of RMSE, relMSE and max)\n",
                             e.nonFiniteTest, printable(c.test), e.nonFiniteReference, printable(c.reference), e.nonFiniteMismatch);
  for (const std::string& w : warned) std::cout << "WARNING: " << w << "\n";
  for (const std::string& f : failed) std::cout << "FAILURE: " << f << "\n";
  return failed.empty() ? kExitOk : kExitRenderFailure;
}

int runCompare(CompareCommand c) {
  for (const auto& v : c.varies) c.sweep.vary.push_back(parseVary(v));
  for (const auto& d : c.defines) {
    const Override o = parseOverride(d);
    c.sweep.baseOverrides.emplace_back(o.path, o.value);
  }
  if (!c.variantsFile.empty()) c.sweep.groups = loadSweepFile(c.variantsFile);
  c.sweep.maxMemoryBytes = limitOf(c.maxMemory);
  const int modes = int(c.slurm) + int(c.task >= 0) + int(!c.collect.empty()) + int(!c.resume.empty());
  if (modes > 1) throw InputError("compare: give one of --slurm, --task, --collect and --resume");
  if (c.sweep.scenePath.empty() == (modes == 0 || c.slurm))
    throw InputError(c.sweep.scenePath.empty() ? "compare: give the scene file (or --task, --collect or --resume with the sweep's folder)"
                                               : "compare: --task, --collect and --resume read the scene from the sweep's plan: give no scene file");
  if (!c.slurm && c.resume.empty() && (c.dryRun || !c.partition.empty()))
    throw InputError("compare: --dry-run and --partition are for --slurm and --resume");
  if (!c.slurm && c.maxTasks > 0) throw InputError("compare: --max-tasks is for --slurm");
  if (modes > 0 && !c.slurm && (!c.varies.empty() || !c.defines.empty() || !c.variantsFile.empty()))
    throw InputError("compare: --task, --collect and --resume run the sweep its plan holds: give no --vary, --variants or -D");
  if (modes > 0 && c.collect.empty()) return runCompareOnSlurm(c);
  SweepResult r = allocating("running the sweep of " + c.sweep.scenePath, [&] {
    return c.collect.empty() ? runSweep(c.sweep) : collectSweep(c.collect, c.sweep.quiet);
  });
  if (!c.collect.empty()) c.sweep.outDir = c.collect;
  std::cout << fmt::format("reference: {:.2f} ms\n", r.referenceSeconds * 1e3);
  for (size_t i = 0; i < r.variants.size(); ++i) {
    const auto& v = r.variants[i];
    // A distributed sweep's times were taken on each task's node: the comparable one is normalised.
    const std::string where = v.calibrationSeconds > 0 ? fmt::format(" on {}, {:.2f} ms normalised", v.node, v.normalizedSeconds * 1e3) : "";
    std::cout << printable(fmt::format("[{}]{} {}: {:.2f} ms (95 % {:.2f}–{:.2f}){}{}  {}\n", i, v.pareto ? " *" : v.withinNoise ? " ~" : "", v.label,
                                       v.seconds * 1e3, v.timing.ciLow * 1e3, v.timing.ciHigh * 1e3, where,
                                       v.lightmapsShared ? " (light-map bake shared)" : "", formatErrors(v.errors)));
  }
  if (r.imagesDecoded > 0)
    std::cout << fmt::format("shared: {} image file(s) decoded once, reused by {} load(s)\n", r.imagesDecoded, r.imageLoadsShared);
  if (r.modelsRead > 0) std::cout << fmt::format("shared: {} glTF file(s) read once, reused by {} load(s)\n", r.modelsRead, r.modelLoadsShared);
  for (const SharedBuild& b : r.bvhBuilds)
    std::cout << fmt::format("shared: a BVH built in {:.1f} ms by the untimed first render of {} (in no timed render)\n", b.seconds * 1e3, b.builtBy);
  if (r.lightmapBakesShared > 0) std::cout << fmt::format("shared: {} light-map bake(s) reused by later variants\n", r.lightmapBakesShared);
  std::cout << printable("wrote " + c.sweep.outDir + "/results.csv, results.json, report.html (* = Pareto-optimal, ~ = within timing noise of it)") << "\n";
  return kExitOk;
}

// `glint envmap convert IN OUT --to LAYOUT --size N [--from LAYOUT]`: resample an environment
// map between parameterisations; the input layout is guessed from the aspect ratio unless given,
// and a given one must fit the image's shape.
int runEnvmapConvert(const EnvmapConvertCommand& c) {
  const SourceLocation where{c.input, 0, 0, ""};
  MemoryBudget budget(limitOf(c.maxMemory));
  std::vector<FileIdentity> inputs;
  const LoadContext context{nullptr, &budget, &inputs};
  const EnvLayout dst = layoutFromName(c.to);
  if (dst == EnvLayout::Healpix && (c.size & (c.size - 1)) != 0) throw InputError(fmt::format("--size {}: HEALPix needs N_side a power of two", c.size));
  int outW = 0, outH = 0;
  environmentImageSize(dst, c.size, outW, outH);
  // The converted map (float RGB with its mips) and the half copy the writer converts strip by strip.
  budget.charge(textureBytesWithMips(outW, outH, 3, TexelFormat::Float), fmt::format("the {} {}×{} output", layoutName(dst), outW, outH), where);
  EnvironmentMap src;
  src.image = loadTextureImage(c.input, ColorSpaceRequest::Auto, true, where, context);
  refuseOutputsOverInputs({{c.output, "the output"}}, inputs);
  const int w = src.image->width(), h = src.image->height();
  // --from must agree with the file's envmap attribute and its shape; without it, the attribute or the shape decides.
  const ResolvedLayout layout = resolveEnvironmentLayout(*src.image, c.from, c.input, where);
  src.layout = layout.layout;
  if (layout.sideBySideCube) src.image = verticalCubeFrom(*src.image);
  EnvironmentMap result = allocating("converting " + c.input, [&] { return convertEnvironment(src, dst, c.size); });
  const MipLevel& l = result.image->level(0);
  ImageFileSpec spec;
  spec.width = l.width;
  spec.height = l.height;
  spec.channels = {"R", "G", "B"};
  spec.types.assign(3, SampleType::Half);
  // OpenEXR's envmap attribute for the layouts it knows, and Glint's own for every layout: a later
  // load reads the layout from the file.
  if (dst == EnvLayout::LatLong) spec.envmap = "latlong";
  if (dst == EnvLayout::Cube) spec.envmap = "cube";
  spec.meta.strings = {{"glint:envmap", layoutName(dst)}};
  const float* px = reinterpret_cast<const float*>(l.bytes.data());
  writeExrFile(c.output, spec, [&](int y, float* row) {
    for (int i = 0; i < l.width * 3; ++i) {
      const float v = px[size_t(y) * size_t(l.width) * 3 + size_t(i)];
      row[i] = std::isfinite(v) ? std::clamp(v, -65504.0f, 65504.0f) : 0.0f;  // half's finite range
    }
  });
  std::cout << printable(fmt::format("wrote {} ({} {}×{} from {} {}×{})\n", c.output, layoutName(dst), l.width, l.height, layoutName(src.layout), w, h));
  return kExitOk;
}

}  // namespace glint
