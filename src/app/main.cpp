// glint: command-line entry point. Subcommands: render, validate, compare, diff, merge, scene-from,
// envmap convert (app/commands). Exit codes: 0 success, 1 render failure, 2 bad input or usage.
#include <CLI/CLI.hpp>

#include <iostream>

#include "app/commands.h"
#include "app/huge_pages.h"
#include "technique/lightmap_bake.h"
#include "core/diagnostics.h"
#include "core/interrupt.h"
#include "texture/environment.h"

using namespace glint;

namespace {

struct Commands {
  RenderCommand render;
  ValidateCommand validate;
  CompareCommand compare;
  DiffCommand diff;
  SceneFromCommand sceneFrom;
  EnvmapConvertCommand convert;
  MergeCommand merge;
  CLI::App *mergeApp = nullptr;
  CLI::App *renderApp = nullptr, *validateApp = nullptr, *compareApp = nullptr, *diffApp = nullptr, *sceneFromApp = nullptr, *convertApp = nullptr;
};

void addRender(CLI::App& app, Commands& c) {
  RenderCommand& r = c.render;
  r.lightmapCache = defaultLightmapCache();
  auto* s = c.renderApp = app.add_subcommand("render", "render a scene to OpenEXR (or TIFF, HDR, PNG, JPEG)");
  s->add_option("scene", r.scene, "scene file (.json), or a glTF model (.gltf, .glb): the scene scene-from writes around it")->required();
  s->add_option("-o,--output", r.output, "output image: .exr (every channel), .tif/.tiff or .hdr (linear float), .png or .jpg (8-bit sRGB)")->required();
  s->add_option("-D,--define", r.defines, "override a scene value: -D key.path=value (repeatable)");
  s->add_option("--threads", r.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  s->add_option("--stats", r.stats, "write timings, counters and the render plan as JSON");
  s->add_option("--preview", r.preview, "also write a tone-mapped sRGB PNG");
  s->add_flag("-q,--quiet", r.quiet, "print nothing but errors");
  s->add_flag("--reference", r.reference, "replace every technique by its ray-traced counterpart (the reference image)");
  s->add_flag("--sandbox", r.sandbox, "refuse file references that leave the scene's folder");
  s->add_option("--crop", r.crop, "render and write only the pixels x0 ≤ x < x1, y0 ≤ y < y1: x0,x1,y0,y1 (the same pixels as the full frame; an EXR keeps its place in the frame)");
  s->add_option("--max-memory", r.maxMemory, "refuse inputs and renders estimated to need more (e.g. 8G; default 90 % of RAM)");
  s->add_option("--lightmap-cache", r.lightmapCache, "folder for baked light maps, keyed by what they depend on")->capture_default_str();
  s->add_flag("--no-lightmap-cache", r.noLightmapCache, "bake light maps every time, read and write no cache");
  s->add_flag("--slurm", r.slurm, "render on a Slurm cluster: --tiles N strips as array tasks, then a job that merges them into the output (docs/SCALE_OUT.md)");
  s->add_option("--tiles", r.tiles, "with --slurm: the number of strips (array tasks)")->check(CLI::Range(1, 4096));
  s->add_option("--partition", r.partition, "with --slurm: the Slurm partition");
  s->add_flag("--dry-run", r.dryRun, "with --slurm: write the job scripts and print the sbatch lines; submit nothing");
}

void addMerge(CLI::App& app, Commands& c) {
  auto* s = c.mergeApp = app.add_subcommand("merge", "join the crop windows of one render (glint render --crop, EXR) into its full frame");
  s->add_option("tiles", c.merge.tiles, "the windows' EXR files")->required();
  s->add_option("-o,--output", c.merge.output, "the full frame (.exr)")->required();
  s->add_flag("-q,--quiet", c.merge.quiet, "print nothing but errors");
}

void addValidate(CLI::App& app, Commands& c) {
  auto* s = c.validateApp = app.add_subcommand("validate", "check a scene file without rendering it");
  s->add_option("scene", c.validate.scene, "scene file (.json), or a glTF model (.gltf, .glb): the scene scene-from writes around it")->required();
  s->add_option("-D,--define", c.validate.defines, "override a scene value: -D key.path=value (repeatable)");
  s->add_flag("-q,--quiet", c.validate.quiet, "print nothing but errors");
  s->add_flag("--sandbox", c.validate.sandbox, "refuse file references that leave the scene's folder");
  s->add_option("--max-memory", c.validate.maxMemory, "refuse inputs estimated to need more (e.g. 8G; default 90 % of RAM)");
}

void addCompare(CLI::App& app, Commands& c) {
  SweepOptions& sw = c.compare.sweep;
  auto* s = c.compareApp = app.add_subcommand("compare", "render the reference and a sweep of variants; report error against time");
  s->add_option("scene", sw.scenePath, "scene file (.json) or glTF model; not with --task, --collect or --resume");
  s->add_option("--vary", c.compare.varies,
                "KEY=V1,V2,… (repeatable; the sweep is the cartesian product; values may be JSON: {\"technique\": …}; replaces the scene's compare block)");
  s->add_option("--variants", c.compare.variantsFile,
                "a JSON file of named variants and groups ({\"variants\": [{\"name\", \"set\"}], \"groups\": [{\"name\", \"set\", \"vary\"}]}); replaces the scene's compare block");
  s->add_option("-D,--define", c.compare.defines, "override a scene value under every variant and the reference: -D key.path=value (repeatable)");
  s->add_option("--repeat", sw.repeat, "timed renders per variant, interleaved round-robin across variants; median, quartiles and a 95 % interval reported")
      ->check(CLI::Range(1, 100));
  s->add_option("-o,--output", sw.outDir, "output folder (default compare-out)");
  s->add_option("--threshold", sw.threshold, "per-pixel error threshold on tone-mapped values")->check(CLI::Range(0.0, 1.0));
  s->add_option("--threads", sw.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  s->add_option("--channel", sw.channel,
                "measure one channel instead of RGB, turned on in every render: V.<light> (visibility: shadow techniques on visibility alone), A or Z");
  s->add_option("--max-memory", c.compare.maxMemory, "for every variant's load and render (e.g. 8G; default 90 % of RAM)");
  s->add_flag("-q,--quiet", sw.quiet, "no progress lines");
  CompareCommand& cc = c.compare;
  s->add_flag("--slurm", cc.slurm, "run the sweep on a Slurm cluster: a job array (the reference, then the variants) and a collect job after it (docs/SCALE_OUT.md)");
  s->add_option("--partition", cc.partition, "with --slurm or --resume: the Slurm partition");
  s->add_option("--max-tasks", cc.maxTasks, "with --slurm: at most N variant tasks (variants grouped in order; default one per variant)")->check(CLI::Range(1, 10000));
  s->add_flag("--dry-run", cc.dryRun, "with --slurm or --resume: write the plan and job scripts and print the sbatch lines; submit nothing");
  s->add_option("--task", cc.task, "run task K of the sweep planned in -o DIR (what each array task runs)")->check(CLI::Range(0, 10000));
  s->add_option("--collect", cc.collect, "measure a distributed sweep's task results in DIR and write its results and report");
  s->add_option("--resume", cc.resume, "submit again only the tasks of the sweep in DIR that have no results, and a collect job after them");
}

void addDiff(CLI::App& app, Commands& c) {
  auto* s = c.diffApp = app.add_subcommand("diff", "error metrics between two images (any EXR pair), and a FLIP heatmap");
  s->add_option("test", c.diff.test, "image to judge")->required();
  s->add_option("reference", c.diff.reference, "reference image")->required();
  s->add_option("--heatmap", c.diff.heatmap, "write the per-pixel FLIP map as a PNG");
  s->add_option("--threshold", c.diff.threshold, "per-pixel error threshold on tone-mapped values")->check(CLI::Range(0.0, 1.0));
  s->add_option("--max-memory", c.diff.maxMemory, "refuse images that need more to compare (e.g. 8G; default 90 % of RAM)");
  s->add_option("--fail", c.diff.fail, "METRIC=THRESHOLD (repeatable): exit 1 when the metric is worse (flip, flip_p99, rmse, relmse, max, mean, p99, "
                                       "percent, nonfinite: above; ssim, psnr: below)");
  s->add_option("--warn", c.diff.warn, "METRIC=THRESHOLD (repeatable): print a warning when the metric is worse; the exit code stays 0");
  s->add_flag("--json", c.diff.json, "print the metrics as one JSON object");
  s->add_option("--channel", c.diff.channel, "compare one channel of both images (e.g. V.key, A, Z) instead of R, G, B");
  s->add_option("--colorspace", c.diff.colorspace, "how the inputs are encoded: auto (8- and 16-bit images are sRGB, float ones linear), linear or srgb")
      ->check(CLI::IsMember({"auto", "linear", "srgb"}));
}

void addSceneFromAndEnvmap(CLI::App& app, Commands& c) {
  SceneFromCommand& f = c.sceneFrom;
  auto* s = c.sceneFromApp = app.add_subcommand("scene-from", "write a starting scene around a glTF model, and say what was imported");
  s->add_option("model", f.model, "model (.gltf or .glb)")->required();
  s->add_option("-o,--output", f.output, "scene file to write (.json)")->required();
  s->add_option("--camera", f.camera, "start from the model's camera N (node order; default: its first, if it has one)")->check(CLI::Range(0, 1 << 20));
  s->add_flag("--frame", f.frame, "frame the model's bounds instead of using its camera");
  s->add_flag("--no-ground", f.noGround, "no ground plane under the model");
  s->add_option("--environment", f.environment, "an environment image: the background, and a fill light of its mean radiance");
  s->add_option("--max-memory", f.maxMemory, "refuse models that need more to load (e.g. 8G; default 90 % of RAM)");

  EnvmapConvertCommand& e = c.convert;
  auto* envmap = app.add_subcommand("envmap", "environment-map tools");
  envmap->require_subcommand(1);
  auto* convert = c.convertApp = envmap->add_subcommand("convert", "resample an environment map into another parameterisation");
  const std::vector<std::string>& layouts = layoutNames();
  convert->add_option("input", e.input, "environment image")->required();
  convert->add_option("output", e.output, "image to write (.exr)")->required();
  convert->add_option("--to", e.to, "latlong, cube, sphere or healpix")->check(CLI::IsMember(layouts))->required();
  convert->add_option("--from", e.from, "input layout (default: from the aspect ratio)")->check(CLI::IsMember(layouts));
  convert->add_option("--size", e.size, "resolution: latlong height, cube face, sphere side, HEALPix N_side")->check(CLI::Range(1, 8192));
  convert->add_option("--max-memory", e.maxMemory, "refuse conversions that need more (e.g. 8G; default 90 % of RAM)");
}

int dispatch(const Commands& c) {
  if (*c.renderApp) return runRender(c.render);
  if (*c.validateApp) return runValidate(c.validate);
  if (*c.sceneFromApp) return runSceneFrom(c.sceneFrom);
  if (*c.compareApp) return runCompare(c.compare);
  if (*c.diffApp) return runDiff(c.diff);
  if (*c.convertApp) return runEnvmapConvert(c.convert);
  if (*c.mergeApp) return runMerge(c.merge);
  return kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  glint::padHeapGrowth();  // huge pages: the `glint` launcher started us with them (app/launcher.cpp)
  CLI::App app{"Glint: an offline rasterizer that measures its approximations against Embree ray tracing"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("glint ") + GLINT_VERSION);
  Commands commands;
  addRender(app, commands);
  addValidate(app, commands);
  addCompare(app, commands);
  addDiff(app, commands);
  addMerge(app, commands);
  addSceneFromAndEnvmap(app, commands);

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
    // CLI11 would echo the offending argument raw: escape it like every other message.
    std::cerr << printable(e.what()) << "\nRun with --help for more information.\n";
    return kExitBadInput;
  }

  // "render failed: …", "diff failed: …": the command that failed, then what and where.
  const std::string failed = (app.get_subcommands().empty() ? std::string("glint") : app.get_subcommands().front()->get_name()) + " failed: ";
  try {
    return dispatch(commands);
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const RenderError& e) {
    std::cerr << failed << e.what() << "\n";
    return kExitRenderFailure;
  } catch (const std::bad_alloc&) {
    std::cerr << failed << "out of memory (in a phase that does not name itself)\n";
    return kExitRenderFailure;
  } catch (const std::exception& e) {
    std::cerr << failed << printable(e.what()) << "\n";
    return kExitRenderFailure;
  }
}
