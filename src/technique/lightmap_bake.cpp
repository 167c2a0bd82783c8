#include "technique/lightmap_bake.h"

#include "shading/area_light.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "core/hash.h"
#include "core/input_file.h"
#include "film/exr_writer.h"
#include "shading/blinn_phong.h"

namespace fs = std::filesystem;

namespace glint {

namespace {

uint64_t bakeKey(const Scene& scene, const Light& light) {
  Hasher h;
  const char version[] = "glint-lightmap-3";
  h.bytes(version, sizeof version);
  h.value(light.type); h.value(light.diffuse); h.value(light.position); h.value(light.direction);
  h.value(light.cutoffDegrees); h.value(light.spotExponent); h.value(light.attenuation);
  h.value(light.lightmap.density); h.value(light.lightmap.maxSize); h.value(light.lightmap.samples);
  h.vec(light.lightmap.receivers);
  h.value(light.area.shape); h.value(light.area.radius); h.value(light.area.width); h.value(light.area.height);
  h.value(light.area.normal); h.value(light.area.seed);
  h.value(DVec3(scene.camera.worldFromCamera[3]));
  for (const Instance& inst : scene.instances) {
    h.value(inst.worldFromObject);
    h.value(inst.mesh);
  }
  for (const auto& m : scene.meshes) { h.vec(m->positions); h.vec(m->normals); h.vec(m->indices); h.vec(m->lightmapUvs); }
  return h.h;
}

std::string cachePath(const RenderOptions& options, uint64_t key) { return (fs::path(options.lightmapCache) / fmt::format("{:016x}.exr", key)).string(); }

// The cache file: every baked instance's atlas stacked vertically, RGBA float. It is read through
// core/input_file like any input (a regular file, one descriptor: a FIFO planted in a shared cache
// folder cannot hang the render) and decoded from memory; anything unexpected means "bake again".
bool loadCached(LightmapJob& job, const RenderOptions& options) {
  if (options.lightmapCache.empty()) return false;
  const std::string path = cachePath(options, job.key);
  OpenFailure failure;
  std::string message;
  const InputFile file = InputFile::tryOpen(path, nullptr, failure, message);
  if (failure != OpenFailure::None) return false;
  int width = 0, height = 0;
  for (const auto& m : job.maps->perInstance)
    if (m) { width = std::max(width, m->width); height += m->height; }
  std::vector<unsigned char> bytes;
  try {
    // A valid file is at most the atlas's floats plus headers; anything larger is not ours.
    bytes = file.readAll(uint64_t(width) * uint64_t(height) * 16 * 2 + (1 << 20), SourceLocation{path, 0, 0, ""});
  } catch (const InputError&) {
    return false;
  }
  // Another bake under a colliding name, or a damaged file: bake again.
  std::vector<float> pixels;
  if (!readFloatExr(bytes, width, height, {"R", "G", "B", "A"}, "glint:lightmapKey", fmt::format("{:016x}", job.key), pixels)) return false;
  int y0 = 0;
  for (auto& m : job.maps->perInstance) {
    if (!m) continue;
    for (int y = 0; y < m->height; ++y)
      for (int x = 0; x < m->width; ++x) {
        const float* p = &pixels[(size_t(y0 + y) * width + x) * 4];
        Vec4 t(p[0], p[1], p[2], p[3]);
        if (!isFinite(Vec3(t)) || !std::isfinite(t.w)) return false;
        m->texels[size_t(y) * m->width + x] = t;
      }
    y0 += m->height;
  }
  return true;
}

void storeCached(const LightmapJob& job, const RenderOptions& options) {
  if (options.lightmapCache.empty()) return;
  std::error_code ec;
  fs::create_directories(options.lightmapCache, ec);
  if (ec) return;  // an unwritable cache only costs the next render a bake
  int width = 0, height = 0;
  for (const auto& m : job.maps->perInstance)
    if (m) { width = std::max(width, m->width); height += m->height; }
  if (width == 0 || height == 0) return;
  std::vector<float> pixels(size_t(width) * height * 4, 0.0f);
  int y0 = 0;
  for (const auto& m : job.maps->perInstance) {
    if (!m) continue;
    for (int y = 0; y < m->height; ++y)
      for (int x = 0; x < m->width; ++x) std::memcpy(&pixels[(size_t(y0 + y) * width + x) * 4], &m->texels[size_t(y) * m->width + x], 16);
    y0 += m->height;
  }
  try {
    // Exclusive temporary + rename (core/output_file): concurrent renders sharing a cache folder
    // each write their own temporary, and the last rename wins with a complete file.
    ImageFileSpec spec;
    spec.width = width;
    spec.height = height;
    spec.channels = {"R", "G", "B", "A"};
    spec.types.assign(4, SampleType::Float);
    spec.meta.strings = {{"glint:lightmapKey", fmt::format("{:016x}", job.key)}};
    writeExrFile(cachePath(options, job.key), spec, [&](int y, float* row) { std::memcpy(row, &pixels[size_t(y) * width * 4], size_t(width) * 16); });
  } catch (const std::exception&) {
    // The cache is an optimisation: a failed write leaves no file (writeFileAtomically) and no error.
  }
}

}  // namespace

std::string defaultLightmapCache() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "glint" / "lightmaps").string();
  if (const char* home = std::getenv("HOME"); home && *home) return (fs::path(home) / ".cache" / "glint" / "lightmaps").string();
  return "";
}

std::vector<LightmapJob> prepareLightmaps(const Scene& scene, const RenderPlan& plan, const ShadeContext& shading, const RenderOptions& options) {
  std::vector<LightmapJob> jobs;
  for (uint32_t li = 0; li < scene.lights.size(); ++li) {
    if (plan.shadowTechnique[li] != ShadowTechnique::Lightmap) continue;
    const Light& light = scene.lights[li];
    LightmapJob job;
    job.light = li;
    job.maps = std::make_unique<LightLightmaps>();
    job.maps->perInstance.resize(scene.instances.size());
    std::vector<char> baked(scene.instances.size(), light.lightmap.receivers.empty() ? 1 : 0);
    for (uint32_t r : light.lightmap.receivers) baked[r] = 1;
    for (uint32_t i = 0; i < scene.instances.size(); ++i) {
      if (!baked[i] || shading.instances[i].mesh->triangleCount() == 0) continue;
      const Mesh& mesh = *shading.instances[i].mesh;
      const Mat4& renderFromObject = shading.instances[i].renderFromObject;
      // The model's own light-map unwrap (glTF TEXCOORD_1) when it is one, else automatic charts.
      if (!mesh.lightmapUvs.empty()) {
        Lightmap own = makeLightmapFromTexcoord1(mesh, renderFromObject, light.lightmap.density, light.lightmap.maxSize);
        if (own.validUnwrap()) {
          job.maps->perInstance[i] = std::make_unique<Lightmap>(std::move(own));
          ++job.texcoord1Used;
          continue;
        }
        ++job.texcoord1Rejected;
      }
      job.maps->perInstance[i] = std::make_unique<Lightmap>(makeLightmapAtlas(mesh, renderFromObject, light.lightmap.density, light.lightmap.maxSize, scene.instances[i].name));
    }
    job.key = bakeKey(scene, light);
    job.shared = options.lightmapsFrom && options.lightmapsFrom->fill(job);
    job.loaded = job.shared || loadCached(job, options);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

namespace {
size_t chartsToBake(const std::vector<LightmapJob>& jobs) {
  size_t n = 0;
  for (const LightmapJob& job : jobs)
    if (!job.loaded)
      for (const auto& lm : job.maps->perInstance) n += lm ? lm->charts.size() : 0;
  return n;
}
}  // namespace

uint64_t bakeLightmaps(std::vector<LightmapJob>& jobs, const Scene& scene, const ShadeContext& shading, const RayTracer& tracer, const RenderOptions& options) {
  std::atomic<uint64_t> rays{0};
  // Progress: charts baked of all the charts to bake (each a triangle's cell, roughly equal work).
  const size_t chartsTotal = chartsToBake(jobs);
  std::atomic<size_t> chartsDone{0};
  if (options.progress) options.progress("lightmap.bake", 0.0);
  for (LightmapJob& job : jobs) {
    if (job.loaded) continue;
    const ShadingLight& sl = shading.lights[job.light];
    const int n = std::max(1, scene.lights[job.light].lightmap.samples);
    // An area light: one visibility ray per sample to a stratified point of its face.
    const AreaLight* area = scene.lights[job.light].area.present() ? &scene.lights[job.light].area : nullptr;
    for (uint32_t i = 0; i < job.maps->perInstance.size(); ++i) {
      Lightmap* lm = job.maps->perInstance[i].get();
      if (!lm) continue;
      const InstanceShading& inst = shading.instances[i];
      const Mesh& mesh = *inst.mesh;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, lm->charts.size(), 64), [&](const tbb::blocked_range<size_t>& range) {
        uint64_t local = 0;
        for (size_t t = range.begin(); t != range.end(); ++t) {
          const LightmapChart& chart = lm->charts[t];
          Vec3 p[3], nv[3];
          float scale = 0.0f;
          for (int k = 0; k < 3; ++k) {
            const uint32_t v = mesh.indices[3 * t + k];
            p[k] = Vec3(inst.renderFromObject * Vec4(mesh.positions[v], 1.0f));
            nv[k] = inst.normalFromObject * mesh.normals[v];
            scale = std::max({scale, std::abs(p[k].x), std::abs(p[k].y), std::abs(p[k].z)});
          }
          Vec3 ng = glm::cross(p[1] - p[0], p[2] - p[0]);
          if (inst.mirrored) ng = -ng;
          const float ngl = glm::length(ng);
          if (!(ngl > 0.0f) || !std::isfinite(ngl)) continue;  // degenerate: its cell stays black, never looked up
          ng /= ngl;
          // Automatic charts bake their whole cell; a TEXCOORD_1 unwrap bakes the texels this
          // triangle owns (within its bounding box) and dilates the rest afterwards.
          int bx0 = chart.x0, by0 = chart.y0, bx1 = chart.x1, by1 = chart.y1;
          if (lm->fromTexcoord1) {
            bx0 = std::max(0, int(std::floor(std::min({chart.corner[0].x, chart.corner[1].x, chart.corner[2].x}))));
            by0 = std::max(0, int(std::floor(std::min({chart.corner[0].y, chart.corner[1].y, chart.corner[2].y}))));
            bx1 = std::min(lm->width, int(std::ceil(std::max({chart.corner[0].x, chart.corner[1].x, chart.corner[2].x}))) + 1);
            by1 = std::min(lm->height, int(std::ceil(std::max({chart.corner[0].y, chart.corner[1].y, chart.corner[2].y}))) + 1);
          }
          for (int y = by0; y < by1; ++y)
            for (int x = bx0; x < bx1; ++x) {
              if (lm->fromTexcoord1 && lm->owner[size_t(y) * lm->width + x] != int32_t(t)) continue;
              Vec3 irradiance(0.0f);
              float visible = 0.0f;
              StratumJitter jitter(Vec3(float(x), float(y), float(t)), job.light, area ? area->seed : 0u);
              const int rotation = int(jitter.next() * float(n * n));
              for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                  const Vec2 q(float(x) + (float(sx) + 0.5f) / float(n), float(y) + (float(sy) + 0.5f) / float(n));
                  const Vec3 b = chartBarycentrics(chart, q);
                  SurfacePoint<float> sp;
                  sp.position = b.x * p[0] + b.y * p[1] + b.z * p[2];
                  Vec3 nn = b.x * nv[0] + b.y * nv[1] + b.z * nv[2];
                  const float nl = glm::length(nn);
                  sp.normal = nl > 0.0f && std::isfinite(nl) ? nn / nl : ng;
                  sp.toViewer = sp.normal;
                  Vec3 l;
                  float distance;
                  const float weight = lightDirection(sl, sp, l, distance);
                  if (!(weight > 0.0f)) { visible += 1.0f; continue; }  // nothing to block
                  // The same shadow ray as the ray-traced reference (surface_shader.cpp); to a
                  // point of the area light's face (stratum sx, sy, rotated per texel so that
                  // sub-texel position and light stratum are not paired alike everywhere).
                  const Vec3 side = glm::dot(ng, l) >= 0.0f ? ng : -ng;
                  Vec3 dir = l;
                  float tFar = std::isfinite(distance) ? distance * (1.0f - 1e-4f) : std::numeric_limits<float>::infinity();
                  if (area) {
                    const int k = (sy * n + sx + rotation) % (n * n);
                    const Vec3 d = areaPoint(areaFrame(*area, Vec3(sl.position), l), (float(k % n) + jitter.next()) / float(n),
                                             (float(k / n) + jitter.next()) / float(n)) - sp.position;
                    const float len = glm::length(d);
                    if (!(len > 0.0f) || !(glm::dot(d, side) > 0.0f)) continue;  // below the texel's horizon: not seen
                    dir = d / len;
                    tFar = len * (1.0f - 1e-4f);
                  }
                  ++local;
                  if (tracer.occluded(offsetRayOrigin(sp.position, side, scale), dir, tFar)) continue;
                  visible += 1.0f;
                  irradiance += sl.light.diffuse * (weight * std::max(0.0f, glm::dot(sp.normal, l)));
                }
              const float inv = 1.0f / float(n * n);
              lm->texels[size_t(y) * lm->width + x] = Vec4(irradiance * inv, visible * inv);
            }
        }
        rays += local;
        const size_t done = chartsDone += range.size();
        if (options.progress && chartsTotal) options.progress("lightmap.bake", double(done) / double(chartsTotal));
      });
      if (lm->fromTexcoord1) dilateLightmap(*lm, 2);
    }
    storeCached(job, options);
    if (options.lightmapsInto) options.lightmapsInto->keep(job);
  }
  return rays;
}

bool LightmapMemory::fill(LightmapJob& job) const {
  auto it = bakes_.find(job.key);
  if (it == bakes_.end()) return false;
  const Texels& kept = *it->second;
  if (kept.size() != job.maps->perInstance.size()) return false;
  for (size_t i = 0; i < kept.size(); ++i) {
    const Lightmap* m = job.maps->perInstance[i].get();
    if ((m ? m->texels.size() : 0) != kept[i].size()) return false;  // another atlas under a colliding key: bake
  }
  for (size_t i = 0; i < kept.size(); ++i)
    if (Lightmap* m = job.maps->perInstance[i].get()) m->texels = kept[i];
  return true;
}

void LightmapMemory::keep(const LightmapJob& job) {
  auto texels = std::make_shared<Texels>();
  for (const auto& m : job.maps->perInstance) texels->push_back(m ? m->texels : std::vector<Vec4>{});
  bakes_.emplace(job.key, std::move(texels));
}

void LightmapMemory::merge(LightmapMemory&& other) {
  for (auto& [key, texels] : other.bakes_) bakes_.emplace(key, std::move(texels));
}

}  // namespace glint
