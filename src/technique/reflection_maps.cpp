#include "technique/reflection_maps.h"

#include <map>
#include <tuple>

namespace glint {

namespace {

struct ProbeFace {
  Vec3 forward, up, right;
  Film film;
};

// worldFromCamera for a camera at p looking along f with up u (camera looks down −Z, +Y up).
DMat4 cameraAt(const DVec3& p, const Vec3& f, const Vec3& u, const Vec3& r) {
  DMat4 m(1.0);
  m[0] = DVec4(DVec3(r), 0.0);
  m[1] = DVec4(DVec3(u), 0.0);
  m[2] = DVec4(-DVec3(f), 0.0);
  m[3] = DVec4(p, 1.0);
  return m;
}

}  // namespace

EnvironmentMap renderProbe(const Scene& scene, const DVec3& position, const std::vector<char>& hidden, EnvLayout layout, int size,
                           const SceneRenderer& render) {
  Scene probe = scene;
  probe.film.width = probe.film.height = size;
  probe.film.depthAov = probe.film.normalAov = false;
  probe.render.supersample = 1;
  probe.render.msaa = 1;  // a probe is a filtered lookup, its edges need no multisampling
  probe.render.rayTracedPrimary = false;
  probe.camera.projection = Projection::Perspective;
  probe.camera.fovYDegrees = 90.0f;
  // First-order probe: what it sees is shaded without environment-mapped reflections (those
  // would need the map being made).
  for (Material& m : probe.materials)
    if (m.reflection == ReflectionTechnique::EnvMap) m.reflection = ReflectionTechnique::None;
  probe.instances.clear();
  for (size_t i = 0; i < scene.instances.size(); ++i)
    if (!hidden[i]) probe.instances.push_back(scene.instances[i]);
  std::vector<ProbeFace> faces(6);
  for (int k = 0; k < 6; ++k) {
    ProbeFace& f = faces[size_t(k)];
    f.forward = kCubeFaceViews[k].forward;
    f.up = kCubeFaceViews[k].up;
    f.right = glm::cross(f.forward, f.up);
    probe.camera.worldFromCamera = cameraAt(position, f.forward, f.up, f.right);
    f.film = render(probe);
  }
  auto radiance = [&](const Vec3& d) {
    // The face of the major axis sees d within its 90° frustum: project and read bilinearly.
    const ProbeFace& f = faces[size_t(cubeFaceOf(d))];
    const float zc = glm::dot(d, f.forward);
    if (!(zc > 0.0f)) return Rgb(0.0f);
    const float nx = glm::dot(d, f.right) / zc, ny = glm::dot(d, f.up) / zc;
    const float px = (nx + 1.0f) * 0.5f * float(size) - 0.5f, py = (1.0f - ny) * 0.5f * float(size) - 0.5f;
    const float x0 = std::floor(px), y0 = std::floor(py);
    const float tx = px - x0, ty = py - y0;
    auto at = [&](int x, int y) { return f.film.color[f.film.index(std::clamp(x, 0, size - 1), std::clamp(y, 0, size - 1))]; };
    const int ix = int(x0), iy = int(y0);
    return (at(ix, iy) * (1.0f - tx) + at(ix + 1, iy) * tx) * (1.0f - ty) + (at(ix, iy + 1) * (1.0f - tx) + at(ix + 1, iy + 1) * tx) * ty;
  };
  return makeEnvironment(radiance, layout, size);
}

ReflectionMaps buildReflectionMaps(const Scene& scene, const RenderPlan& plan, const SceneRenderer& render) {
  ReflectionMaps out;
  out.perMaterial.assign(scene.materials.size(), nullptr);
  // One map per distinct request; materials asking for the same share it.
  std::map<std::tuple<bool, double, double, double, bool, int, int>, const EnvironmentMap*> made;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    if (!plan.envmapReflection[i]) continue;
    const EnvmapReflection& e = scene.materials[i].envmap;
    if (!e.probe && (!e.convert || !scene.environment.image)) continue;  // the environment as it is
    auto key = std::make_tuple(e.probe, e.probePosition.x, e.probePosition.y, e.probePosition.z, e.convert, int(e.layout), e.size);
    if (auto it = made.find(key); it != made.end()) {
      out.perMaterial[i] = it->second;
      continue;
    }
    EnvironmentMap map;
    if (e.probe) {
      // Hide every object whose material reflects this probe: a reflector does not see itself.
      std::vector<char> hidden(scene.instances.size(), 0);
      for (size_t k = 0; k < scene.instances.size(); ++k) {
        const Material& mk = scene.materials[scene.instances[k].material];
        hidden[k] = mk.reflection == ReflectionTechnique::EnvMap && mk.envmap.probe && mk.envmap.probePosition == e.probePosition;
      }
      map = renderProbe(scene, e.probePosition, hidden, e.layout, e.size, render);
      ++out.probesRendered;
    } else {
      map = convertEnvironment(scene.environment, e.layout, e.size);
    }
    out.maps.push_back(std::make_unique<EnvironmentMap>(std::move(map)));
    out.perMaterial[i] = made[key] = out.maps.back().get();
  }
  return out;
}

}  // namespace glint
