// The glint executable: exit codes, output files written atomically, metadata and channels.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "scene/gltf_cache.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint::test;

namespace {
struct RunResult { int code; std::string output; };
RunResult run(const std::string& args, const std::string& env = "") {
  std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(GLINT_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Cli, RenderWritesHalfExrWithMetadata) {
  // A folder of its own: ctest runs other tests in parallel, and their temporaries in a shared
  // folder would be mistaken for this render's.
  const std::string dir = outputPath("cli-minimal");
  fs::create_directories(dir);
  std::string out = dir + "/out.exr", stats = dir + "/out.stats.json", png = dir + "/out.png";
  RunResult r = run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " --stats " + stats + " --preview " + png + " -q -D film.width=64 -D film.height=48");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(r.output.empty()) << "--quiet printed: " << r.output;
  auto in = OIIO::ImageInput::open(out);
  ASSERT_TRUE(in);
  const auto& spec = in->spec();
  EXPECT_EQ(spec.width, 64);
  EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
  EXPECT_EQ(spec.get_string_attribute("glint:version"), GLINT_VERSION);
  EXPECT_NE(spec.get_string_attribute("glint:scene").find("minimal.json"), std::string::npos);
  EXPECT_NE(spec.get_string_attribute("glint:overrides").find("film.width=64"), std::string::npos);
  EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
  EXPECT_TRUE(fs::exists(png));
  std::string s = slurp(stats);
  for (const char* key : {"\"phases\"", "\"setup+bin\"", "\"embree_device_created\": false", "\"fragments\"", "\"peak_memory_bytes\"", "raster.visibility"})
    EXPECT_NE(s.find(key), std::string::npos) << key;
  // The output's write and the preview's are phases of their own, in that order, after the render's.
  const size_t write = s.find("\"name\": \"write\""), preview = s.find("\"name\": \"preview\"");
  EXPECT_TRUE(write != std::string::npos && preview != std::string::npos && s.find("\"name\": \"release\"") < write && write < preview) << s;
  // No temporary files are left next to the output.
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".glint-tmp-"), std::string::npos) << e.path();
}

// A fresh render reuses what loading freed (app/huge_pages: the heap's growth padded) rather than
// faulting in new pages: a 1 M-triangle sphere takes well under the page faults it takes with
// the padding turned off (GLIBC_TUNABLES naming top_pad: the user's value stands), both on the
// huge-page heap glint asks for (with 4 KB pages glibc's trimming costs no extra faults). Page faults,
// not times: a count the kernel keeps, the same on a loaded machine. Not under a sanitizer, whose
// allocator is not glibc's.
TEST(Cli, FreshRenderReusesFreedMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan's allocator: no glibc heap to pad";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "ASan's allocator: no glibc heap to pad";
#endif
#endif
  const std::string dir = outputPath("cli-fresh-faults");
  fs::create_directories(dir);
  const std::string scene = dir + "/sphere.json";
  {
    std::ofstream f(scene);
    f << R"({"glint": 1, "film": {"width": 320, "height": 180},
      "camera": {"fov": 45, "look_at": {"eye": [0, 0, 3.3], "target": [0, 0, 0]}},
      "materials": {"m": {"diffuse": [0.7, 0.6, 0.5]}},
      "shapes": {"s": {"type": "sphere", "radius": 1, "tessellation": 1000}},
      "objects": [{"shape": "s", "material": "m"}],
      "lights": [{"type": "point", "position": [2, 3, 4]}]})";
  }
  auto faults = [&](const std::string& env) {
    const std::string stats = dir + "/stats.json";
    const RunResult r = run("render " + scene + " -q -o " + dir + "/out.exr --stats " + stats, env);
    EXPECT_EQ(r.code, 0) << r.output;
    return nlohmann::json::parse(slurp(stats)).at("page_faults").get<uint64_t>();
  };
  // The padding saves faults on glibc's huge-page heap, the one `glint` asks for (app/huge_pages);
  // pinned here so that a GLIBC_TUNABLES of the caller's does not change what is compared.
  std::string thp;
  std::getline(std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled"), thp);
  if (thp.empty() || thp.find("[never]") != std::string::npos) GTEST_SKIP() << "no transparent huge pages: glint does not ask for them";
  const uint64_t padded = faults("GLIBC_TUNABLES=glibc.malloc.hugetlb=1"),
                 unpadded = faults("GLIBC_TUNABLES=glibc.malloc.hugetlb=1:glibc.malloc.top_pad=0");
  std::cout << "page faults: " << padded << " padded, " << unpadded << " without\n";
  EXPECT_GT(padded, 0u);
  EXPECT_LT(double(padded), 0.75 * double(unpadded)) << padded << " against " << unpadded;
}

// The `glint` launcher starts the program with glibc's huge pages for malloc (app/launcher.cpp):
// it adds glibc.malloc.hugetlb=1 to the caller's GLIBC_TUNABLES, keeps a hugetlb value the caller
// chose, and the program run directly (no launcher) has none. The program reports what it started
// with in --stats.
TEST(Cli, LauncherStartsTheProgramWithHugePages) {
  std::string thp;
  std::getline(std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled"), thp);
  if (thp.empty() || thp.find("[never]") != std::string::npos) GTEST_SKIP() << "no transparent huge pages: the launcher does not ask for them";
  const std::string dir = outputPath("cli-launcher");
  fs::create_directories(dir);
  const std::string scene = sourcePath("scenes/minimal.json"), stats = dir + "/stats.json";
  auto tunables = [&](const std::string& exe, const std::string& env) {
    fs::remove(stats);
    const std::string cmd = "env " + env + " " + exe + " render " + scene + " -q -o " + dir + "/out.exr --stats " + stats + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return nlohmann::json::parse(slurp(stats)).at("glibc_tunables");
  };
  EXPECT_EQ(tunables(GLINT_EXE, "-u GLIBC_TUNABLES"), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(tunables(GLINT_EXE, "GLIBC_TUNABLES=glibc.malloc.top_pad=0"), "glibc.malloc.top_pad=0:glibc.malloc.hugetlb=1");
  EXPECT_EQ(tunables(GLINT_EXE, "GLIBC_TUNABLES=glibc.malloc.hugetlb=0"), "glibc.malloc.hugetlb=0");
  EXPECT_TRUE(tunables(GLINT_BIN, "-u GLIBC_TUNABLES").is_null());
}

TEST(Cli, AovChannels) {
  std::string out = outputPath("cli-aovs.exr");
  ASSERT_EQ(run("render " + sourcePath("scenes/film-aovs.json") + " -o " + out + " -q").code, 0);
  auto in = OIIO::ImageInput::open(out);
  ASSERT_TRUE(in);
  std::vector<std::string> names = in->spec().channelnames;
  for (const char* c : {"R", "G", "B", "Z", "N.X", "N.Y", "N.Z"})
    EXPECT_NE(std::find(names.begin(), names.end(), c), names.end()) << c;
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::FLOAT);
}

TEST(Cli, BadInputExits2AndLeavesExistingOutputUntouched) {
  std::string out = outputPath("cli-keep.exr");
  ASSERT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " -q -D film.width=16 -D film.height=16").code, 0);
  std::string before = slurp(out);
  for (const char* broken : {"syntax-error.json", "dangling-material.json", "missing-file.json", "absurd-resolution.json"}) {
    RunResult r = run("render " + sourcePath(std::string("tests/broken/") + broken) + " -o " + out);
    EXPECT_EQ(r.code, 2) << broken << ": " << r.output;
    EXPECT_NE(r.output.find(broken), std::string::npos) << r.output;
  }
  RunResult bad = run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " -D camera.fov=400");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("-D camera.fov=400"), std::string::npos) << bad.output;
  EXPECT_EQ(slurp(out), before);
}

TEST(Cli, UsageErrorsExit2) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("render").code, 2);
  EXPECT_EQ(run("frobnicate x").code, 2);
  EXPECT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o out.bmp").code, 2);
  EXPECT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o /no/such/dir/x.exr").code, 2);
  EXPECT_EQ(run("--help").code, 0);
}

TEST(Cli, ValidateReportsAndExits) {
  RunResult ok = run("validate " + sourcePath("scenes/showcase.json"));
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_NE(ok.output.find("valid"), std::string::npos);
  RunResult bad = run("validate " + sourcePath("tests/broken/unknown-key.json"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("did you mean \"fov\"?"), std::string::npos) << bad.output;
}

TEST(Cli, SceneFromModelRenders) {
  std::string scene = outputPath("scene-from.json");
  RunResult r = run("scene-from " + sourcePath("scenes/assets/suzanne/Suzanne.gltf") + " -o " + scene);
  ASSERT_EQ(r.code, 0) << r.output;
  RunResult v = run("validate " + scene);
  EXPECT_EQ(v.code, 0) << v.output;
  RunResult render = run("render " + scene + " -o " + outputPath("scene-from.exr") + " -q -D film.width=80 -D film.height=60");
  EXPECT_EQ(render.code, 0) << render.output;
  // The schema test also validates this file when present (tests/schema_test.py).
}

// A model where a scene is expected (`glint render model.gltf`, `glint validate model.glb`): the
// scene `glint scene-from` writes around it, with -D overrides applied; the same pixels as that
// scene file rendered; the model read once; --sandbox still holds for the files the model names.
TEST(Cli, ModelRendersWithoutASceneFile) {
  const fs::path dir = outputPath("model-as-scene");
  fs::create_directories(dir);
  const std::string model = sourcePath("scenes/assets/suzanne/Suzanne.gltf");
  const std::string scene = (dir / "suzanne.json").string();
  ASSERT_EQ(run("scene-from " + model + " -o " + scene).code, 0);
  const std::string size = " -q -D film.width=80 -D film.height=60";
  RunResult viaScene = run("render " + scene + " -o " + (dir / "via-scene.exr").string() + size);
  ASSERT_EQ(viaScene.code, 0) << viaScene.output;
  RunResult direct = run("render " + model + " -o " + (dir / "direct.exr").string() + size);
  ASSERT_EQ(direct.code, 0) << direct.output;
  const Image a = readExrRgb((dir / "direct.exr").string()), b = readExrRgb((dir / "via-scene.exr").string());
  ASSERT_EQ(a.width, 80);
  ASSERT_EQ(a.height, 60);
  EXPECT_EQ(a.rgb, b.rgb) << "the model rendered directly differs from its scene-from scene";
  if (a.rgb != b.rgb) writeFailureImages((dir / "direct").string(), a, b);
  RunResult v = run("validate " + model);
  EXPECT_EQ(v.code, 0) << v.output;
  EXPECT_NE(v.output.find("valid"), std::string::npos) << v.output;
  RunResult bad = run("render " + model + " -o " + (dir / "bad.exr").string() + " -D film.widht=8");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("did you mean \"width\""), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad.exr"));

  glint::GltfCache models;
  glint::ParseOptions options;
  options.models = &models;
  const glint::Scene loaded = glint::loadScene(model, options);
  EXPECT_GT(loaded.triangleCount(), 0u);
  EXPECT_EQ(models.read(), 1u) << "the model should be read once";
  EXPECT_EQ(models.reused(), 1u);

  // A model whose buffer is outside its folder: rendered, but refused under --sandbox.
  fs::create_directories(dir / "inner");
  fs::copy_file(sourcePath("scenes/assets/suzanne/Suzanne.bin"), dir / "Suzanne.bin", fs::copy_options::overwrite_existing);
  std::string text = slurp(model);
  const size_t at = text.find("\"Suzanne.bin\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, "\"../Suzanne.bin\"");
  { std::ofstream(dir / "inner" / "m.gltf") << text; }
  const std::string inner = (dir / "inner" / "m.gltf").string();
  EXPECT_EQ(run("render " + inner + " -o " + (dir / "inner.exr").string() + size).code, 0);
  RunResult sandboxed = run("render " + inner + " -o " + (dir / "sandboxed.exr").string() + size + " --sandbox");
  EXPECT_EQ(sandboxed.code, 2) << sandboxed.output;
  EXPECT_NE(sandboxed.output.find("--sandbox"), std::string::npos) << sandboxed.output;
  EXPECT_FALSE(fs::exists(dir / "sandboxed.exr"));
}

// scene-from for real use: the ground a little below the lowest point (a flat model lying on the
// ground no longer z-fights with it), a key light with a shadow map, a "$schema" that resolves
// relative to the scene, a summary of what was imported; --no-ground; the model's own camera
// (--frame to frame the bounds instead); --environment as background and fill.
TEST(Cli, SceneFromModelIsReadyToUse) {
  const fs::path dir = outputPath("scene-from-use");
  fs::create_directories(dir);
  const std::string scene = (dir / "box.json").string();
  RunResult r = run("scene-from " + sourcePath("scenes/assets/box/Box.glb") + " -o " + scene);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("material model/"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera: framing the model's bounds"), std::string::npos) << r.output;
  const nlohmann::json j = nlohmann::json::parse(slurp(scene));
  ASSERT_TRUE(j.contains("$schema"));
  EXPECT_TRUE(fs::exists(dir / j["$schema"].get<std::string>())) << j["$schema"];
  const double groundY = j["objects"][1]["transform"]["translate"][1].get<double>();
  EXPECT_LT(groundY, -0.5);            // Box.glb spans y ∈ [−0.5, 0.5]
  EXPECT_GT(groundY, -0.5 - 0.01);     // … and the ground is just under it
  bool shadowed = false;
  for (const auto& l : j["lights"]) shadowed |= l.contains("shadow") && l["shadow"]["technique"] == "shadowmap";
  EXPECT_TRUE(shadowed);
  EXPECT_EQ(run("render " + scene + " -o " + (dir / "box.exr").string() + " -q -D film.width=64 -D film.height=48").code, 0);
  ASSERT_EQ(run("scene-from " + sourcePath("scenes/assets/box/Box.glb") + " -o " + scene + " --no-ground").code, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(scene))["objects"].size(), 1u);
  r = run("scene-from " + sourcePath("scenes/assets/box/Box.glb") + " -o " + scene + " --environment " + sourcePath("scenes/assets/venice_sunset_512.exr"));
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json e = nlohmann::json::parse(slurp(scene));
  EXPECT_TRUE(fs::exists(dir / e["environment"]["file"].get<std::string>()));
  EXPECT_TRUE(e["lights"][0]["intensity"].is_array());  // the fill: the environment's mean radiance
  const std::string cameras = sourcePath("../shared/data/models/Cameras/glTF/Cameras.gltf");
  if (!fs::exists(cameras)) GTEST_SKIP() << "../shared/data is absent: skipping the model-camera case";
  ASSERT_EQ(run("scene-from " + cameras + " -o " + scene).code, 0);
  const nlohmann::json c = nlohmann::json::parse(slurp(scene));
  EXPECT_TRUE(c["camera"].contains("transform"));
  ASSERT_EQ(run("scene-from " + cameras + " -o " + scene + " --camera 1").code, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(scene))["camera"]["type"], "orthographic");
  ASSERT_EQ(run("scene-from " + cameras + " -o " + scene + " --frame").code, 0);
  EXPECT_TRUE(nlohmann::json::parse(slurp(scene))["camera"].contains("look_at"));
}

// SIGTERM and SIGINT during a long render: exit 143/130, no temporary file, the existing output
// untouched. The render is made long (a 12k² film) so that the signal arrives while it runs.
TEST(Cli, InterruptLeavesNoTemporaryAndKeepsOutput) {
  std::string dir = outputPath("interrupt");
  fs::create_directories(dir);
  std::string out = dir + "/out.exr";
  ASSERT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " -q -D film.width=16 -D film.height=16").code, 0);
  std::string before = slurp(out);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      std::string scene = sourcePath("scenes/showcase.json");
      execl(GLINT_EXE, GLINT_EXE, "render", scene.c_str(), "-o", out.c_str(), "-q", "-D", "film.width=12000", "-D", "film.height=12000",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until glint has installed its handlers (the kernel lists SIGINT and SIGTERM as caught
    // in /proc/PID/status), so the signal is not delivered during process start-up.
    for (int waited = 0; waited < 600; ++waited) {
      std::ifstream st("/proc/" + std::to_string(pid) + "/status");
      std::string line;
      unsigned long long caught = 0;
      while (std::getline(st, line))
        if (line.rfind("SigCgt:", 0) == 0) caught = std::stoull(line.substr(7), nullptr, 16);
      const unsigned long long want = (1ull << (SIGINT - 1)) | (1ull << (SIGTERM - 1)) | (1ull << (SIGHUP - 1));
      if ((caught & want) == want) break;
      usleep(20 * 1000);
    }
    usleep(300 * 1000);  // into the render (parsing the showcase takes ~20 ms)
    kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << " instead of exiting";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".glint-tmp-"), std::string::npos) << e.path();
    EXPECT_EQ(slurp(out), before);
  }
}

TEST(Cli, MaxMemoryRefusesBeforeAllocating) {
  std::string out = outputPath("cli-maxmem.exr");
  ASSERT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " -q -D film.width=16 -D film.height=16").code, 0);
  std::string before = slurp(out);
  RunResult r = run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " -D film.width=16384 -D film.height=16384 --max-memory 512M");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--max-memory"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("16384×16384"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(out), before);
  EXPECT_EQ(run("render " + sourcePath("scenes/minimal.json") + " -o " + out + " --max-memory lots").code, 2);
}

// --sandbox: absolute paths, "..", a symbolic link out of the folder, and a glTF whose own buffer
// lies outside are all refused; the same files load without --sandbox.
TEST(Cli, SandboxRefusesEscapes) {
  fs::path root = outputPath("sandbox");
  fs::remove_all(root);
  fs::create_directories(root / "inside");
  fs::copy_file(sourcePath("scenes/assets/box/Box.glb"), root / "outside.glb");
  fs::copy_file(sourcePath("scenes/assets/box/Box.glb"), root / "inside" / "box.glb");
  fs::create_symlink(root / "outside.glb", root / "inside" / "link.glb");
  // A .gltf inside whose buffer is outside.
  {
    std::ifstream in(sourcePath("../shared/data/models/Box/glTF/Box.gltf"));
    if (in) {
      std::string g((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      size_t p = g.find("Box0.bin");
      g.replace(p, 8, "../Box0.bin");
      std::ofstream(root / "inside" / "escape.gltf") << g;
      fs::copy_file(sourcePath("../shared/data/models/Box/glTF/Box0.bin"), root / "Box0.bin");
    }
  }
  auto scene = [&](const std::string& name, const std::string& file) {
    std::string path = (root / "inside" / name).string();
    std::ofstream(path) << R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + file + R"("}}]})";
    return path;
  };
  EXPECT_EQ(run("validate --sandbox " + scene("ok.json", "box.glb")).code, 0);
  for (auto [name, file] : std::vector<std::pair<std::string, std::string>>{
           {"abs.json", (root / "outside.glb").string()}, {"dotdot.json", "../outside.glb"}, {"link.json", "link.glb"}}) {
    std::string s = scene(name, file);
    RunResult r = run("validate --sandbox " + s);
    EXPECT_EQ(r.code, 2) << name << ": " << r.output;
    EXPECT_NE(r.output.find("--sandbox"), std::string::npos) << r.output;
    EXPECT_EQ(run("validate " + s).code, 0) << name << " should load without --sandbox";
  }
  if (fs::exists(root / "inside" / "escape.gltf")) {
    std::string s = scene("escape.json", "escape.gltf");
    RunResult r = run("validate --sandbox " + s);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--sandbox"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("Box0.bin\" leaves the scene's folder"), std::string::npos) << r.output;
    EXPECT_EQ(run("validate " + s).code, 0);
  }
}
