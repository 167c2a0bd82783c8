// Glint's rasterizer vs Mesa's llvmpipe (OSMesa), side by side in one run: the same UV sphere,
// the same per-pixel Blinn-Phong with a spotlight (exponent 15, quadratic attenuation) and exp
// fog, the same resolution, a float colour target and 2 threads (LP_NUM_THREADS=2). Prints
// median times, triangles/s, fragments/s, Glint's 1→2 thread scaling, the glint/llvmpipe
// ratio, and the mean difference between the two images as a check that both did the same work.
// The ratio's Glint frames alternate with llvmpipe's, frame by frame, so that both see the same
// machine state (these VMs' speed drifts by 20–40 % within minutes); the 1→2 thread scaling is
// measured before, from consecutive frames.
//
// With --msaa N the multisampled frame instead: Glint's render.msaa N beside its own 1× frame and
// llvmpipe's N× multisampled framebuffer (renderbuffers, resolved by glBlitFramebuffer), the
// three interleaved frame by frame.
//
//   raster_vs_llvmpipe [--repeats N] [--sizes 40000,1000000] [--width 1920 --height 1080] [--glint-only] [--frames] [--depth-only RES] [--textured] [--msaa N]
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <malloc.h>
#include <sys/resource.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "bench_scene.h"
#include "lit_sphere_glsl.h"
#include "osmesa_gl.h"
#include "raster/shadow_map.h"
#include "texture/texture_loader.h"
#include "raster/triangle_setup.h"
#include "scene/builtin_shapes.h"
#include "scene/transform_parser.h"

using namespace glint;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double median(std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; }


// The textured variant's diffuse map: a 512² float RGB checkerboard of 16 × 16 cells (both sides
// get these exact texels; each builds its own mip pyramid).
constexpr int kCheckerSide = 512, kCheckerCells = 16;
const Rgb kCheckerA(0.9f, 0.8f, 0.6f), kCheckerB(0.2f, 0.3f, 0.5f);
std::vector<float> checkerTexels() {
  std::vector<float> t;
  for (int y = 0; y < kCheckerSide; ++y)
    for (int x = 0; x < kCheckerSide; ++x) {
      const Rgb& c = ((x * kCheckerCells / kCheckerSide) + (y * kCheckerCells / kCheckerSide)) % 2 ? kCheckerB : kCheckerA;
      t.insert(t.end(), {c.x, c.y, c.z});
    }
  return t;
}
void makeTextured(Scene& s) {
  Texture t;
  t.name = "checker";
  t.image = makeCheckerboard("checker", kCheckerSide, kCheckerSide, kCheckerCells, kCheckerCells, kCheckerA, kCheckerB);
  s.textures.push_back(t);
  s.materials[0].diffuse = Rgb(1.0f);  // factor × texture, as glTF
  s.materials[0].maps[kMapDiffuse].texture = 0;
  s.materials[0].maps[kMapDiffuse].sampler.filter = FilterMode::Trilinear;
}

struct LlvmpipeRun { double seconds; std::vector<float> rgba; };

// `between(r)` runs before llvmpipe's frame r (untimed here): the caller's Glint frame, so that the
// two renderers' frames alternate and the machine's drifting speed falls on both alike.
LlvmpipeRun runLlvmpipe(const Scene& scene, int repeats, const std::function<void(int)>& between, int samples = 1) {
  const int w = scene.film.width, h = scene.film.height;
  const bench::OsmesaTarget target = samples > 1 ? bench::makeMultisampleTarget(w, h, samples) : bench::makeFloatTarget(w, h, true);
  OSMesaContext ctx = target.context;
  const GLuint prog = bench::useProgram(kVertexShader, kFragmentShader);

  const Mesh& mesh = *scene.meshes[0];
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 6; ++k) interleaved.push_back(k < 3 ? mesh.positions[i][k] : mesh.normals[i][k - 3]);
    for (int k = 0; k < 2; ++k) interleaved.push_back(mesh.uvs.empty() ? 0.0f : mesh.uvs[i][k]);
  }
  GLuint vao, vbo, ibo;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, interleaved.size() * sizeof(float), interleaved.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), nullptr);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(6 * sizeof(float)));
  glEnableVertexAttribArray(0);
  glEnableVertexAttribArray(1);
  glEnableVertexAttribArray(2);
  // The textured variant: the same checkerboard texels, mipmapped by GL, trilinear.
  const bool textured = scene.materials[0].maps[kMapDiffuse].bound();
  glUniform1i(glGetUniformLocation(prog, "textured"), textured ? 1 : 0);
  if (textured) {
    std::vector<float> texels = checkerTexels();
    GLuint tex;
    glGenTextures(1, &tex);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, kCheckerSide, kCheckerSide, 0, GL_RGB, GL_FLOAT, texels.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glUniform1i(glGetUniformLocation(prog, "diffuseMap"), 0);
  }
  glGenBuffers(1, &ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, mesh.indices.size() * 4, mesh.indices.data(), GL_STATIC_DRAW);

  setLitSphereState(prog, scene, w, h);
  glClearColor(0, 0, 0, 1);

  LlvmpipeRun run;
  run.rgba.resize(size_t(w) * h * 4);
  std::vector<double> times;
  for (int r = 0; r < repeats + 1; ++r) {  // the first frame warms up (shader JIT)
    between(r);
    double t0 = now();
    if (samples > 1) glBindFramebuffer(GL_FRAMEBUFFER, target.drawFbo);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.indices.size()), GL_UNSIGNED_INT, nullptr);
    if (samples > 1) bench::resolveMultisample(target, w, h);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, run.rgba.data());
    glFinish();
    if (r > 0) times.push_back(now() - t0);
  }
  run.seconds = median(times);
  OSMesaDestroyContext(ctx);
  return run;
}


// The depth-only variant (a shadow map's work): the sphere seen from the eye into a res × res
// depth buffer, no colour, read back as float. Glint's side is its shadow-map pass for a spot
// light at the eye (renderShadowMap: distances along the axis per texel); llvmpipe's the same
// draw with colour writes off and a DEPTH_COMPONENT32F attachment only.
struct DepthRun { double seconds; size_t covered; };

DepthRun runLlvmpipeDepth(const Scene& scene, int res, float tanHalf, float near, float far, int repeats) {
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) { std::fprintf(stderr, "OSMesaCreateContextAttribs failed\n"); std::exit(1); }
  std::vector<unsigned char> dummy(4);
  OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 1, 1);
  GLuint fbo, depthRb;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &depthRb);
  glBindRenderbuffer(GL_RENDERBUFFER, depthRb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, res, res);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depthRb);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) { std::fprintf(stderr, "depth FBO incomplete\n"); std::exit(1); }
  const GLuint prog = bench::useProgram(R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 clipFromWorld;
void main() { gl_Position = clipFromWorld * vec4(position, 1.0); })", "#version 330 core\nvoid main() {}");
  const Mesh& mesh = *scene.meshes[0];
  GLuint vao, vbo, ibo;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, mesh.positions.size() * sizeof(Vec3), mesh.positions.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vec3), nullptr);
  glEnableVertexAttribArray(0);
  glGenBuffers(1, &ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, mesh.indices.size() * 4, mesh.indices.data(), GL_STATIC_DRAW);
  Mat4 proj = glm::perspective(2.0f * std::atan(tanHalf), 1.0f, near, far);
  Mat4 clipFromWorld = proj * Mat4(glm::inverse(scene.camera.worldFromCamera));
  glUniformMatrix4fv(glGetUniformLocation(prog, "clipFromWorld"), 1, GL_FALSE, &clipFromWorld[0][0]);
  glViewport(0, 0, res, res);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glClearDepth(1.0);
  std::vector<float> depth(size_t(res) * res);
  std::vector<double> times;
  for (int r = 0; r < repeats + 1; ++r) {
    double t0 = now();
    glClear(GL_DEPTH_BUFFER_BIT);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.indices.size()), GL_UNSIGNED_INT, nullptr);
    glReadPixels(0, 0, res, res, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    glFinish();
    if (r > 0) times.push_back(now() - t0);
  }
  size_t covered = 0;
  for (float d : depth) covered += d < 1.0f;
  OSMesaDestroyContext(ctx);
  return {median(times), covered};
}
// Mean |Δ| per channel between a Glint film and llvmpipe's bottom-up RGBA rows.
double meanDifference(const Film& film, const std::vector<float>& rgba) {
  const int w = film.width, h = film.height;
  double diff = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) diff += std::abs(film.color[size_t(y) * w + x][c] - rgba[(size_t(h - 1 - y) * w + x) * 4 + c]);
  return diff / (3.0 * w * h);
}

// --msaa N: Glint's 1× and N× frames and llvmpipe's N× multisampled frame, interleaved.
int runMsaa(const std::vector<long>& sizes, int width, int height, bool textured, int samples, int repeats, bool glintOnly) {
  std::printf("%dx MSAA, 2 threads\n%-10s %-11s %12s %12s %9s %14s %10s %12s %12s\n", samples, "triangles", "resolution", "glint 1x ms", "glint Nx ms",
              "Nx/1x", "llvmpipe Nx ms", "ratio", "mean|Δ| Nx", "shaded");
  for (long target : sizes) {
    const int tess = std::max(3, static_cast<int>(std::lround(std::sqrt(double(target)))));
    Scene single = litSphereScene(tess, width, height);
    if (textured) makeTextured(single);
    Scene multi = single;
    multi.render.msaa = samples;
    Film film1, filmN;
    TriangleBins bins1, binsN;
    RenderStats statsN;
    std::vector<double> t1, tN;
    auto frame = [&](const Scene& s, TriangleBins& bins, Film& film, RenderStats* stats) {
      RenderOptions o;
      o.threads = 2;
      o.reuseBins = &bins;
      const double t0 = now();
      const RenderStats st = renderInto(s, o, film);
      if (stats) *stats = st;
      return now() - t0;
    };
    auto between = [&](int r) {
      const double a = frame(single, bins1, film1, nullptr), b = frame(multi, binsN, filmN, &statsN);
      if (r > 0) { t1.push_back(a); tN.push_back(b); }
    };
    LlvmpipeRun lp{1.0, std::vector<float>(size_t(width) * height * 4)};
    if (glintOnly) for (int r = 0; r < repeats + 1; ++r) between(r);  // profiling Glint alone: llvmpipe's columns are not measured
    else lp = runLlvmpipe(multi, repeats, between, samples);
    const double g1 = median(t1), gN = median(tN);
    if (glintOnly) {
      std::printf("%-10zu %4dx%-6d %12.2f %12.2f %9.3f %14s %10s %12s %12llu\n", single.meshes[0]->triangleCount(), width, height, g1 * 1e3, gN * 1e3, gN / g1, "-",
                  "-", "-", static_cast<unsigned long long>(statsN.fragmentsShaded));
      continue;
    }
    std::printf("%-10zu %4dx%-6d %12.2f %12.2f %9.3f %14.2f %10.3f %12.2e %12llu\n", single.meshes[0]->triangleCount(), width, height, g1 * 1e3, gN * 1e3,
                gN / g1, lp.seconds * 1e3, gN / lp.seconds, meanDifference(filmN, lp.rgba),
                static_cast<unsigned long long>(statsN.fragmentsShaded));
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5, width = 1920, height = 1080;
  bool glintOnly = false;  // for profiling Glint alone (perf record): no llvmpipe, no ratio
  bool perFrame = false;   // each Glint frame's time and page faults (the first one pays for fresh memory)
  int depthRes = 2048;     // the depth-only variant's buffer side (0: skip it)
  bool textured = false;   // the sphere's diffuse term from a trilinear-filtered checkerboard
  int msaa = 1;            // > 1: the multisampled comparison (runMsaa) instead
  std::vector<long> sizes = {40000, 1000000};
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--glint-only") glintOnly = true;
    else if (std::string(argv[i]) == "--frames") perFrame = true;
    else if (std::string(argv[i]) == "--textured") textured = true;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--glint-only" || a == "--frames" || a == "--textured") { --i; continue; }
    if (a == "--depth-only") depthRes = std::atoi(argv[i + 1]);
    else if (a == "--repeats") repeats = std::atoi(argv[i + 1]);
    else if (a == "--msaa") msaa = std::atoi(argv[i + 1]);
    else if (a == "--width") width = std::atoi(argv[i + 1]);
    else if (a == "--height") height = std::atoi(argv[i + 1]);
    else if (a == "--sizes") {
      sizes.clear();
      std::string s = argv[i + 1];
      for (size_t p = 0; p < s.size();) { size_t q = s.find(',', p); sizes.push_back(std::atol(s.substr(p, q - p).c_str())); p = q == std::string::npos ? s.size() : q + 1; }
    }
  }
  setenv("LP_NUM_THREADS", "2", 1);  // llvmpipe's rasterizer threads, read at context creation
  // glibc's malloc starts with a 128 KiB mmap threshold and raises it only as mmapped blocks are
  // freed, and it trims the heap top back to the OS. llvmpipe's first context in a process thus
  // maps and faults fresh pages for its per-frame bins on every frame: its 1 M frame took
  // 107–122 ms as a process's first context and 58–64 ms as its second, or as the first with
  // these two settings. Fixed here so that llvmpipe is timed at its best whatever the run order
  // (Glint reuses its own buffers and measures the same either way).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  if (msaa > 1) return runMsaa(sizes, width, height, textured, msaa, repeats, glintOnly);
  std::printf("%-10s %-11s %12s %12s %12s %10s %12s %12s %10s %10s\n", "triangles", "resolution", "glint2 ms", "glint1 ms", "llvmpipe ms",
              "ratio", "Mtri/s", "Mfrag/s", "1→2 thr", "mean|Δ|");
  for (long target : sizes) {
    int tess = std::max(3, static_cast<int>(std::lround(std::sqrt(double(target)))));
    Scene scene = litSphereScene(tess, width, height);  // the GLSL above mirrors it
    if (textured) makeTextured(scene);
    // Like llvmpipe's framebuffer, the film is allocated once and reused across frames; the
    // first (warm-up) frame pays its page faults and is not timed.
    Film film;
    TriangleBins bins;  // likewise the set-up storage (llvmpipe keeps its scene's bins memory)
    RenderStats stats;
    // One Glint frame r (r = 0 warms up), its seconds.
    auto glintFrame = [&](int threads, int r) {
      RenderOptions o;
      o.threads = threads;
      o.reuseBins = &bins;
      const double t0 = now();
      struct rusage ru0, ru1; getrusage(RUSAGE_SELF, &ru0);
      stats = renderInto(scene, o, film);
      const double seconds = now() - t0;
      getrusage(RUSAGE_SELF, &ru1);
      if (perFrame)
        std::fprintf(stderr, "%d thread(s), frame %d: %.2f ms, %ld page faults, setup+bin %.2f ms\n", threads, r, seconds * 1e3,
                     ru1.ru_minflt - ru0.ru_minflt, stats.phase("setup+bin") * 1e3);
      return seconds;
    };
    auto timeGlint = [&](int threads) {
      std::vector<double> t;
      for (int r = 0; r < repeats + 1; ++r) {
        const double seconds = glintFrame(threads, r);
        if (r > 0) t.push_back(seconds);
      }
      return median(t);
    };
    // The thread scaling from consecutive frames at 1 and at 2 threads (both with warm caches).
    const double g1 = timeGlint(1), g2Consecutive = timeGlint(2);
    if (glintOnly) {
      const double g2 = g2Consecutive;
      std::printf("%-10zu %4dx%-6d %12.2f %12.2f  (last frame:", scene.meshes[0]->triangleCount(), width, height, g2 * 1e3, g1 * 1e3);
      for (const auto& [name, seconds] : stats.phaseSeconds) std::printf(" %s %.2f", name.c_str(), seconds * 1e3);
      std::printf(" ms)\n");
      continue;
    }
    // The ratio from Glint's 2-thread frames alternating with llvmpipe's (each side's first frame
    // untimed): each renderer's frame follows the other's, which evicts its data from the caches.
    std::vector<double> glint2;
    LlvmpipeRun lp = runLlvmpipe(scene, repeats, [&](int r) {
      const double seconds = glintFrame(2, r);
      if (r > 0) glint2.push_back(seconds);
    });
    const double g2 = median(glint2);
    // Compare the images (llvmpipe's rows are bottom-up).
    double diff = 0.0;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const Rgb& a = film.color[size_t(y) * width + x];
        const float* b = &lp.rgba[(size_t(height - 1 - y) * width + x) * 4];
        for (int c = 0; c < 3; ++c) diff += std::abs(a[c] - b[c]);
      }
    diff /= 3.0 * width * height;
    size_t litGlint = 0, litLlvmpipe = 0;
    for (size_t i = 0; i < size_t(width) * height; ++i) {
      litGlint += film.color[i].x > 0.0f;
      litLlvmpipe += lp.rgba[4 * i] > 0.0f;
    }
    if (litGlint == 0 || litLlvmpipe == 0) std::printf("warning: an image is empty (glint %zu, llvmpipe %zu lit pixels)\n", litGlint, litLlvmpipe);
    size_t tris = scene.meshes[0]->triangleCount();
    std::printf("%-10zu %4dx%-6d %12.2f %12.2f %12.2f %10.3f %12.1f %12.1f %9.2fx %10.2e\n", tris, width, height, g2 * 1e3, g1 * 1e3,
                lp.seconds * 1e3, g2 / lp.seconds, tris / g2 / 1e6, stats.fragmentsShaded / g2 / 1e6, g1 / g2Consecutive, diff);
    std::fflush(stdout);
  }
  if (glintOnly || depthRes <= 0) return 0;
  std::printf("\nDepth only (a shadow map's work), %d² buffer, 2 threads:\n%-10s %12s %12s %10s %12s %12s\n", depthRes, "triangles",
              "glint ms", "llvmpipe ms", "ratio", "glint texels", "llvmpipe tx");
  for (long target : sizes) {
    int tess = std::max(3, static_cast<int>(std::lround(std::sqrt(double(target)))));
    Scene scene = litSphereScene(tess, 64, 64);
    // A spot light at the eye looking down −Z with a 22.5° cone: the camera's 45° view.
    Light light;
    light.type = LightType::Spot;
    light.direction = Vec3(0, 0, -1);
    light.cutoffDegrees = 22.5f;
    light.shadowMap.resolution = depthRes;
    const Vec3 eye(scene.camera.worldFromCamera[3]);
    const std::vector<ShadowCaster> casters = {{scene.meshes[0].get(), Mat4(1.0f)}};
    const Bounds3 bounds = scene.meshes[0]->bounds;
    ShadowMap map;
    TriangleBins bins;  // the set-up storage, kept across frames as in the main benchmark
    std::vector<double> t;
    tbb::task_arena arena(2);
    arena.execute([&] {
      for (int r = 0; r < repeats + 1; ++r) {
        double t0 = now();
        map = renderShadowMap(light, eye, casters, bounds, &bins);
        if (r > 0) t.push_back(now() - t0);
      }
    });
    const double g = median(t);
    size_t covered = 0;
    for (float d : map.faces[0].distance) covered += std::isfinite(d);
    const ShadowMapFace& f = map.faces[0];
    DepthRun lp = runLlvmpipeDepth(scene, depthRes, f.tanHalf, f.near, f.far, repeats);
    std::printf("%-10zu %12.2f %12.2f %10.3f %12zu %12zu\n", scene.meshes[0]->triangleCount(), g * 1e3, lp.seconds * 1e3, g / lp.seconds, covered,
                lp.covered);
    std::fflush(stdout);
  }
  return 0;
}
