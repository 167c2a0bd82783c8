#include "shading/material_eval.h"

#include <algorithm>

#include "scene/pbr_mapping.h"

namespace glint {

void triangleUvFrame(const Vec3 p[3], const Vec2 uv[3], Vec3& dpdu, Vec3& dpdv) {
  const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
  const Vec2 d1 = uv[1] - uv[0], d2 = uv[2] - uv[0];
  const float det = d1.x * d2.y - d1.y * d2.x;
  // Relative test: a UV area that is a rounding error of the UV magnitudes is degenerate.
  const float mag = std::max({std::abs(d1.x * d2.y), std::abs(d1.y * d2.x), 1e-30f});
  if (!(std::abs(det) > 1e-6f * mag) || !std::isfinite(det)) {
    dpdu = dpdv = Vec3(0.0f);
    return;
  }
  const float inv = 1.0f / det;
  dpdu = (e1 * d2.y - e2 * d1.y) * inv;
  dpdv = (e2 * d1.x - e1 * d2.x) * inv;
  if (!isFinite(dpdu) || !isFinite(dpdv)) dpdu = dpdv = Vec3(0.0f);
}

namespace {

Vec4 lookup(const Scene& scene, const TextureBinding& b, const TexturePoint& tp) {
  return evaluateTexture(scene.textures[size_t(b.texture)], b, tp);
}

// Unit vector along v made perpendicular to unit n; `fallback` when v has no such component.
Vec3 perpendicular(const Vec3& v, const Vec3& n) {
  Vec3 t = v - n * glm::dot(n, v);
  float len = glm::length(t);
  if (len > 1e-12f && std::isfinite(len)) return t / len;
  // Any unit vector perpendicular to n (Duff et al.'s branchless basis).
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
  return Vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
}

Vec3 normalizedOr(const Vec3& v, const Vec3& fallback) {
  float len = glm::length(v);
  return len > 0.0f && std::isfinite(len) ? v / len : fallback;
}

}  // namespace

namespace {
// glTF metallic-roughness at a point (Material::pbr, scene/pbr_mapping.h): base colour, metallic
// (blue) and roughness (green) from their textures × factors × the vertex colour, then the
// Blinn-Phong terms; occlusion (red) scales the ambient term (M_D + F0) by 1 + strength·(R − 1).
void evaluatePbr(const Scene& scene, const Material& m, const TexturePoint& tp, ShadedMaterial& s) {
  const PbrTerms& p = m.pbr;
  Rgb base = p.baseColorFactor * Rgb(tp.color);
  if (p.baseColor.bound()) base *= Rgb(lookup(scene, p.baseColor, tp));
  float metallic = p.metallicFactor, roughness = p.roughnessFactor;
  if (p.metallicRoughness.bound()) {
    const Vec4 t = lookup(scene, p.metallicRoughness, tp);
    roughness *= t.y;
    metallic *= t.z;
  }
  const BlinnPhongTerms bp = blinnPhongFromPbr(isFinite(base) ? base : Rgb(0.0f), metallic, roughness);
  s.diffuse = bp.diffuse;
  s.specular = bp.specular;
  s.shininess = bp.shininess;
  float occlusion = 1.0f;
  if (p.occlusion.bound()) occlusion = 1.0f + p.occlusionStrength * (lookup(scene, p.occlusion, tp).x - 1.0f);
  s.ambient = bp.ambient * (std::isfinite(occlusion) ? std::clamp(occlusion, 0.0f, 1.0f) : 1.0f);
}
}  // namespace

ShadedMaterial evaluateMaterial(const Scene& scene, const Material& m, const TexturePoint& tp) {
  ShadedMaterial s(m);
  const auto& maps = m.maps;
  if (m.pbr.enabled) {
    evaluatePbr(scene, m, tp, s);
  } else {
    // Glint's own materials: a vertex colour multiplies the diffuse and ambient terms.
    s.ambient *= Rgb(tp.color);
    s.diffuse *= Rgb(tp.color);
  }
  if (maps[kMapAmbient].bound()) s.ambient *= Rgb(lookup(scene, maps[kMapAmbient], tp));
  if (maps[kMapDiffuse].bound()) s.diffuse *= Rgb(lookup(scene, maps[kMapDiffuse], tp));
  if (maps[kMapSpecular].bound()) s.specular *= Rgb(lookup(scene, maps[kMapSpecular], tp));
  // A texture value can be anything an image holds (negative, NaN in a hostile EXR): exponents
  // stay ≥ 0 and finite, colours stay ≥ 0.
  if (maps[kMapShininess].bound()) {
    float e = s.shininess * lookup(scene, maps[kMapShininess], tp).x;
    s.shininess = std::isfinite(e) ? std::max(0.0f, e) : 0.0f;
  }
  if (maps[kMapEmission].bound()) s.emission *= Rgb(lookup(scene, maps[kMapEmission], tp));
  if (maps[kMapReflectivity].bound()) s.reflectivity *= Rgb(lookup(scene, maps[kMapReflectivity], tp));
  for (Rgb* c : {&s.ambient, &s.diffuse, &s.specular, &s.emission, &s.reflectivity}) {
    *c = glm::max(*c, Rgb(0.0f));
    if (!isFinite(*c)) *c = Rgb(0.0f);
  }
  return s;
}

Vec3 mapNormal(const Scene& scene, const Material& m, const TexturePoint& tp, const SurfaceFrame& frame, const Vec3& n) {
  if (m.normalMap.bound()) {
    Vec4 t = lookup(scene, m.normalMap, tp);
    Vec3 tn(2.0f * t.x - 1.0f, 2.0f * t.y - 1.0f, 2.0f * t.z - 1.0f);
    tn.x *= m.normalScale;
    tn.y *= m.normalScale;
    Vec3 T, B;
    if (frame.tangent.w != 0.0f) {
      T = perpendicular(Vec3(frame.tangent), n);
      B = frame.tangent.w * glm::cross(n, T);
    } else {
      // B points to the image's top, i.e. along −∂p/∂v (glTF's v grows down the image); its
      // handedness follows the UVs, so mirrored UVs mirror the frame.
      T = perpendicular(frame.dpdu, n);
      B = glm::cross(n, T);
      if (glm::dot(B, -frame.dpdv) < 0.0f) B = -B;
    }
    return normalizedOr(tn.x * T + tn.y * B + tn.z * n, n);
  }
  if (m.heightMap.bound()) {
    // The lecture: n ∝ (h(uv − (ε,0)) − h(uv), h(uv − (0,ε)) − h(uv), 1) in M = (u, v, w), the
    // polygon's directions of increasing u and v and its normal. Scaled by strength/ε so that
    // the result is the normal of the height field strength·h over the UV plane and does not
    // depend on ε (beyond the finite difference's own error).
    const Texture& tex = scene.textures[size_t(m.heightMap.texture)];
    float eu = m.heightEpsilon, ev = m.heightEpsilon;
    if (eu == 0.0f) {
      eu = tex.image ? 1.0f / float(tex.image->width()) : 1e-3f;
      ev = tex.image ? 1.0f / float(tex.image->height()) : 1e-3f;
    }
    TexturePoint pu = tp, pv = tp;
    pu.uv.x -= eu;
    pv.uv.y -= ev;
    const float h = lookup(scene, m.heightMap, tp).x;
    const float hu = lookup(scene, m.heightMap, pu).x, hv = lookup(scene, m.heightMap, pv).x;
    const float k = m.heightStrength;
    Vec3 tn(k * (hu - h) / eu, k * (hv - h) / ev, 1.0f);
    if (!isFinite(tn)) return n;
    const Vec3 U = perpendicular(frame.dpdu, n);
    // v direction: ∂p/∂v made perpendicular to n and u (the lecture's M is orthonormal).
    Vec3 V = frame.dpdv - n * glm::dot(n, frame.dpdv) - U * glm::dot(U, frame.dpdv);
    V = normalizedOr(V, glm::cross(n, U));
    return normalizedOr(tn.x * U + tn.y * V + tn.z * n, n);
  }
  return n;
}

}  // namespace glint
