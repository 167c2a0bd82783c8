#include "scene/mesh_repair.h"

#include <fmt/format.h>

#include <algorithm>

namespace glint {

std::string RepairReport::describe() const {
  std::string s;
  auto add = [&](size_t n, const char* what) {
    if (n) s += (s.empty() ? "" : ", ") + fmt::format("{} {}", n, what);
  };
  add(badIndex, "triangles with an index out of range dropped");
  add(repeatedIndex, "triangles with a repeated index dropped");
  add(nonFiniteVertex, "triangles with a NaN/Inf vertex dropped");
  add(zeroArea, "zero-area triangles dropped");
  add(normalsRepaired, "zero-length or NaN normals recomputed");
  add(uvsRepaired, "NaN/Inf texture coordinates set to 0");
  add(colorsRepaired, "NaN/Inf or negative vertex colour components set to 1");
  return s;
}

RepairReport repairMesh(Mesh& mesh) {
  RepairReport rep;
  const size_t nv = mesh.positions.size();
  std::vector<uint32_t> kept;
  kept.reserve(mesh.indices.size());
  std::vector<char> finite(nv);
  for (size_t i = 0; i < nv; ++i) finite[i] = isFinite(mesh.positions[i]);
  // Face normals (area-weighted) accumulate into vertex normals for repair.
  std::vector<Vec3> faceSum(nv, Vec3(0.0f));
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
    if (a >= nv || b >= nv || c >= nv) { ++rep.badIndex; continue; }
    if (a == b || b == c || a == c) { ++rep.repeatedIndex; continue; }
    if (!finite[a] || !finite[b] || !finite[c]) { ++rep.nonFiniteVertex; continue; }
    // Area in double: float cross products of large coordinates can overflow to inf.
    DVec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
    DVec3 n = glm::cross(pb - pa, pc - pa);
    double area2 = glm::length(n);
    if (!(area2 > 0.0) || !std::isfinite(area2)) { ++rep.zeroArea; continue; }
    kept.insert(kept.end(), {a, b, c});
    // Area-weighted face normal; the weight is capped so that it stays finite in float.
    Vec3 nf = Vec3(n / area2) * static_cast<float>(std::min(area2, 1e30));
    faceSum[a] += nf; faceSum[b] += nf; faceSum[c] += nf;
  }
  if (mesh.indices.size() % 3 != 0) rep.badIndex += 1;  // trailing partial triangle
  mesh.indices.swap(kept);

  bool hadNormals = mesh.normals.size() == nv;
  if (!hadNormals) {
    mesh.normals.assign(nv, Vec3(0.0f));
    rep.normalsComputed = nv;
  }
  for (size_t i = 0; i < nv; ++i) {
    Vec3& n = mesh.normals[i];
    float len = glm::length(n);
    bool bad = !(len > 1e-20f) || !std::isfinite(len);
    if (bad || !hadNormals) {
      if (hadNormals) ++rep.normalsRepaired;
      Vec3 s = faceSum[i];
      float sl = glm::length(s);
      // A vertex used by no (kept) face, or by faces that cancel, gets +Z: it is never drawn
      // or its normal is arbitrary anyway.
      n = (sl > 0.0f && std::isfinite(sl)) ? s / sl : Vec3(0, 0, 1);
    } else {
      n /= len;
    }
  }
  if (!mesh.uvs.empty() && mesh.uvs.size() != nv) mesh.uvs.clear();
  if (!mesh.tangents.empty() && mesh.tangents.size() != nv) mesh.tangents.clear();
  // A non-finite tangent would poison the normal-mapping frame: zero it (the frame then falls back
  // to the UV-derived tangent's perpendicular of the normal).
  for (auto& t : mesh.tangents)
    if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z) || !std::isfinite(t.w)) t = Vec4(0.0f, 0.0f, 0.0f, 1.0f);
  for (auto& uv : mesh.uvs)
    if (!isFinite(uv)) { uv = Vec2(0.0f); ++rep.uvsRepaired; }
  if (!mesh.lightmapUvs.empty() && mesh.lightmapUvs.size() != nv) mesh.lightmapUvs.clear();
  for (auto& uv : mesh.lightmapUvs)
    if (!isFinite(uv)) { uv = Vec2(0.0f); ++rep.uvsRepaired; }

  // Vertex colours: one per vertex or none; a non-finite or negative component becomes 1 (white:
  // the colour then changes nothing), alpha is clamped to [0, 1].
  if (!mesh.colors.empty() && mesh.colors.size() != nv) mesh.colors.clear();
  for (auto& c : mesh.colors) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(c[k]) || c[k] < 0.0f) { c[k] = 1.0f; ++rep.colorsRepaired; }
    c.w = std::isfinite(c.w) ? std::clamp(c.w, 0.0f, 1.0f) : 1.0f;
  }

  mesh.bounds = Bounds3{};
  for (size_t t = 0; t < mesh.indices.size(); ++t) mesh.bounds.extend(mesh.positions[mesh.indices[t]]);
  return rep;
}

}  // namespace glint
