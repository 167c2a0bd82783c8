// Glint's reference path against raw Embree, side by side in one run: a sphere and a box over a
// plane, a point light with ray-traced shadows, 1920×1080, 2 threads. Measured:
//   glint-raster: the same scene with the shadow technique "none" (rasterize + shade only);
//   glint-reference: the full render with one shadow ray per shaded pixel;
//   raw-embree: the same shadow rays (rebuilt from the depth AOV: origin on the surface, offset
//     along the normal, towards the light) traced alone over the same BVH, with rtcOccluded1 and
//     as packets of 8 in raster order (rtcOccluded8); ratios use the faster.
// Prints rays/s and glint-reference / (glint-raster + raw-embree): how much the reference adds
// beyond what rasterizing and tracing cost by themselves.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "render/renderer.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/scene_parser.h"
#include "trace/ray_tracer.h"

using namespace glint;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double median(std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; }
const char* kScene = R"({"glint": 1, "film": {"width": 1920, "height": 1080, "pixel_type": "float", "aovs": ["depth", "normal"]},
  "camera": {"fov": 45, "near": 0.1, "far": 100, "look_at": {"eye": [0, 3, 7], "target": [0, 0.5, 0]}},
  "objects": [{"shape": {"type": "sphere", "tessellation": 256}, "transform": {"translate": [-0.8, 1, 0]}},
              {"shape": {"type": "box", "size": [0.8, 1.4, 0.8]}, "transform": {"translate": [1.2, 0.7, -0.4]}},
              {"shape": {"type": "plane", "size": 40, "subdivisions": 64}}],
  "lights": [{"type": "ambient", "intensity": 0.2}, {"name": "key", "type": "point", "position": [-2, 5, 3], "shadow": "raytraced"}]})";
}  // namespace

int main(int argc, char** argv) {
  int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  auto parse = [](const char* shadow) {
    JsonSource doc = JsonSource::parse(kScene, "<bench>");
    ParseOptions o;
    o.overrides.push_back(parseOverride(std::string("lights.key.shadow=") + shadow));
    return parseScene(doc, ".", o);
  };
  Scene traced = parse("raytraced"), plain = parse("none");
  Film film;
  RenderStats stats;
  auto timeRender = [&](const Scene& s, int threads = 2) {
    std::vector<double> t;
    for (int r = 0; r < repeats + 1; ++r) {
      RenderOptions o;
      o.threads = threads;
      double t0 = now();
      stats = renderInto(s, o, film);
      if (r) t.push_back(now() - t0);
    }
    return median(t);
  };
  double raster = timeRender(plain);
  const double reference1 = timeRender(traced, 1);
  double reference = timeRender(traced);
  uint64_t rays = stats.shadowRays;
  double bvh = stats.bvhSeconds;

  // The same shadow rays, rebuilt from the last reference render's AOVs.
  RenderPlan plan = makeRenderPlan(traced);
  const View& view = plan.view;
  const Camera& cam = traced.camera;
  const int w = traced.film.width, h = traced.film.height;
  const Mat3 renderFromCamera = Mat3(glm::mat3(cam.worldFromCamera));
  const float tanHalf = std::tan(glm::radians(cam.fovYDegrees) * 0.5f), aspect = float(w) / h;
  const Vec3 light = Vec3(view.renderFromWorld * DVec4(traced.lights[1].position, 1.0));
  struct Ray { Vec3 o, d; float tFar; };
  std::vector<Ray> batch;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      size_t i = size_t(y) * w + x;
      if (film.normal[i] == Vec3(0.0f)) continue;
      Vec3 dir = glm::normalize(renderFromCamera * Vec3(((x + 0.5f) / w * 2 - 1) * tanHalf * aspect, (1 - (y + 0.5f) / h * 2) * tanHalf, -1.0f));
      Vec3 p = dir * (film.depth[i] / glm::dot(dir, view.forward));
      Vec3 toL = light - p;
      float d = glm::length(toL);
      batch.push_back({offsetRayOrigin(p, film.normal[i], std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)})), toL / d, d * (1 - 1e-4f)});
    }
  tbb::task_arena arena(2);
  std::vector<double> raw;
  size_t blocked = 0;
  arena.execute([&] {
    RayTracer tracer(traced, view);
    for (int r = 0; r < repeats + 1; ++r) {
      std::atomic<size_t> hits{0};
      double t0 = now();
      tbb::parallel_for(tbb::blocked_range<size_t>(0, batch.size(), 4096), [&](const auto& range) {
        size_t local = 0;
        for (size_t k = range.begin(); k != range.end(); ++k) local += tracer.occluded(batch[k].o, batch[k].d, batch[k].tFar);
        hits += local;
      });
      if (r) raw.push_back(now() - t0);
      blocked = hits;
    }
  });
  double rawT = median(raw);
  // The same rays as packets of 8 in raster order (rtcOccluded8, coherent).
  std::vector<double> rawPackets;
  size_t blockedPackets = 0;
  arena.execute([&] {
    RayTracer tracer(traced, view);
    for (int r = 0; r < repeats + 1; ++r) {
      std::atomic<size_t> hits{0};
      double t0 = now();
      tbb::parallel_for(tbb::blocked_range<size_t>(0, (batch.size() + 7) / 8, 512), [&](const auto& range) {
        size_t local = 0;
        for (size_t p = range.begin(); p != range.end(); ++p) {
          Vec3 o[8], d[8];
          float t[8];
          bool b[8];
          const int n = int(std::min<size_t>(8, batch.size() - 8 * p));
          for (int k = 0; k < n; ++k) { o[k] = batch[8 * p + k].o; d[k] = batch[8 * p + k].d; t[k] = batch[8 * p + k].tFar; }
          tracer.occluded8(n, o, d, t, b);
          for (int k = 0; k < n; ++k) local += b[k];
        }
        hits += local;
      });
      if (r) rawPackets.push_back(now() - t0);
      blockedPackets = hits;
    }
  });
  const double rawP = median(rawPackets);
  std::printf("raw-embree packets of 8: %.2f ms = %.1f Mrays/s (%zu occluded)\n", rawP * 1e3, batch.size() / rawP / 1e6, blockedPackets);
  std::printf("shadow rays: glint %llu, rebuilt %zu (%zu occluded)\n", (unsigned long long)rays, batch.size(), blocked);
  std::printf("glint-raster %.2f ms | glint-reference %.2f ms (BVH %.2f ms) | raw-embree %.2f ms = %.1f Mrays/s\n", raster * 1e3, reference * 1e3,
              bvh * 1e3, rawT * 1e3, batch.size() / rawT / 1e6);
  const double bestRaw = std::min(rawT, rawP);
  std::printf("glint-reference 1 thread %.2f ms, 2 threads %.2f ms: %.2fx\n", reference1 * 1e3, reference * 1e3, reference1 / reference);
  std::printf("reference / (raster + raw rays + BVH) = %.3f;  reference / raw rays alone = %.2f;  reference rays/s (whole render) %.1f M\n",
              reference / (raster + bestRaw + bvh), reference / bestRaw, rays / reference / 1e6);
  return 0;
}
