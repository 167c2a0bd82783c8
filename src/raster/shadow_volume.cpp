#include "raster/shadow_volume.h"

#include <fmt/format.h>

#include <cstring>
#include <unordered_map>

namespace glint {

namespace {
struct PositionKey {
  uint32_t x, y, z;
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash {
  size_t operator()(const PositionKey& k) const { return (size_t(k.x) * 0x9e3779b1u) ^ (size_t(k.y) * 0x85ebca77u) ^ (size_t(k.z) * 0xc2b2ae3du); }
};
PositionKey keyOf(const Vec3& p) {
  // +0 and −0 weld: compare values, not bits, for zero.
  Vec3 q(p.x == 0.0f ? 0.0f : p.x, p.y == 0.0f ? 0.0f : p.y, p.z == 0.0f ? 0.0f : p.z);
  PositionKey k;
  std::memcpy(&k.x, &q.x, 4);
  std::memcpy(&k.y, &q.y, 4);
  std::memcpy(&k.z, &q.z, 4);
  return k;
}
uint64_t edgeKey(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

// Winding number of a closed mesh around p: the signed solid angle of its triangles over 4π (Van
// Oosterom & Strackee's formula), 1 inside, 0 outside. p on the surface gives ½ up to rounding.
double windingNumber(const Mesh& mesh, const Vec3& point) {
  const DVec3 p(point);
  double total = 0.0;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const DVec3 a = DVec3(mesh.positions[mesh.indices[t]]) - p, b = DVec3(mesh.positions[mesh.indices[t + 1]]) - p,
                c = DVec3(mesh.positions[mesh.indices[t + 2]]) - p;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
    total += 2.0 * std::atan2(num, den);  // atan2 handles den ≤ 0 (angles past 90°) and 0/0 → 0
  }
  return total / (4.0 * 3.14159265358979323846);
}
}  // namespace

MeshAdjacency meshAdjacency(const Mesh& mesh) {
  MeshAdjacency adj;
  adj.weld.resize(mesh.positions.size());
  std::unordered_map<PositionKey, uint32_t, PositionHash> first;
  first.reserve(mesh.positions.size());
  for (uint32_t i = 0; i < mesh.positions.size(); ++i) adj.weld[i] = first.emplace(keyOf(mesh.positions[i]), i).first->second;
  // Net direction count per undirected edge: +1 for a→b with a < b, −1 for b→a; and uses.
  std::unordered_map<uint64_t, std::pair<int, int>> edges;
  edges.reserve(mesh.indices.size());
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    uint32_t v[3] = {adj.weld[mesh.indices[t]], adj.weld[mesh.indices[t + 1]], adj.weld[mesh.indices[t + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) continue;  // degenerate: no edges
    for (int k = 0; k < 3; ++k) {
      uint32_t a = v[k], b = v[(k + 1) % 3];
      auto& e = edges[edgeKey(a, b)];
      e.first += a < b ? 1 : -1;
      e.second += 1;
    }
  }
  for (const auto& [key, e] : edges)
    if (e.second != 2 || e.first != 0) ++adj.openEdges;
  adj.closed = adj.openEdges == 0 && !edges.empty();
  return adj;
}

bool cameraMayBeShadowed(const Light& light, const Vec3& lightPosition, const Bounds3& bounds, float nearRadius) {
  if (bounds.empty()) return false;
  // The caster's volume lies inside its bounding box's volume, and the camera (a ball of radius
  // nearRadius, which holds the near-plane rectangle) is inside the box's volume exactly when the
  // segment from the camera towards the light meets the box grown by that radius: a slab test.
  const Vec3 lo = bounds.lo - Vec3(nearRadius), hi = bounds.hi + Vec3(nearRadius);
  const bool directional = light.type == LightType::Directional;
  const Vec3 d = directional ? -light.direction : lightPosition;  // segment eye → eye + t·d
  const float tMax = directional ? std::numeric_limits<float>::infinity() : 1.0f;
  float t0 = 0.0f, t1 = tMax;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0f) {
      if (0.0f < lo[a] || 0.0f > hi[a]) return false;
      continue;
    }
    float ta = lo[a] / d[a], tb = hi[a] / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// The volume of instance `i` (its mesh and welded adjacency) for `light`: near and far caps of
// the triangles whose shadow it bounds, and the sides extruded from their silhouette edges.
// Counts open casters and silhouette edges into `out`.
std::unique_ptr<ShadowVolumeMesh> instanceVolume(const Instance& inst, uint32_t i, const Mesh& mesh, const MeshAdjacency& adj, const Light& light,
                                                 ShadowVolumes& out) {
  const bool directional = light.type == LightType::Directional;
  // The light in object space: a point, or the direction light travels.
  const DMat4 objectFromWorld = glm::inverse(inst.worldFromObject);
  const Vec3 lightObject = directional ? Vec3(glm::normalize(DMat3(objectFromWorld) * DVec3(light.direction))) : Vec3(objectFromWorld * DVec4(light.position, 1.0));
  auto extruded = [&](const Vec3& p) { return directional ? lightObject : p - lightObject; };  // w = 0

  auto volume = std::make_unique<ShadowVolumeMesh>();
  ShadowVolumeMesh& vol = *volume;
  vol.instance = i;
  Mesh& vm = vol.mesh;
  vm.name = mesh.name + " (shadow volume)";
  // Finite vertices are copied verbatim (the near caps must transform bit-identically), and
  // each gets an extruded twin at infinity.
  vm.positions = mesh.positions;
  vol.w.assign(mesh.positions.size(), 1.0f);
  const uint32_t n = static_cast<uint32_t>(mesh.positions.size());
  if (!directional) {
    for (uint32_t v = 0; v < n; ++v) { vm.positions.push_back(extruded(mesh.positions[v])); vol.w.push_back(0.0f); }
  } else {
    vm.positions.push_back(lightObject);
    vol.w.push_back(0.0f);
  }
  auto atInfinity = [&](uint32_t v) { return directional ? n : n + v; };

  // The set S of oriented triangles whose region behind them (from the light) is in shadow.
  // A closed mesh with the light outside: its light-facing triangles (a point on the dark side
  // is then inside the volume, as a shadow ray from it finds the mesh). With the light inside
  // (winding number 1), the light-facing set misses the first crossing: use the light-averted
  // triangles, turned towards the light.
  const bool closed = adj.closed;
  const bool lightInside = closed && !directional && windingNumber(mesh, lightObject) > 0.5;
  if (!closed) ++out.openCasters;
  std::unordered_map<uint64_t, int> net;  // welded edge → net directed multiplicity (a<b positive)
  std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> representative;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    uint32_t v[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
    uint32_t w[3] = {adj.weld[v[0]], adj.weld[v[1]], adj.weld[v[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) continue;
    const Vec3 &a = mesh.positions[v[0]], &b = mesh.positions[v[1]], &c = mesh.positions[v[2]];
    const DVec3 nrm = glm::cross(DVec3(b) - DVec3(a), DVec3(c) - DVec3(a));
    const DVec3 toLight = directional ? -DVec3(lightObject) : DVec3(lightObject) - DVec3(a);
    const double facing = glm::dot(nrm, toLight);
    if (closed && !lightInside && !(facing > 0.0)) continue;  // closed: only the light-facing triangles
    if (closed && lightInside && !(facing < 0.0)) continue;   // … or only the averted ones
    if (!closed && facing == 0.0) continue;   // edge-on to the light: casts nothing
    if (facing < 0.0) { std::swap(v[1], v[2]); std::swap(w[1], w[2]); }  // turned to face the light
    // Near cap, and the far cap reversed at infinity.
    vm.indices.insert(vm.indices.end(), {v[0], v[1], v[2]});
    if (!directional) vm.indices.insert(vm.indices.end(), {atInfinity(v[0]), atInfinity(v[2]), atInfinity(v[1])});
    for (int k = 0; k < 3; ++k) {
      const uint64_t key = edgeKey(w[k], w[(k + 1) % 3]);
      net[key] += w[k] < w[(k + 1) % 3] ? 1 : -1;
      auto& rep = representative[key];
      if (w[k] < w[(k + 1) % 3]) rep = {v[k], v[(k + 1) % 3]};
      else rep = {v[(k + 1) % 3], v[k]};
    }
  }
  // Sides: each edge of S not cancelled by an oppositely directed neighbour, extruded. For an
  // edge a→b of S the outward side is (b, a, a∞), (b, a∞, b∞).
  for (const auto& [key, count] : net) {
    if (count == 0) continue;
    auto [lo, hi] = representative[key];
    uint32_t a = count > 0 ? lo : hi, b = count > 0 ? hi : lo;
    for (int k = 0; k < std::abs(count); ++k) {
      ++out.silhouetteEdges;
      if (directional) {
        vm.indices.insert(vm.indices.end(), {b, a, atInfinity(a)});
      } else {
        vm.indices.insert(vm.indices.end(), {b, a, atInfinity(a), b, atInfinity(a), atInfinity(b)});
      }
    }
  }
  return volume;
}

ShadowVolumes buildShadowVolumes(const Scene& scene, const View& view, const Light& light, const std::vector<MeshAdjacency>& adjacency) {
  ShadowVolumes out;
  const Vec3 lightRender = Vec3(view.renderFromWorld * DVec4(light.position, 1.0));
  const Camera& cam = scene.camera;
  const float aspect = float(scene.film.width) / float(scene.film.height);
  const float tanY = cam.projection == Projection::Perspective ? std::tan(glm::radians(cam.fovYDegrees) * 0.5f) : 0.0f;
  const float nearRadius = cam.projection == Projection::Perspective ? cam.near * std::sqrt(1.0f + tanY * tanY * (1.0f + aspect * aspect))
                                                                     : 0.5f * cam.orthoHeight * std::sqrt(1.0f + aspect * aspect);
  bool cameraInside = false;
  out.volumes.reserve(scene.instances.size());
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = *scene.meshes[inst.mesh];
    const MeshAdjacency& adj = adjacency[inst.mesh];
    if (mesh.triangleCount() == 0) continue;
    std::unique_ptr<ShadowVolumeMesh> volume = instanceVolume(inst, i, mesh, adj, light, out);
    Mesh& vm = volume->mesh;
    if (vm.indices.empty()) continue;
    out.triangles += vm.triangleCount();
    vm.bounds = mesh.bounds;
    const Mat4 renderFromObject = view.renderFrom(inst.worldFromObject);
    cameraInside = cameraInside || cameraMayBeShadowed(light, lightRender, transformBounds(renderFromObject, mesh.bounds), nearRadius);
    out.volumes.push_back(std::move(volume));
  }
  for (const auto& volume : out.volumes) {
    const ShadowVolumeMesh& vol = *volume;
    const Instance& inst = scene.instances[vol.instance];
    DrawItem d;
    d.mesh = &vol.mesh;
    // Exactly the visibility pass's matrix (plan/render_plan.cpp), so that caps tie exactly.
    d.clipFromObject = Mat4(DMat4(view.clipFromRender) * view.renderFromWorld * inst.worldFromObject);
    d.instance = vol.instance;
    d.twoSided = true;
    d.mirrored = glm::determinant(DMat3(inst.worldFromObject)) < 0.0;
    d.vertexW = vol.w.data();
    out.draws.push_back(d);
  }
  switch (light.stencil.mode) {
    case StencilMode::ZPass: out.zFail = false; out.why = "z-pass (forced by the scene)"; break;
    case StencilMode::ZFail: out.zFail = true; out.why = "z-fail (forced by the scene)"; break;
    case StencilMode::Auto:
      out.zFail = cameraInside;
      out.why = cameraInside ? "z-fail: the camera may be inside a shadow volume" : "z-pass: the camera is outside every shadow volume";
      break;
  }
  return out;
}

PassState shadowVolumeState(bool zFail, int bits) {
  PassState s;
  s.depthTest = DepthTest::Greater;
  s.depthWrite = false;
  s.cullBackFaces = false;
  s.farClip = false;
  s.stencil.enabled = true;
  s.stencil.test = StencilTest::Always;
  s.stencil.bits = bits;
  if (zFail) {
    s.stencil.front.zfail = StencilOp::Decrement;
    s.stencil.back.zfail = StencilOp::Increment;
  } else {
    s.stencil.front.zpass = StencilOp::Increment;
    s.stencil.back.zpass = StencilOp::Decrement;
  }
  return s;
}

}  // namespace glint
