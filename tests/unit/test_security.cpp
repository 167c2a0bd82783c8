// Hostile input (docs/SECURITY.md): the attacks of R7, each as a regression test. Every run of
// the glint executable here is capped (address space, file size, time) the way the attack was
// tried, and each test states what the input would have done without its fix. Under ASan
// (.ci/run) a memory error in any of them fails the run.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "compare/image_metrics.h"
#include "core/diagnostics.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "imageio/memory_reader.h"
#include "scene/json_source.h"
#include "scene/scene_parser.h"
#include "test_helpers.h"
#include "texture/image_checks.h"
#include "texture/texture_loader.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {

constexpr uint64_t kGiB = uint64_t(1) << 30;
// What the attacks were tried under: hostile runs get this much address space (the glint process
// itself maps about 0.45 GB of libraries), so an input that would allocate gigabytes ends in a
// failed allocation (exit 1) unless Glint refuses it first (exit 2).
const GlintLimits kHostile{uint64_t(3) * kGiB / 2, 0, 60};

void writeFile(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}
std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
fs::path freshDir(const std::string& name) {
  const fs::path d = outputPath("security/" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
// A scene whose only object is the glTF `file`.
std::string gltfScene(const std::string& file) {
  return R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + file + R"("}}]})";
}
std::string textureScene(const std::string& file) {
  return R"({"glint": 1, "textures": {"t": {"type": "image", "file": ")" + file +
         R"("}}, "materials": {"m": {"diffuse": {"texture": "t"}}}, "objects": [{"shape": {"type": "sphere"}, "material": "m"}]})";
}
// A glTF with a 48-byte data-URI buffer, one bufferView and a POSITION accessor of `count` VEC3 floats.
std::string accessorGltf(uint64_t viewOffset, uint64_t viewLength, uint64_t count, bool withView = true) {
  const std::string zeros48 = "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA";  // base64 of 48 zero bytes
  return R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 48, "uri": "data:application/octet-stream;base64,)" + zeros48 +
         R"("}], "bufferViews": [{"buffer": 0, "byteOffset": )" + std::to_string(viewOffset) + R"(, "byteLength": )" + std::to_string(viewLength) +
         R"(}], "accessors": [{)" + (withView ? R"("bufferView": 0, )" : "") + R"("componentType": 5126, "count": )" + std::to_string(count) +
         R"(, "type": "VEC3"}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]})";
}
Scene loadLimited(const fs::path& scene, uint64_t maxMemory = kGiB, bool sandbox = false) {
  ParseOptions o;
  o.maxMemoryBytes = maxMemory;
  o.sandbox = sandbox;
  return loadScene(scene.string(), o);
}
// InputError's text, or "" when loading succeeded.
std::string loadError(const fs::path& scene, uint64_t maxMemory = kGiB, bool sandbox = false) {
  try {
    (void)loadLimited(scene, maxMemory, sandbox);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}
bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

// ---------------------------------------------------------------- memory safety

// A bufferView offset of 2⁶⁴ − (12N − 48) made "offset + length" wrap to 48: the old check passed
// and N vertices were read from before the buffer (heap contents rendered as triangles; a
// segfault for N = 2·10⁸). Every sum and product is now checked.
TEST(Security, GltfOffsetsThatWrapAroundAreRefused) {
  const fs::path dir = freshDir("wrap");
  for (uint64_t n : {uint64_t(2000000), uint64_t(200000000)}) {
    SCOPED_TRACE(n);
    writeFile(dir / "m.gltf", accessorGltf(~uint64_t(0) - (12 * n - 48) + 1, 12 * n, n));
    writeFile(dir / "s.json", gltfScene("m.gltf"));
    const std::string e = loadError(dir / "s.json");
    EXPECT_TRUE(contains(e, "runs past the end of buffer 0")) << e;
  }
  // The accessor's own offset added to the view's, and (count − 1) × stride, overflowing.
  writeFile(dir / "m.gltf", accessorGltf(0, 48, uint64_t(1) << 62));
  EXPECT_TRUE(contains(loadError(dir / "s.json"), "reads past the end of bufferView 0")) << loadError(dir / "s.json");
}

// The GLB container: tinygltf 2.7 accepts a BIN chunk whose length leaves no room for its own
// 8-byte header and then reads 8 bytes past the end of the file (ASan: heap-buffer-overflow).
TEST(Security, GlbChunksMustFitTheFile) {
  const fs::path dir = freshDir("glb");
  const std::string json = R"({"asset":{"version":"2.0"}})";
  std::string padded = json + std::string((4 - json.size() % 4) % 4, ' ');
  auto le = [](uint32_t v) { return std::string{char(v & 255), char(v >> 8 & 255), char(v >> 16 & 255), char(v >> 24)}; };
  const uint32_t binLength = 8;
  const uint32_t total = uint32_t(12 + 8 + padded.size() + binLength);  // the BIN chunk's header not counted: 8 bytes short
  std::string glb = "glTF" + le(2) + le(total) + le(uint32_t(padded.size())) + le(0x4E4F534A) + padded + le(binLength) + le(0x004E4942);
  glb.resize(total, '\0');
  writeFile(dir / "m.glb", glb);
  writeFile(dir / "s.json", gltfScene("m.glb"));
  const std::string e = loadError(dir / "s.json");
  EXPECT_TRUE(contains(e, "not a valid .glb file: the BIN chunk of 8 bytes runs past the declared length")) << e;
}

// 20 000 nested '[' in a glTF's extras overflowed tinygltf's recursive conversion (SIGSEGV); a
// scene file nested 30 000 deep took 2.9 GB (a path string per level per value), 10⁵ levels ran
// out of memory. Both are refused at the first level past 512, with its line and column.
TEST(Security, DeepJsonNestingIsRefused) {
  const fs::path dir = freshDir("nesting");
  writeFile(dir / "m.gltf", R"({"asset": {"version": "2.0"}, "extras": )" + std::string(20000, '[') + std::string(20000, ']') + "}");
  writeFile(dir / "s.json", gltfScene("m.gltf"));
  std::string e = loadError(dir / "s.json");
  EXPECT_TRUE(contains(e, "m.gltf:1:552: the JSON is nested more than 512 levels deep")) << e;
  for (int depth : {30000, 100000}) {
    writeFile(dir / "deep.json", "{\"glint\": 1, \"description\": \"\", \"x\": " + std::string(size_t(depth), '[') + std::string(size_t(depth), ']') + "}");
    GlintRun r = runGlint({"validate", (dir / "deep.json").string()}, kHostile);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "deep.json:1:549: the document is nested more than 512 levels deep")) << r.output;
  }
}

// ---------------------------------------------------------------- sandbox and files

// --sandbox once checked a path and then opened it by name: a link swapped in between let an
// outside file in (3 runs of 10). Now the open itself is beneath the folder, and what was opened
// is what is read: a thread flipping a link between an inside and an outside target never gets
// the outside bytes read, and a link changed after the open does not change what is read.
TEST(Security, SandboxOpensOnceAndReadsWhatItOpened) {
  const fs::path root = freshDir("race");
  writeFile(root / "inside" / "real.txt", "inside");
  writeFile(root / "secret.txt", "SECRET");
  const Sandbox sandbox((root / "inside").string());
  const fs::path link = root / "inside" / "tex.txt";
  fs::create_symlink("real.txt", link);
  {
    InputFile f = InputFile::open(link.string(), &sandbox, {});
    fs::remove(link);
    fs::create_symlink("../secret.txt", link);
    const auto bytes = f.readAll(1000, {});
    EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "inside");
    EXPECT_THROW(InputFile::open(link.string(), &sandbox, {}), InputError);  // the link leads out now
  }
  fs::remove(link);
  fs::create_symlink("real.txt", link);
  std::atomic<bool> stop{false};
  std::thread flipper([&] {
    const fs::path tmp = root / "inside" / "flip.tmp";
    for (int i = 0; !stop; ++i) {
      std::error_code ec;
      fs::remove(tmp, ec);
      fs::create_symlink(i % 2 ? "../secret.txt" : "real.txt", tmp, ec);
      fs::rename(tmp, link, ec);  // atomic replace: the link always exists, pointing in or out
    }
  });
  // At least 3000 opens, and on until both outcomes were seen (the flipper may start late on a
  // loaded machine), for at most 20 s.
  int inside = 0, refused = 0;
  const auto giveUp = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (int i = 0; i < 3000 || ((inside == 0 || refused == 0) && std::chrono::steady_clock::now() < giveUp); ++i) {
    OpenFailure failure;
    std::string message;
    InputFile f = InputFile::tryOpen(link.string(), &sandbox, failure, message);
    if (failure == OpenFailure::OutsideSandbox) { ++refused; continue; }
    ASSERT_EQ(failure, OpenFailure::None) << message;
    const auto bytes = f.readAll(1000, {});
    ASSERT_EQ(std::string(bytes.begin(), bytes.end()), "inside");
    ++inside;
  }
  stop = true;
  flipper.join();
  EXPECT_GT(inside, 0);
  EXPECT_GT(refused, 0);
}

// A glTF's image URIs ("../outside/secret.png", "/etc/passwd") were opened under --sandbox with
// only a "File not found" warning; they are refused like every other reference.
TEST(Security, GltfImageUrisLeavingTheSandboxAreErrors) {
  const fs::path root = freshDir("gltf-uri");
  writeFile(root / "outside" / "secret.png", readFile(sourcePath("scenes/assets/multiuv/uv0.png")));
  for (const std::string uri : {"../outside/secret.png", "/etc/passwd", "%2E%2E/outside/secret.png"}) {
    SCOPED_TRACE(uri);
    std::string g = accessorGltf(0, 48, 3);
    g.insert(g.size() - 1, R"(, "images": [{"uri": ")" + uri + R"("}], "textures": [{"source": 0}], "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])");
    writeFile(root / "scene" / "m.gltf", g);
    writeFile(root / "scene" / "s.json", gltfScene("m.gltf"));
    const std::string e = loadError(root / "scene" / "s.json", kGiB, true);
    EXPECT_TRUE(contains(e, "--sandbox")) << e;
    EXPECT_EQ(loadError(root / "scene" / "s.json", kGiB, false), "");  // without --sandbox: a warning, the geometry loads
  }
}

// The temporary output was ".NAME.glint-tmp-PID.ext", opened with O_CREAT | O_TRUNC: a symbolic
// link planted at that name (the pid is known to whoever starts glint) made Glint overwrite its
// target. The child below plants exactly that link, with its own pid, and then becomes glint.
TEST(Security, PlantedLinksAtTemporaryNamesAreNotFollowed) {
  const fs::path dir = freshDir("planted");
  const fs::path victim = dir / "victim.txt", out = dir / "out.exr";
  writeFile(victim, "precious");
  GlintRun r = runGlint({"render", sourcePath("scenes/minimal.json"), "-o", out.string(), "-q", "-D", "film.width=8", "-D", "film.height=8"}, {},
                        [&] {
                          const std::string name = (dir / (".out.glint-tmp-" + std::to_string(getpid()) + ".exr")).string();
                          (void)symlink(victim.c_str(), name.c_str());
                        });
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(readFile(victim), "precious");
  EXPECT_FALSE(fs::is_symlink(out));
  // A link planted at the output's own name is replaced, never written through.
  fs::remove(out);
  fs::create_symlink(victim, out);
  r = runGlint({"render", sourcePath("scenes/minimal.json"), "-o", out.string(), "-q", "-D", "film.width=8", "-D", "film.height=8"});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(readFile(victim), "precious");
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(out)));
}

// `render s.json -o o.exr --stats s.json` overwrote the scene with statistics, and a scene named
// s.exr rendered to -o s.exr overwrote itself. Outputs are checked against every input by device
// and inode (so links count) and against each other, before anything is rendered.
TEST(Security, OutputsNeverOverwriteInputs) {
  const fs::path dir = freshDir("over-inputs");
  const std::string scene = readFile(sourcePath("scenes/minimal.json"));
  writeFile(dir / "s.json", scene);
  writeFile(dir / "s.exr", scene);
  fs::create_hard_link(dir / "s.json", dir / "hard.exr");
  fs::create_symlink(dir / "s.json", dir / "soft.json");
  const std::string s = (dir / "s.json").string(), o = (dir / "o.exr").string();
  struct Case { std::vector<std::string> args; std::string says; };
  const std::vector<Case> cases = {
      {{"render", s, "-o", o, "--stats", s}, "the statistics file (--stats)"},
      {{"render", (dir / "s.exr").string(), "-o", (dir / "s.exr").string()}, "the output (-o)"},
      {{"render", s, "-o", (dir / "hard.exr").string()}, "the output (-o)"},
      {{"render", s, "-o", o, "--stats", (dir / "soft.json").string()}, "the statistics file (--stats)"},
  };
  for (const Case& c : cases) {
    GlintRun r = runGlint(c.args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, c.says) && contains(r.output, "is the same file as the input")) << r.output;
  }
  EXPECT_EQ(readFile(dir / "s.json"), scene);
  EXPECT_EQ(readFile(dir / "s.exr"), scene);
  // Two outputs that are one file: a preview that is a link to the output.
  writeFile(dir / "o.exr", "old");
  fs::create_symlink(dir / "o.exr", dir / "p.png");
  GlintRun r = runGlint({"render", s, "-o", o, "--preview", (dir / "p.png").string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "is the same file as the output (-o)")) << r.output;
  // diff's heatmap over one of the images it compares.
  const std::string png = (dir / "img.png").string();
  fs::copy_file(sourcePath("scenes/assets/multiuv/uv0.png"), png);
  r = runGlint({"diff", png, png, "--heatmap", png});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(readFile(png), readFile(sourcePath("scenes/assets/multiuv/uv0.png")));
}

// On a full file system a good preview was replaced by a truncated one and glint exited 0: no
// write was checked. RLIMIT_FSIZE makes every write past the limit fail (EFBIG), like a full disk.
// Every output then fails with exit 1, the old file intact and no temporary left behind.
TEST(Security, FailedWritesExit1AndKeepTheOldFile) {
  const fs::path dir = freshDir("full-disk");
  const std::string minimal = sourcePath("scenes/minimal.json");
  auto check = [&](const std::vector<std::string>& args, const fs::path& kept, uint64_t limit) {
    SCOPED_TRACE(kept.filename().string());
    writeFile(kept, "old contents");
    GlintRun r = runGlint(args, GlintLimits{0, limit, 120});
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_TRUE(contains(r.output, "File too large")) << r.output;
    EXPECT_EQ(readFile(kept), "old contents");
    for (const auto& e : fs::recursive_directory_iterator(dir)) EXPECT_FALSE(contains(e.path().filename().string(), "glint-tmp")) << e.path();
  };
  const std::vector<std::string> big = {"-D", "film.width=256", "-D", "film.height=256", "-q"};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) { a.insert(a.end(), b.begin(), b.end()); return a; };
  check(with({"render", minimal, "-o", (dir / "out.exr").string()}, big), dir / "out.exr", 4096);
  // A 1×1 render's EXR fits in 1 KB (about 670 bytes); its statistics (about 1.7 KB) do not.
  const std::vector<std::string> tiny = {"-D", "film.width=1", "-D", "film.height=1", "-q"};
  check(with({"render", minimal, "-o", (dir / "tiny.exr").string(), "--stats", (dir / "stats.json").string()}, tiny), dir / "stats.json", 1024);
  const std::string png = sourcePath("scenes/assets/multiuv/uv0.png");
  check({"diff", png, sourcePath("scenes/assets/multiuv/uv1.png"), "--heatmap", (dir / "heat.png").string()}, dir / "heat.png", 4096);
  check({"scene-from", sourcePath("scenes/assets/box/Box.glb"), "-o", (dir / "box.json").string()}, dir / "box.json", 256);
  check({"envmap", "convert", sourcePath("scenes/assets/venice_sunset_512.exr"), (dir / "cube.exr").string(), "--to", "cube", "--size", "64"},
        dir / "cube.exr", 4096);
}

// A FIFO, /dev/zero or a directory named as an input hung forever (a FIFO blocks in open, OIIO's
// IFF reader spins on /dev/zero). Each input is checked on the opened descriptor and refused,
// naming what it is.
TEST(Security, SpecialFilesAreRefusedNotRead) {
  const fs::path dir = freshDir("special");
  ASSERT_EQ(mkfifo((dir / "fifo.png").c_str(), 0600), 0);
  fs::create_directories(dir / "folder.png");
  fs::create_symlink("/dev/zero", dir / "zero.png");  // a glTF URI is relative: the device is reached through a link
  std::string g = accessorGltf(0, 48, 3);
  auto scene = [&](const std::string& name, const std::string& text) {
    writeFile(dir / name, text);
    return (dir / name).string();
  };
  struct Case { std::vector<std::string> args; std::string kind; };
  std::vector<Case> cases;
  for (const auto& [file, kind] : std::vector<std::pair<std::string, std::string>>{
           {"fifo.png", "a FIFO (named pipe)"}, {"zero.png", "a character device"}, {"folder.png", "a directory"}}) {
    const std::string tag = std::to_string(cases.size());
    cases.push_back({{"validate", scene("tex" + tag + ".json", textureScene(file))}, kind});
    cases.push_back({{"validate", scene("env" + tag + ".json", R"({"glint": 1, "environment": {"file": ")" + file + R"("}})")}, kind});
    std::string buffer = g;
    buffer.replace(buffer.find("data:application"), buffer.find("\"}]", buffer.find("data:application")) - buffer.find("data:application"), file);
    writeFile(dir / ("buf" + tag + ".gltf"), buffer);
    cases.push_back({{"validate", scene("buf" + tag + ".json", gltfScene("buf" + tag + ".gltf"))}, kind});
    std::string image = g;
    image.insert(image.size() - 1, R"(, "images": [{"uri": ")" + file + R"("}], "textures": [{"source": 0}], "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])");
    writeFile(dir / ("img" + tag + ".gltf"), image);
    cases.push_back({{"validate", scene("img" + tag + ".json", gltfScene("img" + tag + ".gltf"))}, kind});
    const std::string path = file == "zero.png" ? std::string("/dev/zero") : (dir / file).string();
    cases.push_back({{"validate", path}, kind});
    cases.push_back({{"diff", path, sourcePath("scenes/assets/multiuv/uv0.png")}, kind});
    cases.push_back({{"envmap", "convert", path, (dir / "o.exr").string(), "--to", "cube"}, kind});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args[1]);
    GlintRun r = runGlint(c.args, GlintLimits{0, 0, 30});
    EXPECT_FALSE(r.timedOut);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "is " + c.kind + "; Glint reads only regular files")) << r.output;
  }
}

// ---------------------------------------------------------------- memory outside the estimate

// Each of these once allocated gigabytes from a file of kilobytes; each is refused before the
// allocation with exit 2 (under kHostile a failed allocation would be exit 1 instead).
TEST(Security, InputsThatDeclareHugeSizesAreRefusedBeforeAllocating) {
  const fs::path dir = freshDir("huge");
  struct Case { std::string name; std::string scene; std::vector<std::string> extra; std::string says; };
  std::vector<Case> cases;
  // "Did you mean" built a full edit-distance matrix: two 30 000-character names took 3.6 GB.
  const std::string longName(30000, 'a'), otherName = std::string(29999, 'a') + "b";
  cases.push_back({"names.json", R"({"glint": 1, "materials": {")" + longName + R"(": {}}, "objects": [{"shape": {"type": "sphere"}, "material": ")" +
                                     otherName + R"("}]})", {}, "unknown material"});
  // An accessor's count was allocated before its bounds were checked (3.6 GB for count 3·10⁸).
  writeFile(dir / "count.gltf", accessorGltf(0, 48, 300000000));
  cases.push_back({"count.json", gltfScene("count.gltf"), {}, "reads past the end of bufferView 0"});
  // An accessor without a bufferView is count zeros: 1.2 GB from a 500-byte file.
  writeFile(dir / "zeros.gltf", accessorGltf(0, 48, 100000000, false));
  cases.push_back({"zeros.json", gltfScene("zeros.gltf"), {"--max-memory", "512M"}, "--max-memory"});
  // A node DAG, each node listing its child twice: 2⁴⁰ instances in 1 KB.
  std::string nodes;
  for (int i = 0; i < 40; ++i) nodes += "{\"children\": [" + std::to_string(i + 1) + ", " + std::to_string(i + 1) + "]}, ";
  std::string dag = accessorGltf(0, 48, 3);
  dag.replace(dag.find(R"("nodes": [{"mesh": 0}])"), 22, "\"nodes\": [" + nodes + "{\"mesh\": 0}]");
  writeFile(dir / "dag.gltf", dag);
  cases.push_back({"dag.json", gltfScene("dag.gltf"), {}, "instances (nodes shared by several parents"});
  // tinygltf's own structs: a material is 2 144 bytes, from the three bytes "{}," of JSON (a 9 MB
  // file of nodes took 3.3 GB and 30 s); arrays past 2²⁰ elements are refused, the rest charged.
  auto manyEmpty = [](const std::string& key, size_t n) {
    std::string g = R"({"asset": {"version": "2.0"}, ")" + key + R"(": [)";
    for (size_t i = 0; i < n; ++i) g += i ? ",{}" : "{}";
    return g + "]}";
  };
  writeFile(dir / "nodes.gltf", manyEmpty("nodes", (size_t(1) << 20) + 1));
  cases.push_back({"nodes.json", gltfScene("nodes.gltf"), {}, "its \"nodes\" array has more than 1048576 elements"});
  writeFile(dir / "materials.gltf", manyEmpty("materials", 200000));
  cases.push_back({"materials.json", gltfScene("materials.gltf"), {"--max-memory", "512M"}, "the parsed model (600045 bytes of JSON) needs"});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    writeFile(dir / c.name, c.scene);
    std::vector<std::string> args{"validate", (dir / c.name).string()};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    GlintRun r = runGlint(args, kHostile);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, c.says)) << r.output;
  }
}

namespace {
// A PNG of the given header whose IDAT holds `idatBytes` bytes (not valid deflate: the tests
// need it refused before any decoding), CRCs right.
std::string pngWithHeader(uint32_t width, uint32_t height, size_t idatBytes) {
  auto be = [](uint32_t v) { return std::string{char(v >> 24), char(v >> 16 & 255), char(v >> 8 & 255), char(v & 255)}; };
  auto chunk = [&](const std::string& type, const std::string& data) {
    const std::string body = type + data;
    return be(uint32_t(data.size())) + body + be(uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
  };
  const std::string ihdr = be(width) + be(height) + std::string{8, 2, 0, 0, 0};  // 8-bit RGB
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", std::string(idatBytes, 'x')) + chunk("IEND", "");
}
// A real 16×16 JPEG, its frame header then patched to declare width × height.
std::string forgedJpeg(const fs::path& dir, uint16_t width, uint16_t height) {
  const std::string path = (dir / "small.jpg").string();
  auto out = OIIO::ImageOutput::create(path);
  OIIO::ImageSpec spec(16, 16, 3, OIIO::TypeDesc::UINT8);
  std::vector<unsigned char> px(16 * 16 * 3, 128);
  EXPECT_TRUE(out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close());
  std::string j = readFile(path);
  const size_t sof = j.find("\xFF\xC0");
  j[sof + 5] = char(height >> 8), j[sof + 6] = char(height & 255), j[sof + 7] = char(width >> 8), j[sof + 8] = char(width & 255);
  return j;
}
}  // namespace

// Decoded images were not in the memory estimate: a 2.6 MB PNG declaring 30000² rendered with
// --max-memory 1G at 3.6 GB. Its header's size (with mips) is charged before decoding. A 1.3 KB
// JPEG declaring 65500² "decoded" to gigabytes of grey with no error: a JPEG or PNG whose data
// cannot hold what its header declares, or that is cut short, is an error; so is a Radiance file
// (a 1.8 KB one declaring 16000² took 3 GB and 5.8 s to be refused).
TEST(Security, ImagesAreChargedFromTheirHeadersAndForgeriesRefused) {
  const fs::path dir = freshDir("bombs");
  writeFile(dir / "bomb.png", pngWithHeader(30000, 30000, 2700000));  // enough data for 30000² at deflate's best ratio
  writeFile(dir / "forged.png", pngWithHeader(30000, 30000, 1000));
  writeFile(dir / "forged.jpg", forgedJpeg(dir, 65500, 65500));
  // The same behind an APP0 of length 0, which libjpeg reads on from: so does the check.
  writeFile(dir / "forged-behind-empty-app0.jpg", std::string("\xFF\xD8\xFF\xE0\x00\x00", 6) + forgedJpeg(dir, 65500, 65500).substr(2));
  std::string truncated = forgedJpeg(dir, 16, 16);
  truncated.resize(truncated.size() - 40);
  writeFile(dir / "truncated.jpg", truncated);
  fs::copy_file(sourcePath("tests/data/fuzz/image-hdr-forged-16000x16000.hdr"), dir / "forged.hdr", fs::copy_options::overwrite_existing);
  struct Case { std::string file; std::vector<std::string> extra; std::string says; };
  for (const Case& c : std::vector<Case>{{"bomb.png", {"--max-memory", "1G"}, "30000×30000, 3 channels, decoded with its mip levels) needs 3.35 GiB"},
                                        {"forged.png", {}, "more than its 1000 bytes of compressed data can hold"},
                                        {"forged.jpg", {}, "declares 65500×65500 pixels, but it holds only"},
                                        {"forged-behind-empty-app0.jpg", {}, "declares 65500×65500 pixels, but it holds only"},
                                        {"truncated.jpg", {}, "a truncated file"},
                                        // 1.8 KB declaring 16000²: refused before 3 GB were zero-filled for it
                                        {"forged.hdr", {}, "not a valid Radiance image: its header declares 16000×16000 pixels, but it holds only 1782 bytes"}}) {
    SCOPED_TRACE(c.file);
    writeFile(dir / (c.file + ".json"), textureScene(c.file));
    std::vector<std::string> args{"validate", (dir / (c.file + ".json")).string()};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    GlintRun r = runGlint(args, kHostile);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, c.says)) << r.output;
    EXPECT_FALSE(contains(r.output, "libpng error")) << r.output;
  }
  // The real 16×16 JPEG passes the same checks.
  writeFile(dir / "fine.jpg", forgedJpeg(dir, 16, 16));
  writeFile(dir / "fine.json", textureScene("fine.jpg"));
  GlintRun r = runGlint({"validate", (dir / "fine.json").string()}, kHostile);
  EXPECT_EQ(r.code, 0) << r.output;
}

// compare built the whole cartesian product (10⁴ × 10⁴: 5.9 GB), diff and envmap convert had no
// limit: every command counts first and applies --max-memory.
TEST(Security, EveryCommandAppliesTheMemoryLimit) {
  const fs::path dir = freshDir("commands");
  std::string values;
  for (int i = 0; i < 10000; ++i) {  // appended piece by piece: GCC 12's false -Wrestrict (bug 105329)
    if (i) values += ',';
    values += std::to_string(i % 7 + 1);
  }
  GlintRun r = runGlint({"compare", sourcePath("scenes/minimal.json"), "-o", (dir / "out").string(), "--vary", "film.width=" + values, "--vary",
                         "film.height=" + values},
                        kHostile);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "the sweep is 100000000 variants")) << r.output;
  const std::string png = sourcePath("scenes/assets/multiuv/uv0.png");
  r = runGlint({"diff", png, png, "--max-memory", "1M"}, kHostile);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--max-memory")) << r.output;
  r = runGlint({"envmap", "convert", sourcePath("scenes/assets/venice_sunset_512.exr"), (dir / "h.exr").string(), "--to", "healpix", "--size", "8192",
                "--max-memory", "1G"},
               kHostile);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "the healpix 8192×98304 output needs")) << r.output;
}

// Every std::bad_alloc said "render failed: out of memory", from validate and diff too. Now the
// command and the phase are named: here diff, told it may use 100 GB, runs out of address space.
TEST(Security, OutOfMemoryNamesTheCommandAndPhase) {
#ifdef GLINT_SANITIZED
  GTEST_SKIP() << "needs an address-space limit, which AddressSanitizer's shadow memory does not allow (the Release run checks it)";
#endif
  const fs::path dir = freshDir("oom");
  const std::string a = (dir / "a.exr").string();
  {
    auto out = OIIO::ImageOutput::create(a);
    OIIO::ImageSpec spec(4096, 4096, 3, OIIO::TypeDesc::HALF);
    spec.attribute("compression", "zip");
    std::vector<float> row(4096 * 3, 0.25f);
    ASSERT_TRUE(out->open(a, spec));
    for (int y = 0; y < 4096; ++y) ASSERT_TRUE(out->write_scanline(y, 0, OIIO::TypeDesc::FLOAT, row.data()));
    ASSERT_TRUE(out->close());
  }
  GlintRun r = runGlint({"diff", a, a, "--max-memory", "100G"}, GlintLimits{kGiB, 0, 120});
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "diff failed: out of memory while ")) << r.output;
}

// ---------------------------------------------------------------- correctness and messages

// diff of an all-NaN (or all-Inf) image against black reported RMSE 0, PSNR 999, SSIM 1.
TEST(Security, NonFinitePixelsAreCountedAndMakeImagesDiffer) {
  RgbImage black{16, 16, std::vector<float>(16 * 16 * 3, 0.0f)};
  for (float bad : {std::nanf(""), std::numeric_limits<float>::infinity()}) {
    RgbImage test{16, 16, std::vector<float>(16 * 16 * 3, bad)};
    ImageErrors e = compareImages(test, black, 0.05);
    EXPECT_EQ(e.nonFiniteTest, 256u);
    EXPECT_EQ(e.nonFiniteReference, 0u);
    EXPECT_EQ(e.nonFiniteMismatch, 256u);
    EXPECT_LT(e.psnr, 1.0);
    EXPECT_EQ(e.percentAbove, 100.0);
    EXPECT_LT(e.ssim, 0.01);
    EXPECT_GT(e.flip, 0.5);
  }
  RgbImage nan{16, 16, std::vector<float>(16 * 16 * 3, std::nanf(""))};
  ImageErrors same = compareImages(nan, nan, 0.05);  // the same NaN in both: they agree
  EXPECT_EQ(same.nonFiniteMismatch, 0u);
  EXPECT_EQ(same.psnr, 999.0);
}

// Control characters in keys and -D values, NUL bytes, -D errors placed in the file, a folder
// as the scene, libpng's doubled messages, malformed -D paths, wrong types and required glTF
// extensions: each gets a clear, escaped, correctly placed error.
TEST(Security, MessagesAreEscapedAndPlaced) {
  const fs::path dir = freshDir("messages");
  auto validate = [&](const std::string& name, const std::string& text, std::vector<std::string> extra = {}) {
    writeFile(dir / name, text);
    std::vector<std::string> args{"validate", (dir / name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return runGlint(args);
  };
  GlintRun r = validate("nulkey.json", "{\"glint\": 1, \"ab\\u0000cd\\u001b[31m\": 1}");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "unknown key \"ab\\x00cd\\x1B[31m\" in the scene")) << r.output;
  EXPECT_FALSE(contains(r.output, "\x1b")) << r.output;
  r = validate("esc.json", R"({"glint": 1})", {"-D", "lights.k\x07" "ey.intensity=1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(contains(r.output, "\x07")) << r.output;
  EXPECT_TRUE(contains(r.output, "-D lights.k\\x07ey.intensity=1")) << r.output;  // blamed on the -D, not on the file's 1:1
  r = validate("nul.json", std::string("{\"glint\": 1}\0{\"x\": 1}", 22));
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "nul.json:1:13: the file contains a NUL byte")) << r.output;
  r = runGlint({"validate", dir.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "is a directory; Glint reads only regular files")) << r.output;
  writeFile(dir / "cut.png", readFile(sourcePath("scenes/assets/multiuv/uv0.png")).substr(0, 100));
  r = validate("cut.json", textureScene("cut.png"));
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(contains(r.output, "libpng error")) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  r = validate("dot.json", R"({"glint": 1})", {"-D", ".film.width=0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "malformed key path: it starts with '.'")) << r.output;
  r = validate("description.json", R"({"glint": 1, "description": 5})");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "at description: expected a string")) << r.output;
  std::string draco = accessorGltf(0, 48, 3);
  draco.insert(draco.size() - 1, R"(, "extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"])");
  writeFile(dir / "draco.gltf", draco);
  r = validate("draco.json", gltfScene("draco.gltf"));
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "extensionsRequired[0] is \"KHR_draco_mesh_compression\", which Glint does not implement")) << r.output;
}

// Every hostile input found or made for R7 is kept in tests/data/fuzz/ (and seeds the fuzzers,
// scripts/fuzz): replayed here in-process under a 1 GiB budget, each is refused with an
// InputError (never a crash, an allocation past the budget or another exception); the benign ones
// load: a small JPEG seed, a PNG with bytes after its zlib stream, and a DAG of 2^60 paths through empty nodes beside one mesh (it once
// walked every path: only subtrees that place something are walked now, or this would not end).
TEST(Security, HostileCorpusIsRefusedCleanly) {
  size_t replayed = 0;
  for (const auto& e : fs::directory_iterator(sourcePath("tests/data/fuzz"))) {
    const std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    // image-png-bytes-after-stream: libpng decodes it (bytes after the zlib stream are a warning); the
    // plain-PNG fast path (texture/png_rows) must leave it to libpng, and does.
    const bool benign = name == "image-jpeg-small.jpg" || name == "gltf-image-bufferview-overflow.glb" || name == "gltf-node-dag-of-empty-nodes.gltf" ||
                        name == "image-png-bytes-after-stream.png";
    std::string error;
    try {
      if (name.rfind("image-", 0) == 0) {
        MemoryBudget budget(kGiB);
        const auto bytes = InputFile::open(e.path().string(), nullptr, {}).readAll(kGiB, {});
        (void)decodeTextureImage(bytes, e.path().extension().string(), name, ColorSpaceRequest::Auto, true, {}, LoadContext{nullptr, &budget, nullptr});
      } else if (name.rfind("gltf-", 0) == 0) {
        // Beside a scene of its own, loaded with --sandbox (some of them attack the sandbox).
        const fs::path dir = outputPath("security/corpus");
        fs::create_directories(dir);
        fs::copy_file(e.path(), dir / name, fs::copy_options::overwrite_existing);
        writeFile(dir / (name + ".json"), gltfScene(name));
        (void)loadLimited(dir / (name + ".json"), kGiB, true);
      } else if (name.rfind("scene-", 0) == 0) {
        (void)loadLimited(e.path(), kGiB, false);
      } else {
        continue;  // overrides-*: replayed by Parser.OverrideFuzzFindingsFailCleanly; seed-*: valid fuzz seeds
      }
    } catch (const InputError& err) {
      error = err.what();
    }
    ++replayed;
    if (benign) continue;
    EXPECT_NE(error, "") << "a hostile input was accepted";
  }
  EXPECT_GE(replayed, 20u);
}

// The module's readers read encoded bytes through BoundedMemReader, never outside them: OpenImageIO
// 2.4's IOMemReader wraps `size + offset` (a negative offset, or a size near 2^64 from a negative
// count, passes its check), and its OpenEXR reader seeks wherever a hostile offset table says
// (tests/data/fuzz/image-exr-oiio-reads-before-its-buffer.exr, replayed above under ASan).
TEST(Security, ModuleMemoryReaderStaysInsideItsBytes) {
  const std::vector<unsigned char> bytes{1, 2, 3, 4, 5, 6, 7, 8};
  BoundedMemReader reader(bytes.data(), bytes.size());
  std::vector<unsigned char> out(16, 0xEE);
  EXPECT_EQ(reader.pread(out.data(), 4, -1), 0u);  // before the start
  EXPECT_EQ(reader.pread(out.data(), 4, int64_t(-1) << 62), 0u);
  EXPECT_EQ(reader.pread(out.data(), 4, 8), 0u);  // at and past the end
  EXPECT_EQ(reader.pread(out.data(), 4, 1000), 0u);
  EXPECT_EQ(out, std::vector<unsigned char>(16, 0xEE)) << "nothing copied by a read outside";
  EXPECT_EQ(reader.pread(out.data(), size_t(-4), 6), 2u);  // size + offset wraps to 2: clamped to what is left
  EXPECT_EQ(out[0], 7);
  EXPECT_EQ(out[1], 8);
  EXPECT_EQ(out[2], 0xEE);
  // read() goes through pread from the position a seek left, wherever that is.
  reader.seek(-3);
  EXPECT_EQ(reader.read(out.data(), 4), 0u);
  reader.seek(5);
  EXPECT_EQ(reader.read(out.data(), size_t(-1)), 3u);
  EXPECT_EQ(out[0], 6);
  EXPECT_EQ(reader.tell(), 8);
  EXPECT_EQ(reader.read(out.data(), 4), 0u);
  EXPECT_STREQ(reader.proxytype(), "memreader");  // readers that read the buffer in place still do
}

// JPEG metadata never reaches OpenImageIO's parsers (a fuzzed APP13 overflowed the heap in
// decode_iptc_iim: tests/data/fuzz/image-jpeg-app13-iptc-overflows.jpg, replayed above under
// ASan): APP1, APP12 and APP13 are dropped, every other segment, stray byte and the scan kept.
TEST(Security, JpegMetadataIsDroppedBeforeDecoding) {
  auto segment = [](uint8_t marker, std::vector<unsigned char> payload) {
    std::vector<unsigned char> s{0xFF, marker, uint8_t((payload.size() + 2) >> 8), uint8_t(payload.size() + 2)};
    for (unsigned char c : payload) s.push_back(c);  // (insert draws a false -Warray-bounds from GCC 12)
    return s;
  };
  std::vector<unsigned char> in{0xFF, 0xD8}, want{0xFF, 0xD8};
  for (const auto& [marker, keep] : std::vector<std::pair<uint8_t, bool>>{{0xE0, true}, {0xE1, false}, {0xE2, true}, {0xED, false}, {0xEC, false}, {0xEE, true}, {0xDB, true}}) {
    const auto s = segment(marker, {1, 2, 3, marker});
    in.insert(in.end(), s.begin(), s.end());
    if (keep) want.insert(want.end(), s.begin(), s.end());
  }
  in.push_back(0x42);  // a stray byte, which libjpeg skips
  want.push_back(0x42);
  const std::vector<unsigned char> scan{0xFF, 0xDA, 0x00, 0x03, 0x01, 0x10, 0xFF, 0x00, 0xFF, 0xED, 0xFF, 0xD9};  // an 0xFFED inside the scan stays
  in.insert(in.end(), scan.begin(), scan.end());
  want.insert(want.end(), scan.begin(), scan.end());
  EXPECT_EQ(jpegWithoutMetadata(in), want);
  // The APP13 libjpeg finds behind 0xFF fill bytes, a stuffed FF00, TEM and RSTn markers, stray
  // bytes (tests/data/fuzz/image-jpeg-app13-behind-fill-bytes.jpg: fill bytes let it through once),
  // or an APPn, COM or DNL segment whose length is under 2, which libjpeg reads as empty
  // (tests/data/fuzz/image-jpeg-app13-behind-app0-of-length-0.jpg).
  for (const std::vector<unsigned char>& before : std::vector<std::vector<unsigned char>>{
           {0xFF, 0xFF, 0xFF}, {0xFF, 0x00}, {0xFF, 0x01}, {0xFF, 0xD0}, {0xFF, 0xD7}, {0x17, 0x42},
           {0xFF, 0xE0, 0x00, 0x00}, {0xFF, 0xEF, 0x00, 0x01}, {0xFF, 0xFE, 0x00, 0x00}, {0xFF, 0xDC, 0x00, 0x01}}) {
    std::vector<unsigned char> hidden{0xFF, 0xD8}, kept{0xFF, 0xD8};
    const auto app0 = segment(0xE0, {7, 0, 0, 7}), app13 = segment(0xED, {'8', 'B', 'I', 'M'}), dqt = segment(0xDB, {9, 0, 0, 9});
    for (auto* v : {&hidden, &kept}) v->insert(v->end(), app0.begin(), app0.end());
    for (auto* v : {&hidden, &kept}) v->insert(v->end(), before.begin(), before.end());
    hidden.insert(hidden.end(), app13.begin(), app13.end());
    for (auto* v : {&hidden, &kept}) v->insert(v->end(), dqt.begin(), dqt.end());
    for (auto* v : {&hidden, &kept}) v->insert(v->end(), scan.begin(), scan.end());
    EXPECT_EQ(jpegWithoutMetadata(hidden), kept) << "APP13 behind the bytes " << testing::PrintToString(before);
  }
  // Not a JPEG, or segments that do not parse: unchanged.
  const std::vector<unsigned char> png{0x89, 'P', 'N', 'G'};
  EXPECT_EQ(jpegWithoutMetadata(png), png);
  const std::vector<unsigned char> cut{0xFF, 0xD8, 0xFF, 0xE1, 0x40, 0x00, 1, 2};
  EXPECT_EQ(jpegWithoutMetadata(cut), cut);
  // A table segment of length 0 is an error to libjpeg (get_dqt): its parse ends there, and so
  // does the walk.
  const std::vector<unsigned char> badTable{0xFF, 0xD8, 0xFF, 0xDB, 0x00, 0x00, 0xFF, 0xED, 0x00, 0x04, '8', 'B'};
  EXPECT_EQ(jpegWithoutMetadata(badTable), badTable);
}

// The same hostile JPEG under other names, through every command that reads images: as a texture
// named .tga (OpenImageIO tries its JPEG reader on what the TGA reader refuses), as an image to
// `glint diff` named .png, as a tile to `glint merge`. Each ends in a located error or a render,
// never in OpenImageIO's IPTC parser: under ASan (CI) a run that gets there aborts.
TEST(Security, HostileJpegUnderAnyNameNeverReachesTheMetadataParsers) {
  const fs::path d = freshDir("hostile-jpeg-names");
  const fs::path hostile = sourcePath("tests/data/fuzz/image-jpeg-app13-behind-fill-bytes.jpg");
  for (const char* name : {"tex.tga", "tex.png", "tex.jpg", "tex.exr"}) fs::copy_file(hostile, d / name);
  for (const char* name : {"tex.tga", "tex.png", "tex.jpg"}) {
    const fs::path scene = d / (std::string(name) + ".json");
    std::ofstream(scene) << R"({"glint": 1, "film": {"width": 16, "height": 16}, "textures": {"t": {"type": "image", "file": ")" << name
                         << R"("}}, "materials": {"m": {"diffuse": {"texture": "t"}}}, "objects": [{"shape": {"type": "plane"}, "material": "m"}],
      "camera": {"look_at": {"eye": [0, 2, 2], "target": [0, 0, 0]}}, "lights": [{"type": "ambient"}]})";
    const GlintRun r = runGlint({"render", scene.string(), "-o", (d / (std::string(name) + ".exr")).string(), "-q"});
    EXPECT_TRUE(r.code == 0 || r.code == 2) << name << ": " << r.output;
  }
  const GlintRun diff = runGlint({"diff", (d / "tex.png").string(), (d / "tex.jpg").string()});
  EXPECT_TRUE(diff.code == 0 || diff.code == 2) << diff.output;
  const GlintRun merge = runGlint({"merge", (d / "tex.exr").string(), "-o", (d / "merged.exr").string()});
  EXPECT_EQ(merge.code, 2) << merge.output;
  EXPECT_NE(merge.output.find("magic number"), std::string::npos) << merge.output;
}

// OpenEXR 3.1's C++ reader resizes a string attribute to the size the file declares before reading
// it: an 852-byte EXR declaring 1.6 GB for "Software" (found by fuzz_image) took 1.9 GB whatever
// --max-memory said. Every header attribute is now checked against the file's size first
// (texture/image_checks.h), for a texture, diff and merge: each refuses with exit 2 and names the
// attribute, under the hostile inputs' 1.5 GB address space (where the allocation failed, exit 1).
TEST(Security, ExrAttributesLargerThanTheFileAreRefused) {
  const fs::path d = freshDir("exr-attribute");
  writeFile(d / "s.json", R"({"glint": 1, "film": {"width": 8, "height": 4}, "objects": [{"shape": {"type": "sphere"}}]})");
  ASSERT_EQ(runGlint({"render", (d / "s.json").string(), "-q", "-o", (d / "good.exr").string()}).code, 0);
  std::ifstream in(d / "good.exr", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key("capDate\0string\0", 15);
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  const uint32_t huge = 0x60000000u;  // 1.6 GB, little-endian as the file stores sizes
  std::memcpy(&bytes[at + key.size()], &huge, 4);
  writeFile(d / "bad.exr", bytes);
  writeFile(d / "t.json", R"({"glint": 1, "film": {"width": 8, "height": 4}, "textures": {"t": {"type": "image", "file": "bad.exr"}},
    "materials": {"m": {"diffuse": {"texture": "t"}}}, "objects": [{"shape": {"type": "plane"}, "material": "m"}], "lights": [{"type": "ambient"}]})");
  const std::vector<std::vector<std::string>> commands = {{"validate", (d / "t.json").string()},
                                                          {"diff", (d / "bad.exr").string(), (d / "good.exr").string()},
                                                          {"merge", (d / "bad.exr").string(), "-o", (d / "merged.exr").string()}};
  for (const auto& args : commands) {
    SCOPED_TRACE(args[0]);
    const GlintRun r = runGlint(args, kHostile);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "attribute \"capDate\" declares 1610612736 bytes")) << r.output;
  }
  EXPECT_FALSE(fs::exists(d / "merged.exr"));
}

namespace {
// Runs `command` through the shell; its output (both streams) into `output`, its exit code back.
int runShell(const std::string& command, std::string* output) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  char buf[4096];
  size_t n;
  while (p && (n = fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = p ? pclose(p) : -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

// The image module is the code OpenImageIO's reads and writes run; a module planted by another
// user would run as whoever starts glint (docs/SECURITY.md, "The image module"). A copy of the
// program and its module in a folder every user can write refuses to load it, names the folder,
// writes nothing and does not fall back to the build tree's module; the same folder closed again
// works. (The program is run directly: the launcher would refuse the folder first, below.)
TEST(Security, ImageModuleInAFolderOthersCanWriteIsRefused) {
  const fs::path d = freshDir("module-folder");
  fs::copy_file(GLINT_BIN, d / "glint-bin");
  fs::copy_file(GLINT_IMAGEIO_MODULE, d / "libglint_imageio.so");
  writeFile(d / "s.json", R"({"glint": 1, "film": {"width": 32, "height": 24}, "objects": [{"shape": {"type": "sphere"}}]})");
  const std::string render = (d / "glint-bin").string() + " render " + (d / "s.json").string() + " -q -o " + (d / "s.jpg").string();
  fs::permissions(d, fs::perms::others_write, fs::perm_options::add);
  std::string refused;
  EXPECT_EQ(runShell(render, &refused), 1) << refused;  // a broken installation, not a bad input (exit 2)
  EXPECT_NE(refused.find("refused " + (d / "libglint_imageio.so").string()), std::string::npos) << refused;
  EXPECT_NE(refused.find(d.string() + " is writable by every user"), std::string::npos) << refused;
  EXPECT_FALSE(fs::exists(d / "s.jpg"));
  fs::permissions(d, fs::perms::others_write, fs::perm_options::remove);
  std::string fine;
  EXPECT_EQ(runShell(render, &fine), 0) << fine;
  EXPECT_TRUE(fs::exists(d / "s.jpg"));
}

// The `glint` launcher runs the program beside it (app/launcher.cpp), so a program planted there
// by another user would run as whoever types `glint` (docs/SECURITY.md, "The launcher"). In a
// folder every user can write it refuses, names the program and the folder, exits 1 and writes
// nothing; with no program beside it, it says so; the folder closed again, the same copy renders.
TEST(Security, LauncherRefusesAProgramOthersCouldHavePlanted) {
  const fs::path d = freshDir("launcher-folder");
  fs::copy_file(GLINT_EXE, d / "glint");
  writeFile(d / "s.json", R"({"glint": 1, "film": {"width": 32, "height": 24}, "objects": [{"shape": {"type": "sphere"}}]})");
  const std::string render = (d / "glint").string() + " render " + (d / "s.json").string() + " -q -o " + (d / "s.exr").string();
  std::string missing;
  EXPECT_EQ(runShell(render, &missing), 1) << missing;
  EXPECT_NE(missing.find("cannot run " + (d / "glint-bin").string()), std::string::npos) << missing;
  fs::copy_file(GLINT_BIN, d / "glint-bin");
  fs::permissions(d, fs::perms::others_write, fs::perm_options::add);
  std::string refused;
  EXPECT_EQ(runShell(render, &refused), 1) << refused;
  EXPECT_NE(refused.find("refused " + (d / "glint-bin").string()), std::string::npos) << refused;
  EXPECT_NE(refused.find(d.string() + " is writable by every user"), std::string::npos) << refused;
  EXPECT_FALSE(fs::exists(d / "s.exr"));
  fs::permissions(d, fs::perms::others_write, fs::perm_options::remove);
  std::string fine;
  EXPECT_EQ(runShell(render, &fine), 0) << fine;
  EXPECT_TRUE(fs::exists(d / "s.exr"));
}
