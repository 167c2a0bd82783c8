#include "app/stats.h"

#include <cstdlib>
#include <fstream>
#include <string>

#include "core/image_module.h"
#include "core/memory.h"
#include "film/view_transform.h"
#include "trace/embree_library.h"

namespace glint {

namespace {
// The threads this process has now (the kernel's "Threads:" line; 0 if it cannot be read). TBB's
// workers, once started, stay until exit, so at the end of a command this is how many ran.
int processThreads() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("Threads:", 0) == 0) return std::atoi(line.c_str() + 8);
  return 0;
}

// `text` with every byte outside printable ASCII as \xNN: an environment variable is any bytes,
// and the JSON writer refuses what is not UTF-8.
std::string asciiOnly(const char* text) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (const char* p = text; *p; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c >= 0x20 && c < 0x7F) out += char(c);
    else out += std::string("\\x") + hex[c >> 4] + hex[c & 15];
  }
  return out;
}
}  // namespace

nlohmann::json statsToJson(const RenderStats& s, const std::vector<std::pair<std::string, double>>& outerPhases) {
  nlohmann::json j;
  j["glint_version"] = GLINT_VERSION;
  j["threads"] = s.threads;
  nlohmann::json phases = nlohmann::json::array();
  double total = 0.0;
  auto add = [&](const std::string& n, double sec) { phases.push_back({{"name", n}, {"seconds", sec}}); total += sec; };
  // The command's phases around the render's own: the writers' after them.
  auto writes = [](const std::string& n) { return n == "write" || n == "preview"; };
  for (const auto& [n, sec] : outerPhases)
    if (!writes(n)) add(n, sec);
  for (const auto& [n, sec] : s.phaseSeconds) add(n, sec);
  for (const auto& [n, sec] : outerPhases)
    if (writes(n)) add(n, sec);
  j["phases"] = phases;
  j["total_seconds"] = total;
  j["triangles"] = {{"in", s.trianglesIn},          {"instances_culled", s.instancesCulled}, {"frustum_culled", s.frustumCulled},
                    {"backface_culled", s.backfaceCulled}, {"degenerate_or_no_samples", s.degenerate}, {"clipped", s.clipped},
                    {"setup", s.trianglesSetup}, {"shading_setups", s.shadingSetups}, {"shading_setups_in_lanes", s.shadingSetupsInLanes}};
  j["fragments"] = {{"rasterized", s.fragmentsRasterized}, {"shaded", s.fragmentsShaded}, {"shaded_in_batches", s.fragmentsBatched}, {"non_finite_repaired", s.nonFinitePixels},
                    {"shadow_map", s.shadowMapFragments}, {"stencil", s.stencilFragments}};
  j["msaa"] = {{"samples", s.msaaSamples}, {"edge_pixels", s.edgePixels}};
  j["film_precision"] = s.filmPrecision == FilmPrecision::Half ? "half" : "float";  // film/film_precision.h
  j["rays"] = {{"shadow", s.shadowRays}, {"reflection", s.reflectionRays}, {"primary", s.primaryRays}, {"lightmap_bake", s.lightmapRays}};
  j["lightmaps"] = {{"texels", s.lightmapTexels}, {"loaded_from_cache", s.lightmapsLoaded}, {"shared_from_earlier_render", s.lightmapsShared}, {"baked", s.lightmapsBaked}};
  j["peak_memory_bytes"] = peakResidentBytes();
  j["page_faults"] = pageFaults();  // the whole command so far: parse, render and the writes
  j["process_threads"] = processThreads();  // --threads N: at most N (the main thread is one of them)
  j["image_module_loaded"] = imageModuleLoaded();  // OpenImageIO's libraries (core/image_module.h)
  j["color_module_loaded"] = colorModuleLoaded();  // OpenColorIO (film/view_transform.h)
  j["embree_loaded"] = embreeLoaded();  // only once a render traces rays (trace/embree_library.h)
  // The malloc settings this process started with: the launcher's huge pages (app/launcher.cpp)
  // or the caller's own, which change every memory figure above. null when none were set.
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  j["glibc_tunables"] = tunables ? nlohmann::json(asciiOnly(tunables)) : nlohmann::json(nullptr);
  nlohmann::json passes = nlohmann::json::array();
  for (const auto& p : s.passes) passes.push_back({{"name", p.name}, {"reason", p.reason}});
  j["plan"] = {{"passes", passes}, {"embree_device_created", s.embreeDeviceCreated}, {"bvh_reused", s.bvhReused}, {"ray_tracing", s.rayTracing}, {"techniques", s.techniques}};
  return j;
}

}  // namespace glint
