// Scale-out (docs/SCALE_OUT.md): glint merge against one render, the frame's strips, the Slurm
// scripts' quoting, the distributed sweep's plan → tasks → collect against a local run, and the
// light-map cache under concurrent writers. The real cluster is scripts/test-slurm's.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "cluster/slurm_job.h"
#include "cluster/slurm_render.h"
#include "compare/sweep.h"
#include "compare/sweep_tasks.h"
#include "scene/overrides.h"
#include "technique/registry.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;
namespace fs = std::filesystem;

namespace {

// An EXR's pixels exactly as stored (each channel in its own type) and its attributes but the two
// that name when it was written and how long the render took.
struct StoredExr {
  OIIO::ImageSpec spec;
  std::vector<unsigned char> bytes;
  std::map<std::string, std::string> attributes;
};
StoredExr readStored(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << path;
  StoredExr e;
  if (!in) return e;
  e.spec = in->spec();
  e.bytes.resize(e.spec.image_bytes(true));
  EXPECT_TRUE(in->read_image(0, 0, 0, e.spec.nchannels, OIIO::TypeDesc::UNKNOWN, e.bytes.data()));
  for (const auto& p : e.spec.extra_attribs)
    if (p.name() != "DateTime" && p.name() != "glint:renderSeconds") e.attributes[p.name().string()] = p.get_string();
  return e;
}

// A fresh folder under test-output.
std::string folder(const std::string& name) {
  const std::string dir = outputPath(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read(const std::string& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

const std::vector<std::string> kAovScene = {sourcePath("scenes/film-aovs.json"), "-D", "film.pixel_type=half", "-D", "render.msaa=4",
                                            "-D", "film.height=200", "--no-lightmap-cache", "-q"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

// Windows of every shape (a strip, two halves of one, a corner) merge into the very bytes of one
// render: half colours, float positions, uint32 ids, under 4× MSAA.
TEST(Merge, WindowsJoinIntoTheSingleRendersBytes) {
  const std::string dir = folder("merge");
  const std::string full = dir + "/full.exr", merged = dir + "/merged.exr";
  ASSERT_EQ(runGlint(with({"render"}, with(kAovScene, {"-o", full}))).code, 0);
  const std::vector<std::string> crops = {"0,192,0,64", "0,100,64,130", "100,192,64,130", "0,192,130,200"};
  std::vector<std::string> args = {"merge"};
  for (size_t k = 0; k < crops.size(); ++k) {
    const std::string tile = dir + "/tile-" + std::to_string(k) + ".exr";
    ASSERT_EQ(runGlint(with({"render"}, with(kAovScene, {"--crop", crops[k], "-o", tile}))).code, 0) << crops[k];
    args.push_back(tile);
  }
  args.insert(args.end(), {"-o", merged, "-q"});
  const GlintRun m = runGlint(args);
  ASSERT_EQ(m.code, 0) << m.output;
  const StoredExr a = readStored(full), b = readStored(merged);
  EXPECT_EQ(b.spec.x, 0);
  EXPECT_EQ(b.spec.width, a.spec.width);
  EXPECT_EQ(b.spec.height, a.spec.height);
  ASSERT_EQ(a.spec.channelnames, b.spec.channelnames);
  EXPECT_EQ(a.spec.channelformats, b.spec.channelformats);
  EXPECT_GT(a.spec.channelnames.size(), 10u);
  EXPECT_TRUE(a.bytes == b.bytes) << "the merged pixels differ from the single render's";
  EXPECT_EQ(a.attributes, b.attributes);
  EXPECT_EQ(b.attributes.count("glint:crop"), 0u);
}

// Tiles that leave a gap, overlap, repeat or come from different renders are refused, each
// named, and nothing is written.
TEST(Merge, RefusesWhatIsNotOneFrame) {
  const std::string dir = folder("merge-refusals");
  auto tile = [&](const std::string& name, const std::string& crop, const std::vector<std::string>& extra = {}) {
    const std::string path = dir + "/" + name + ".exr";
    EXPECT_EQ(runGlint(with(with({"render"}, kAovScene), with(extra, {"--crop", crop, "-o", path}))).code, 0);
    return path;
  };
  const std::string top = tile("top", "0,192,0,100"), bottom = tile("bottom", "0,192,100,200"), middle = tile("middle", "0,192,50,150");
  const std::string other = tile("other", "0,192,100,200", {"-D", "render.msaa=2"});
  const std::string out = dir + "/out.exr";
  auto refused = [&](const std::vector<std::string>& tiles, const std::string& says) {
    std::vector<std::string> args = {"merge"};
    args.insert(args.end(), tiles.begin(), tiles.end());
    args.insert(args.end(), {"-o", out});
    const GlintRun r = runGlint(args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  };
  refused({top}, "are missing, the first in row 100");
  refused({top, bottom, middle}, "overlap");
  refused({top, top}, "are the same file");
  refused({top, other}, "glint:overrides differ");
  refused({top, bottom, fs::path(sourcePath("scenes/film-aovs.json")).string()}, "expected an OpenEXR tile");
  // A JPEG named .exr never reaches OpenImageIO (which would try its JPEG reader on it, and that
  // reader's IPTC parser overflows on this fuzzed file: ASan stops the run if it gets there).
  const std::string jpeg = dir + "/hostile.exr";
  fs::copy_file(sourcePath("tests/data/fuzz/image-jpeg-app13-behind-fill-bytes.jpg"), jpeg, fs::copy_options::overwrite_existing);
  refused({top, jpeg}, "does not begin with OpenEXR's magic number");
  const GlintRun over = runGlint({"merge", top, bottom, "-o", top});
  EXPECT_EQ(over.code, 2);
  EXPECT_NE(over.output.find("never writes over an input"), std::string::npos) << over.output;
}

// Strips cover the frame once, on 64-row tile edges, as evenly as those allow.
TEST(ScaleOut, FrameStripsTileTheFrame) {
  for (int h : {64, 100, 1080, 4096})
    for (int n : {1, 2, 3, 7}) {
      const int rows = (h + 63) / 64;
      if (n > rows) {
        EXPECT_THROW(frameStrips(1920, h, n), InputError);
        continue;
      }
      const std::vector<PixelWindow> s = frameStrips(1920, h, n);
      ASSERT_EQ(int(s.size()), n);
      int y = 0, fewest = 1 << 30, most = 0;
      for (const PixelWindow& w : s) {
        EXPECT_EQ(w.y0, y);
        EXPECT_EQ(w.x0, 0);
        EXPECT_EQ(w.x1, 1920);
        EXPECT_EQ(w.y0 % 64, 0);
        EXPECT_GT(w.y1, w.y0);
        fewest = std::min(fewest, (w.y1 - w.y0 + 63) / 64);
        most = std::max(most, (w.y1 - w.y0 + 63) / 64);
        y = w.y1;
      }
      EXPECT_EQ(y, h);
      EXPECT_LE(most - fewest, 1) << h << " rows in " << n;
    }
  EXPECT_THROW(frameStrips(64, 64, 0), InputError);
}

// Every word the scripts hold survives the shell: quotes, $, backquotes, spaces and newlines.
TEST(ScaleOut, ShellQuotingSurvivesTheShell) {
  for (const std::string word : {"plain", "it's", "a b", "$HOME", "`id`", "\"x\"", "new\nline", "'", "", "-D lights.key.shadow={\"technique\": \"pcf\"}"}) {
    std::string out, err;
    ASSERT_EQ(runProgram({"sh", "-c", "printf %s " + shellQuote(word)}, out, err), 0) << err;
    EXPECT_EQ(out, word);
  }
  EXPECT_EQ(arraySpec({0, 1, 2, 3}), "0-3");
  EXPECT_EQ(arraySpec({4}), "4");
  EXPECT_EQ(arraySpec({2, 5, 9}), "2,5,9");
  std::string out, err;
  EXPECT_EQ(runProgram({"sh", "-c", "echo out; echo err >&2; exit 3"}, out, err), 3);
  EXPECT_EQ(out, "out\n");
  EXPECT_EQ(err, "err\n");
}

// A sweep planned, run task by task and collected gives the local run's metrics bit for bit, with
// each variant's node and calibration; a missing task is listed; a task of another plan is not
// collected.
TEST(ScaleOut, CollectedSweepEqualsTheLocalRun) {
  SweepOptions o;
  o.scenePath = sourcePath("scenes/shadows-stencil.json");
  o.vary = {{"lights.bulb.shadow.mode", {"zpass", "zfail"}}, {"render.msaa", {"1", "4"}}};
  o.repeat = 1;
  o.threads = 1;
  o.quiet = true;
  o.outDir = outputPath("sweep-local");
  const SweepResult local = runSweep(o);
  o.outDir = outputPath("sweep-tasks");
  const SweepPlan plan = planSweep(o, 3);
  ASSERT_EQ(plan.tasks.size(), 4u);  // the reference, then 4 variants in 3 groups
  EXPECT_EQ(plan.tasks[1].size() + plan.tasks[2].size() + plan.tasks[3].size(), 4u);
  for (int t = 0; t < 4; ++t) runSweepTask(o.outDir, t, true);
  EXPECT_TRUE(missingTasks(plan, o.outDir).empty());
  const SweepResult collected = collectSweep(o.outDir, true);
  ASSERT_EQ(collected.variants.size(), local.variants.size());
  for (size_t i = 0; i < local.variants.size(); ++i) {
    const VariantResult &a = local.variants[i], &b = collected.variants[i];
    EXPECT_EQ(a.label, b.label);
    EXPECT_EQ(a.errors.rmse, b.errors.rmse) << a.label;
    EXPECT_EQ(a.errors.flip, b.errors.flip) << a.label;
    EXPECT_EQ(a.errors.ssim, b.errors.ssim) << a.label;
    EXPECT_EQ(a.errors.maxAbs, b.errors.maxAbs) << a.label;
    EXPECT_EQ(a.node, "");
    EXPECT_FALSE(b.node.empty());
    EXPECT_GT(b.calibrationSeconds, 0.0);
    EXPECT_GT(b.normalizedSeconds, 0.0);
  }
  EXPECT_EQ(collected.nodes.size(), 4u);
  // The machine as the local run reports it: the node's hardware threads, and the threads used.
  EXPECT_EQ(collected.machine.hardwareThreads, local.machine.hardwareThreads);
  EXPECT_EQ(collected.threads, 1);
  const auto j = nlohmann::json::parse(read(o.outDir + "/results.json"));
  EXPECT_TRUE(j["variants"][0]["calibration_seconds"].is_number());
  EXPECT_NE(read(o.outDir + "/results.csv").find(",node,calibration_seconds,seconds_normalized"), std::string::npos);

  fs::remove(fs::path(o.outDir) / "tasks" / "task-002.json");
  EXPECT_EQ(missingTasks(plan, o.outDir), std::vector<int>{2});
  try {
    collectSweep(o.outDir, true);
    ADD_FAILURE() << "collected a sweep with a missing task";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(describeTask(plan, 2)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  runSweepTask(o.outDir, 2, true);
  // Forged or damaged files in the shared folder are refused with their names, never crash.
  const std::string task1 = o.outDir + "/tasks/task-001.json", good = read(task1);
  for (const std::string& forged : {std::string(100000, '['), std::string("{\"plan\": 1}"), good.substr(0, good.size() / 2)}) {
    std::ofstream(task1) << forged;
    EXPECT_THROW(collectSweep(o.outDir, true), InputError);
  }
  nlohmann::json t = nlohmann::json::parse(good);
  t["variants"][0]["index"] = 3;
  std::ofstream(task1) << t.dump();
  EXPECT_THROW(collectSweep(o.outDir, true), InputError);
  t = nlohmann::json::parse(good);
  t["calibration"]["each"] = "fast";
  std::ofstream(task1) << t.dump();
  EXPECT_THROW(collectSweep(o.outDir, true), InputError);
  std::ofstream(task1) << good;
  const std::string plan0 = read(o.outDir + "/sweep-plan.json");
  std::ofstream(o.outDir + "/sweep-plan.json") << std::string(5000, '{');
  EXPECT_THROW(readSweepPlan(o.outDir), InputError);
  std::ofstream(o.outDir + "/sweep-plan.json") << plan0;
  EXPECT_NO_THROW(collectSweep(o.outDir, true));
  (void)planSweep(o, 3);  // a new plan in the same folder: every old task result belongs to the old one
  EXPECT_EQ(missingTasks(readSweepPlan(o.outDir), o.outDir).size(), 4u);
  EXPECT_THROW(runSweepTask(o.outDir, 4, true), InputError);
}

// The dry run writes the plan and scripts and prints the two sbatch lines; the task script
// retries a bounded number of times, never after bad input.
TEST(ScaleOut, DryRunWritesScriptsAndSubmitsNothing) {
  const std::string dir = outputPath("sweep-dry-run");
  fs::remove_all(dir);
  const GlintRun r = runGlint({"compare", sourcePath("scenes/shadows-stencil.json"), "--vary", "lights.bulb.shadow.mode=zpass,zfail", "--slurm",
                               "--dry-run", "--threads", "2", "--partition", "big", "-o", dir});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("sbatch' '--parsable' '--array=0-2'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--dependency=afterok:\"$array\""), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("submitted"), std::string::npos) << r.output;
  const std::string tasks = read(dir + "/slurm/tasks.sbatch");
  for (const char* line : {"#SBATCH --requeue", "#SBATCH --cpus-per-task=2", "#SBATCH --partition=big", "--task \"$SLURM_ARRAY_TASK_ID\"",
                           "[ \"$status\" -ne 2 ]", "-lt 2 ]", "scontrol requeue"})
    EXPECT_NE(tasks.find(line), std::string::npos) << line << "\n" << tasks;
  EXPECT_NE(read(dir + "/slurm/collect.sbatch").find("'--collect'"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir + "/sweep-plan.json"));
  // Bad variants are refused before anything is written or submitted.
  const GlintRun bad = runGlint({"compare", sourcePath("scenes/shadows-stencil.json"), "--vary", "lights.bulb.shadow.mode=zpass,sideways", "--slurm",
                                 "--dry-run", "-o", dir + "-bad"});
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_FALSE(fs::exists(dir + "-bad/sweep-plan.json"));
}

TEST(ScaleOut, RenderOnSlurmRefusesWhatItCannotDo) {
  const std::string scene = sourcePath("scenes/film-aovs.json"), out = folder("tiles-refused") + "/f.exr";
  auto says = [&](const std::vector<std::string>& args, const std::string& text) {
    const GlintRun r = runGlint(args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(text), std::string::npos) << r.output;
  };
  says({"render", scene, "--tiles", "2", "-o", out}, "add --slurm");
  says({"render", scene, "--dry-run", "-o", out}, "are for --slurm renders");
  says({"compare", scene, "--vary", "render.msaa=1,4", "--dry-run"}, "are for --slurm and --resume");
  says({"compare", scene, "--vary", "render.msaa=1,4", "--max-tasks", "2"}, "--max-tasks is for --slurm");
  says({"compare", "--collect", outputPath("tiles-refused"), "--vary", "render.msaa=1,4"}, "give no --vary");
  says({"compare", scene, "--collect", outputPath("tiles-refused")}, "give no scene file");
  says({"compare", "--collect", outputPath("tiles-refused")}, "holds no sweep plan");
  says({"render", scene, "--slurm", "-o", out}, "give --tiles N");
  says({"render", scene, "--slurm", "--tiles", "9", "--dry-run", "-o", out}, "expected 1 to 3");
  says({"render", scene, "--slurm", "--tiles", "2", "--dry-run", "-o", outputPath("tiles-refused") + "/f.png"}, "must end in .exr");
  says({"render", scene, "--slurm", "--tiles", "2", "--dry-run", "--preview", outputPath("tiles-refused") + "/p.png", "-o", out}, "--preview");
  const GlintRun dry = runGlint({"render", scene, "--slurm", "--tiles", "3", "--dry-run", "-D", "render.msaa=2", "-o", out});
  ASSERT_EQ(dry.code, 0) << dry.output;
  const std::string script = read(tileFolder(out) + "/render.sbatch");
  EXPECT_NE(script.find("crops=( 0,192,0,64 0,192,64,128 0,192,128,144 )"), std::string::npos) << script;
  EXPECT_NE(script.find("'-D' 'render.msaa=2'"), std::string::npos) << script;
  EXPECT_NE(read(tileFolder(out) + "/merge.sbatch").find("'merge'"), std::string::npos);
}

// Renders sharing one light-map cache folder, started together, each bake the same key and write
// it at once: every render's image is the uncached render's, bit for bit, the later renders read
// a complete cache file, and no temporary is left behind.
TEST(ScaleOut, LightmapCacheIsSafeUnderConcurrentWriters) {
  const std::string dir = folder("lightmap-concurrent"), cache = dir + "/cache";
  const std::string scene = sourcePath("scenes/shadows-lightmap.json");
  ASSERT_EQ(runGlint({"render", scene, "--no-lightmap-cache", "-q", "-o", dir + "/uncached.exr"}).code, 0);
  const StoredExr expected = readStored(dir + "/uncached.exr");
  for (int round = 0; round < 2; ++round) {
    std::vector<std::thread> renders;
    std::vector<int> codes(4, -1);
    for (int k = 0; k < 4; ++k)
      renders.emplace_back([&, k] {
        codes[size_t(k)] = runGlint({"render", scene, "--lightmap-cache", cache, "--threads", "1", "-q", "-o", dir + "/r" + std::to_string(k) + ".exr"}).code;
      });
    for (std::thread& t : renders) t.join();
    for (int k = 0; k < 4; ++k) {
      ASSERT_EQ(codes[size_t(k)], 0) << "round " << round << " render " << k;
      EXPECT_TRUE(readStored(dir + "/r" + std::to_string(k) + ".exr").bytes == expected.bytes) << "round " << round << " render " << k;
    }
  }
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(cache)) {
    EXPECT_EQ(e.path().filename().string().find(".glint-tmp"), std::string::npos) << e.path();
    EXPECT_EQ(e.path().extension(), ".exr") << e.path();
    ++files;
  }
  EXPECT_GE(files, 1u);
}

// A strip of a frame too big for the memory limit renders under it: the estimate counts the
// film's pages the strip touches (the rest are never written), and the whole frame is refused.
TEST(ScaleOut, AStripOfAHugeFrameFitsWhereTheFrameDoesNot) {
  const std::string dir = folder("huge-strip");
  const std::vector<std::string> huge = {"render", sourcePath("scenes/showcase.json"), "-D", "film.width=16384", "-D", "film.height=16384",
                                         "--max-memory", "1G", "-q"};
  const GlintRun strip = runGlint(with(huge, {"--crop", "0,16384,0,128", "-o", dir + "/strip.exr"}));
  EXPECT_EQ(strip.code, 0) << strip.output;
  const GlintRun whole = runGlint(with(huge, {"-o", dir + "/whole.exr"}));
  EXPECT_EQ(whole.code, 2) << whole.output;
  EXPECT_NE(whole.output.find("more than the 1.00 GiB allowed"), std::string::npos) << whole.output;
  const Scene s = loadScene(sourcePath("scenes/showcase.json"), ParseOptions{{parseOverride("film.width=16384"), parseOverride("film.height=16384")}});
  const RenderPlan plan = makeRenderPlan(s);
  EXPECT_LT(estimateFrameBytes(s, plan, {0, 16384, 0, 128}) * 20, estimateFrameBytes(s, plan));
  EXPECT_EQ(estimateFrameBytes(s, plan, {0, 16384, 0, 128}), estimateFrameBytes(s, plan, {0, 16384, 1, 127}));  // whole tiles
}
