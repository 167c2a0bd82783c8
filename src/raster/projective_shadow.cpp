#include "raster/projective_shadow.h"

#include <fmt/format.h>

#include <algorithm>

namespace glint {

DMat4 shadowProjectionMatrix(const DVec4& light, const DVec4& plane) {
  const double dot = glm::dot(plane, light);
  DMat4 m(0.0);
  // Row r, column c: dot·δ_rc − L_r·P_c (glm indexes m[column][row]).
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[c][r] = (r == c ? dot : 0.0) - light[r] * plane[c];
  return m;
}

namespace {
// Sutherland–Hodgman against one half-space s(v) ≥ 0 given per-vertex values.
struct Poly {
  DVec3 v[8];
  double s[8];
  int count = 0;
};
Poly clipAgainst(const Poly& in, const DVec4& plane, double offset) {
  Poly out;
  auto dist = [&](const DVec3& p) { return glm::dot(DVec3(plane), p) + plane.w + offset; };
  for (int i = 0; i < in.count; ++i) {
    const DVec3 &p = in.v[i], &q = in.v[(i + 1) % in.count];
    const double dp = dist(p), dq = dist(q);
    if (dp >= 0.0 && out.count < 8) out.v[out.count++] = p;
    if ((dp >= 0.0) != (dq >= 0.0) && out.count < 8) out.v[out.count++] = p + (dp / (dp - dq)) * (q - p);
  }
  return out;
}
}  // namespace

ProjectedShadows buildProjectedShadows(const Scene& scene, const View& view, const Light& light) {
  ProjectedShadows out;
  out.receiverInstances = light.projective.receiverInstances;
  const bool directional = light.type == LightType::Directional;
  // The plane and the light in render space (a translation of world space).
  const DVec3 eye = -DVec3(view.renderFromWorld[3]);
  DVec4 plane = light.projective.plane;
  plane.w += glm::dot(DVec3(plane), eye);
  const DVec4 L = directional ? DVec4(-DVec3(light.direction), 0.0) : DVec4(DVec3(view.renderFromWorld * DVec4(light.position, 1.0)), 1.0);
  double pl = glm::dot(plane, L);
  // Scale for the in-plane test: the light's distance to the plane against the scene's size.
  double scale = 1.0;
  for (const Instance& inst : scene.instances) scale = std::max(scale, glm::length(DVec3(view.renderFromWorld * inst.worldFromObject[3])));
  if (std::abs(pl) <= 1e-6 * (directional ? 1.0 : scale)) {
    out.degenerate = true;
    out.why = "the light lies in the receiver's plane: the projection is singular, no shadow drawn";
    return out;
  }
  if (pl < 0.0) { plane = -plane; pl = -pl; }  // orient the plane towards the light
  const DMat4 project = shadowProjectionMatrix(L, plane);

  std::vector<char> isReceiver(scene.instances.size(), 0);
  for (uint32_t r : out.receiverInstances) isReceiver[r] = 1;
  out.mesh = std::make_unique<Mesh>();
  Mesh& m = *out.mesh;
  m.name = "projected shadows of " + light.name;
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    if (isReceiver[i]) continue;
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = *scene.meshes[inst.mesh];
    const DMat4 renderFromObject = view.renderFromWorld * inst.worldFromObject;
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
      Poly poly;
      poly.count = 3;
      for (int k = 0; k < 3; ++k) poly.v[k] = DVec3(renderFromObject * DVec4(DVec3(mesh.positions[mesh.indices[t + k]]), 1.0));
      // Keep the part between the plane and the light: P·v ≥ 0, and P·v ≤ P·L·(1 − 1e-6) for a
      // point light (the margin keeps the projected w ≥ 1e-6·P·L, so coordinates stay finite).
      Poly above = clipAgainst(poly, plane, 0.0);
      Poly kept = directional || above.count < 3 ? above : clipAgainst(above, -plane, pl * (1.0 - 1e-6));
      if (kept.count != 3 || above.count != 3) ++out.trianglesClipped;
      if (kept.count < 3) continue;
      const uint32_t base = static_cast<uint32_t>(m.positions.size());
      for (int k = 0; k < kept.count; ++k) {
        const DVec4 h = project * DVec4(kept.v[k], 1.0);
        m.positions.push_back(Vec3(DVec3(h) / h.w));  // h.w = P·L − P·v ≥ 1e-6·P·L > 0
      }
      for (int k = 1; k + 1 < kept.count; ++k) m.indices.insert(m.indices.end(), {base, base + k, base + k + 1});
    }
  }
  for (const Vec3& p : m.positions) m.bounds.extend(p);
  if (!m.indices.empty()) {
    DrawItem d;
    d.mesh = out.mesh.get();
    d.clipFromObject = view.clipFromRender;
    d.twoSided = true;
    out.draws.push_back(d);
  }
  out.why = fmt::format("{} occluder triangles flattened{}", m.triangleCount(), out.trianglesClipped ? fmt::format(", {} cut at the plane or behind the light", out.trianglesClipped) : "");
  return out;
}

PassState projectedShadowState() {
  PassState s;
  s.depthTest = DepthTest::Always;
  s.depthWrite = false;
  s.cullBackFaces = false;
  s.stencil.enabled = true;
  s.stencil.test = StencilTest::Equal;
  s.stencil.ref = 1;
  s.stencil.bits = 8;
  s.stencil.front.zpass = s.stencil.back.zpass = StencilOp::Increment;
  return s;
}

}  // namespace glint
