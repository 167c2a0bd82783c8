// glint: command-line entry point. Subcommands: render, validate, scene-from.
// Exit codes: 0 success, 1 render failure, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <OpenImageIO/imageio.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "app/progress.h"
#include "app/renderer.h"
#include "texture/environment.h"
#include "texture/texture_loader.h"
#include "app/stats.h"
#include "compare/image_files.h"
#include "app/lightmap_pass.h"
#include "compare/sweep.h"
#include "core/interrupt.h"
#include "film/exr_writer.h"
#include "scene/scene_from_model.h"
#include "scene/scene_parser.h"

namespace fs = std::filesystem;
using namespace glint;

namespace {

constexpr int kExitOk = 0, kExitRenderFailure = 1, kExitBadInput = 2;

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::vector<Override> parseDefines(const std::vector<std::string>& defines) {
  std::vector<Override> out;
  for (const auto& d : defines) out.push_back(parseOverride(d));
  return out;
}

void checkOutputPath(const std::string& path, const std::string& ext, const std::string& what) {
  fs::path p(path);
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  if (e != ext) throw InputError(fmt::format("{} must end in {}: {}", what, ext, path));
  fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(fmt::format("the folder for {} does not exist: {}", what, dir.string()));
}

void printWarnings(const Scene& scene, bool quiet) {
  if (quiet) return;
  for (const auto& w : scene.warnings.messages) std::cerr << "warning: " << w << "\n";
}

// "8G", "512M", "300k" or plain bytes.
uint64_t parseSize(const std::string& text) {
  size_t used = 0;
  double v = 0;
  try { v = std::stod(text, &used); } catch (...) { used = 0; }
  std::string unit = text.substr(used);
  double mult = unit.empty() || unit == "B" ? 1 : unit == "k" || unit == "K" ? 1024.0 : unit == "M" ? 1048576.0 : unit == "G" ? 1073741824.0 : -1;
  if (used == 0 || mult < 0 || !(v > 0) || v * mult > 1.8e19)
    throw InputError("--max-memory expects a size such as 8G, 512M or 1000000, found \"" + text + "\"");
  return static_cast<uint64_t>(v * mult);
}

struct RenderFlags {
  int threads = 0;
  std::string statsPath, previewPath, maxMemory, lightmapCache = defaultLightmapCache();
  bool quiet = false, reference = false, sandbox = false, noLightmapCache = false;
};

int cmdRender(const std::string& scenePath, const std::string& output, const std::vector<std::string>& defines, const RenderFlags& f) {
  const int threads = f.threads;
  const std::string& statsPath = f.statsPath;
  const std::string& previewPath = f.previewPath;
  const bool quiet = f.quiet, reference = f.reference;
  checkOutputPath(output, ".exr", "the output (-o)");
  if (!previewPath.empty()) checkOutputPath(previewPath, ".png", "the preview (--preview)");
  if (!statsPath.empty()) checkOutputPath(statsPath, ".json", "the statistics file (--stats)");
  std::vector<std::pair<std::string, double>> phases;
  auto t0 = std::chrono::steady_clock::now();
  ParseOptions opts{parseDefines(defines), f.sandbox};
  const uint64_t maxMemory = f.maxMemory.empty() ? 0 : parseSize(f.maxMemory);
  Scene scene = loadScene(scenePath, opts);
  scene.render.reference = reference;
  phases.emplace_back("parse+load", secondsSince(t0));
  printWarnings(scene, quiet);

  Progress progress("render", !quiet);
  RenderOptions ro;
  ro.threads = threads;
  ro.maxMemoryBytes = maxMemory;
  ro.lightmapCache = f.noLightmapCache ? "" : f.lightmapCache;
  ro.progress = [&](double f) { progress.update(f); };
  auto tr = std::chrono::steady_clock::now();
  RenderResult result = renderScene(scene, ro);
  double renderSeconds = secondsSince(tr);
  progress.finish();

  auto tw = std::chrono::steady_clock::now();
  ExrMetadata meta;
  meta.strings.emplace_back("glint:version", GLINT_VERSION);
  meta.strings.emplace_back("glint:scene", scenePath);
  std::string settings;
  for (const auto& d : defines) settings += (settings.empty() ? "" : " ") + ("-D " + d);
  meta.strings.emplace_back("glint:overrides", settings);
  meta.floats.emplace_back("glint:renderSeconds", static_cast<float>(renderSeconds));
  meta.strings.emplace_back("glint:techniques", result.stats.techniques);
  writeExr(result.film, scene.film.pixelType, output, meta);
  if (!previewPath.empty()) writePreviewPng(result.film, previewPath);
  phases.emplace_back("write", secondsSince(tw));
  if (!statsPath.empty()) {
    std::string text = statsToJson(result.stats, phases).dump(2) + "\n";
    writeAtomically(statsPath, [&](const std::string& tmp) {
      std::ofstream o(tmp);
      o << text;
      if (!o) throw RenderError("cannot write " + tmp);
    });
  }
  if (!quiet)
    std::cerr << fmt::format("wrote {} ({}×{}, {} triangles, {:.3f}s)\n", output, scene.film.width, scene.film.height,
                             result.stats.trianglesIn, renderSeconds);
  return kExitOk;
}

int cmdValidate(const std::string& scenePath, const std::vector<std::string>& defines, bool quiet, bool sandbox) {
  Scene scene = loadScene(scenePath, ParseOptions{parseDefines(defines), sandbox});
  printWarnings(scene, quiet);
  if (!quiet)
    std::cout << fmt::format("{}: valid ({} instances, {} triangles, {} lights, {} materials)\n", scenePath, scene.instances.size(),
                             scene.triangleCount(), scene.lights.size(), scene.materials.size());
  return kExitOk;
}

int cmdSceneFrom(const std::string& model, const std::string& output) {
  checkOutputPath(output, ".json", "the scene (-o)");
  fs::path outDir = fs::absolute(fs::path(output)).parent_path();
  std::string rel = fs::relative(fs::absolute(model), outDir).generic_string();
  std::string text = sceneFromModel(model, rel).dump(2) + "\n";
  writeAtomically(output, [&](const std::string& tmp) {
    std::ofstream o(tmp);
    o << text;
    if (!o) throw RenderError("cannot write " + tmp);
  });
  std::cout << "wrote " << output << "\n";
  return kExitOk;
}

std::string formatErrors(const ImageErrors& e) {
  return fmt::format("RMSE {:.6g}  PSNR {:.2f} dB  relMSE {:.6g}  max|Δ| {:.6g}  above-threshold {:.3f} %  FLIP {:.5f}  SSIM {:.5f}", e.rmse, e.psnr,
                     e.relMse, e.maxAbs, e.percentAbove, e.flip, e.ssim);
}

int cmdDiff(const std::string& a, const std::string& b, const std::string& heatmap, double threshold) {
  if (!heatmap.empty()) checkOutputPath(heatmap, ".png", "the heatmap (--heatmap)");
  RgbImage ia = readRgbImage(a), ib = readRgbImage(b);
  if (ia.width != ib.width || ia.height != ib.height)
    throw InputError(fmt::format("image sizes differ: {} is {}×{}, {} is {}×{}", a, ia.width, ia.height, b, ib.width, ib.height));
  ImageErrors e = compareImages(ia, ib, threshold);
  std::cout << formatErrors(e) << "\n";
  if (!heatmap.empty()) writeHeatmapPng(flipMap(toneMap(ia), toneMap(ib)), ia.width, ia.height, heatmap);
  return kExitOk;
}

int cmdCompare(SweepOptions opt, const std::vector<std::string>& varies) {
  for (const auto& v : varies) opt.vary.push_back(parseVary(v));
  SweepResult r = runSweep(opt);
  std::cout << fmt::format("reference: {:.2f} ms\n", r.referenceSeconds * 1e3);
  for (size_t i = 0; i < r.variants.size(); ++i) {
    const auto& v = r.variants[i];
    std::cout << fmt::format("[{}]{} {}: {:.2f} ms{}  {}\n", i, v.pareto ? " *" : "", v.label, v.seconds * 1e3,
                             v.lightmapsShared ? " (light-map bake shared)" : "", formatErrors(v.errors));
  }
  if (r.imagesDecoded > 0)
    std::cout << fmt::format("shared: {} image file(s) decoded once, reused by {} load(s)\n", r.imagesDecoded, r.imageLoadsShared);
  if (r.modelsRead > 0) std::cout << fmt::format("shared: {} glTF file(s) read once, reused by {} load(s)\n", r.modelsRead, r.modelLoadsShared);
  if (r.lightmapBakesShared > 0) std::cout << fmt::format("shared: {} light-map bake(s) reused by later variants\n", r.lightmapBakesShared);
  std::cout << "wrote " << opt.outDir << "/results.csv, results.json, report.html (* = Pareto-optimal)\n";
  return kExitOk;
}

// `glint envmap convert IN OUT --to LAYOUT --size N [--from LAYOUT]`: resample an environment
// map between parameterisations; the input layout is guessed from the aspect ratio unless given.
int cmdEnvmapConvert(const std::string& in, const std::string& out, const std::string& from, const std::string& to, int size) {
  EnvironmentMap src;
  src.image = loadTextureImage(in, ColorSpaceRequest::Auto, true, SourceLocation{in, 0, 0, ""});
  const int w = src.image->width(), h = src.image->height();
  if (!from.empty()) src.layout = layoutFromName(from);
  else if (w == 2 * h) src.layout = EnvLayout::LatLong;
  else if (h == 6 * w) src.layout = EnvLayout::Cube;
  else if (h == 12 * w) src.layout = EnvLayout::Healpix;
  else if (w == h) src.layout = EnvLayout::Sphere;
  else throw InputError(fmt::format("{}: cannot tell the layout of a {}×{} image; give --from latlong|cube|sphere|healpix", in, w, h));
  const EnvLayout dst = layoutFromName(to);
  if (dst == EnvLayout::Healpix && (size & (size - 1)) != 0) throw InputError(fmt::format("--size {}: HEALPix needs N_side a power of two", size));
  EnvironmentMap result = convertEnvironment(src, dst, size);
  const MipLevel& l = result.image->level(0);
  writeAtomically(out, [&](const std::string& tmp) {
    auto o = OIIO::ImageOutput::create(out);
    if (!o) throw RenderError("cannot write " + out + ": " + OIIO::geterror());
    OIIO::ImageSpec spec(l.width, l.height, 3, OIIO::TypeDesc::HALF);
    spec.attribute("compression", "zip");
    spec.attribute("envmap", dst == EnvLayout::Cube ? "cube" : dst == EnvLayout::LatLong ? "latlong" : layoutName(dst));
    if (!o->open(tmp, spec) || !o->write_image(OIIO::TypeDesc::FLOAT, l.bytes.data()) || !o->close())
      throw RenderError("cannot write " + out + ": " + o->geterror());
  });
  std::cout << fmt::format("wrote {} ({} {}×{} from {} {}×{})\n", out, layoutName(dst), l.width, l.height, layoutName(src.layout), w, h);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Glint: an offline rasterizer that measures its approximations against Embree ray tracing"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("glint ") + GLINT_VERSION);

  std::string scenePath, output, model;
  std::vector<std::string> defines;
  RenderFlags rf;
  bool quiet = false, sandbox = false;

  auto* render = app.add_subcommand("render", "render a scene to OpenEXR");
  render->add_option("scene", scenePath, "scene file (.json)")->required();
  render->add_option("-o,--output", output, "output image (.exr)")->required();
  render->add_option("-D,--define", defines, "override a scene value: -D key.path=value (repeatable)");
  render->add_option("--threads", rf.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  render->add_option("--stats", rf.statsPath, "write timings, counters and the render plan as JSON");
  render->add_option("--preview", rf.previewPath, "also write a tone-mapped sRGB PNG");
  render->add_flag("-q,--quiet", rf.quiet, "print nothing but errors");
  render->add_flag("--reference", rf.reference, "replace every technique by its ray-traced counterpart (the reference image)");
  render->add_flag("--sandbox", rf.sandbox, "refuse file references that leave the scene's folder");
  render->add_option("--max-memory", rf.maxMemory, "refuse renders estimated to need more (e.g. 8G; default 90 % of RAM)");
  render->add_option("--lightmap-cache", rf.lightmapCache, "folder for baked light maps, keyed by what they depend on")->capture_default_str();
  render->add_flag("--no-lightmap-cache", rf.noLightmapCache, "bake light maps every time, read and write no cache");

  auto* validate = app.add_subcommand("validate", "check a scene file without rendering it");
  validate->add_option("scene", scenePath, "scene file (.json)")->required();
  validate->add_option("-D,--define", defines, "override a scene value: -D key.path=value (repeatable)");
  validate->add_flag("-q,--quiet", quiet, "print nothing but errors");
  validate->add_flag("--sandbox", sandbox, "refuse file references that leave the scene's folder");

  SweepOptions sweep;
  std::vector<std::string> varies;
  auto* compare = app.add_subcommand("compare", "render the reference and a sweep of variants; report error against time");
  compare->add_option("scene", sweep.scenePath, "scene file (.json)")->required();
  compare->add_option("--vary", varies, "KEY=V1,V2,… (repeatable; the sweep is the cartesian product; replaces the scene's compare block)");
  compare->add_option("-o,--output", sweep.outDir, "output folder (default compare-out)");
  compare->add_option("--repeat", sweep.repeat, "renders per variant; the median time is reported")->check(CLI::Range(1, 100));
  compare->add_option("--threshold", sweep.threshold, "per-pixel error threshold on tone-mapped values")->check(CLI::Range(0.0, 1.0));
  compare->add_option("--threads", sweep.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  compare->add_flag("-q,--quiet", sweep.quiet, "no progress lines");

  std::string diffA, diffB, heatmap;
  double diffThreshold = 0.05;
  auto* diff = app.add_subcommand("diff", "error metrics between two images (any EXR pair), and a FLIP heatmap");
  diff->add_option("test", diffA, "image to judge")->required();
  diff->add_option("reference", diffB, "reference image")->required();
  diff->add_option("--heatmap", heatmap, "write the per-pixel FLIP map as a PNG");
  diff->add_option("--threshold", diffThreshold, "per-pixel error threshold on tone-mapped values")->check(CLI::Range(0.0, 1.0));

  auto* sceneFrom = app.add_subcommand("scene-from", "write a starting scene around a glTF model");
  sceneFrom->add_option("model", model, "model (.gltf or .glb)")->required();
  sceneFrom->add_option("-o,--output", output, "scene file to write (.json)")->required();

  std::string envIn, envOut, envFrom, envTo = "cube";
  int envSize = 256;
  auto* envmap = app.add_subcommand("envmap", "environment-map tools");
  envmap->require_subcommand(1);
  auto* convert = envmap->add_subcommand("convert", "resample an environment map into another parameterisation");
  const std::vector<std::string>& layouts = layoutNames();
  convert->add_option("input", envIn, "environment image")->required();
  convert->add_option("output", envOut, "image to write (.exr)")->required();
  convert->add_option("--to", envTo, "latlong, cube, sphere or healpix")->check(CLI::IsMember(layouts))->required();
  convert->add_option("--from", envFrom, "input layout (default: from the aspect ratio)")->check(CLI::IsMember(layouts));
  convert->add_option("--size", envSize, "resolution: latlong height, cube face, sphere side, HEALPix N_side")->check(CLI::Range(1, 8192));

  installInterruptHandlers();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  try {
    if (*render) return cmdRender(scenePath, output, defines, rf);
    if (*validate) return cmdValidate(scenePath, defines, quiet, sandbox);
    if (*sceneFrom) return cmdSceneFrom(model, output);
    if (*compare) return cmdCompare(sweep, varies);
    if (*diff) return cmdDiff(diffA, diffB, heatmap, diffThreshold);
    if (*convert) return cmdEnvmapConvert(envIn, envOut, envFrom, envTo, envSize);
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const RenderError& e) {
    std::cerr << "render failed: " << e.what() << "\n";
    return kExitRenderFailure;
  } catch (const std::bad_alloc&) {
    std::cerr << "render failed: out of memory\n";
    return kExitRenderFailure;
  } catch (const std::exception& e) {
    std::cerr << "render failed: " << e.what() << "\n";
    return kExitRenderFailure;
  }
  return kExitBadInput;
}
