// The glint subcommands, each a function of its parsed options (main.cpp defines the command
// line and maps exceptions to exit codes: 0 success, 1 render failure, 2 bad input or usage).
// Every command applies --max-memory, writes only through core/output_file, refuses an output
// that is one of its inputs, and names the phase an allocation failed in.
#pragma once
#include "core/pixel_window.h"
#include <cstdint>
#include <string>
#include <vector>

#include "compare/sweep.h"

namespace glint {

constexpr int kExitOk = 0, kExitRenderFailure = 1, kExitBadInput = 2;

// "8G", "512M", "300k" or plain bytes; "" → 0 (the default limit). Throws InputError.
uint64_t parseMemorySize(const std::string& text);

struct RenderCommand {
  std::string scene, output, stats, preview;
  std::vector<std::string> defines;
  std::string maxMemory, lightmapCache;
  std::string crop;  // --crop x0,x1,y0,y1 (empty: the whole frame)
  int threads = 0;
  bool quiet = false, reference = false, sandbox = false, noLightmapCache = false;
  // --slurm --tiles N: the frame as N strips on a Slurm cluster, merged into the output (cluster/slurm_render.h).
  bool slurm = false, dryRun = false;
  int tiles = 0;
  std::string partition;
};
int runRender(const RenderCommand& c);

// `glint merge TILE… -o OUT.exr`: crop windows of one render joined into its full frame (film/exr_merge.h).
struct MergeCommand {
  std::vector<std::string> tiles;
  std::string output;
  bool quiet = false;
};
int runMerge(const MergeCommand& c);

// --crop's "x0,x1,y0,y1": integer pixels, half-open, inside a width×height film. Throws InputError
// saying what was expected.
PixelWindow parseCrop(const std::string& text, int width, int height);

struct ValidateCommand {
  std::string scene, maxMemory;
  std::vector<std::string> defines;
  bool quiet = false, sandbox = false;
};
int runValidate(const ValidateCommand& c);

struct SceneFromCommand {
  std::string model, output, maxMemory, environment;
  int camera = 0;       // the model's camera to start from (node order)
  bool frame = false;   // frame the bounds instead of using the model's camera
  bool noGround = false;
};
int runSceneFrom(const SceneFromCommand& c);

struct DiffCommand {
  std::string test, reference, heatmap, maxMemory;
  double threshold = 0.05;
  std::vector<std::string> fail, warn;  // METRIC=THRESHOLD: exit 1 / print a warning when worse
  bool json = false;                    // the metrics as one JSON object on standard output
  std::string colorspace = "auto";      // auto | linear | srgb: how the inputs' values are encoded
  std::string channel;                  // one channel of both images (e.g. V.key), as grey; empty: RGB
};
int runDiff(const DiffCommand& c);

struct CompareCommand {
  SweepOptions sweep;
  std::vector<std::string> varies, defines;
  std::string variantsFile;
  std::string maxMemory;
  // The distributed sweep (compare/sweep_tasks.h, cluster/slurm_job.h): --slurm plans and submits
  // it, --task K runs one of its tasks, --collect DIR measures and reports, --resume DIR
  // resubmits the tasks without results.
  bool slurm = false, dryRun = false;
  std::string partition, collect, resume;
  int maxTasks = 0, task = -1;
};
int runCompare(CompareCommand c);

// Refuses an output whose extension is not one of `extensions` (any case) or whose folder does
// not exist, before any work: `what` names it in the message ("the output (-o)").
void checkOutputPath(const std::string& path, const std::vector<std::string>& extensions, const std::string& what);
void checkOutputPath(const std::string& path, const std::string& extension, const std::string& what);

// cluster_commands.cpp: render --slurm, and compare's --slurm, --task and --resume.
int runRenderOnSlurm(const RenderCommand& c);
int runCompareOnSlurm(const CompareCommand& c);

struct EnvmapConvertCommand {
  std::string input, output, from, to = "cube", maxMemory;
  int size = 256;
};
int runEnvmapConvert(const EnvmapConvertCommand& c);

}  // namespace glint
