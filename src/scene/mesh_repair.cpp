#include "scene/mesh_repair.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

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

// A triangle's unnormalized normal and its length (twice its area), in double: float cross
// products of large coordinates can overflow to inf.
static DVec3 faceNormal(const Mesh& mesh, uint32_t a, uint32_t b, uint32_t c, double& area2) {
  DVec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
  DVec3 n = glm::cross(pb - pa, pc - pa);
  area2 = glm::length(n);
  return n;
}

// Missing normals are computed, and bad ones (zero, NaN, Inf) replaced, from the area-weighted
// normals of the kept faces around each vertex; good ones are normalized.
static void repairNormals(Mesh& mesh, RepairReport& rep) {
  const size_t nv = mesh.positions.size();
  bool hadNormals = mesh.normals.size() == nv;
  if (!hadNormals) {
    mesh.normals.assign(nv, Vec3(0.0f));
    rep.normalsComputed = nv;
  }
  auto badNormal = [](const Vec3& n) {
    const float len = glm::length(n);
    return !(len > 1e-20f) || !std::isfinite(len);
  };
  // Area-weighted face normals accumulate into the vertices whose normal is missing or bad; they
  // are summed only if some vertex needs them (a mesh with good normals skips this pass).
  std::vector<Vec3> faceSum;
  if (!hadNormals || std::any_of(mesh.normals.begin(), mesh.normals.end(), badNormal)) {
    faceSum.assign(nv, Vec3(0.0f));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
      const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
      double area2 = 0.0;
      const DVec3 n = faceNormal(mesh, a, b, c, area2);
      // The weight is capped so that it stays finite in float.
      Vec3 nf = Vec3(n / area2) * static_cast<float>(std::min(area2, 1e30));
      faceSum[a] += nf; faceSum[b] += nf; faceSum[c] += nf;
    }
  }
  std::atomic<size_t> repaired{0};
  tbb::parallel_for(size_t(0), nv, [&](size_t i) {
    Vec3& n = mesh.normals[i];
    float len = glm::length(n);
    bool bad = !(len > 1e-20f) || !std::isfinite(len);
    if (bad || !hadNormals) {
      if (hadNormals) repaired.fetch_add(1, std::memory_order_relaxed);
      Vec3 s = faceSum[i];
      float sl = glm::length(s);
      // A vertex used by no (kept) face, or by faces that cancel, gets +Z: it is never drawn
      // or its normal is arbitrary anyway.
      n = (sl > 0.0f && std::isfinite(sl)) ? s / sl : Vec3(0, 0, 1);
    } else {
      n /= len;
    }
  });
  rep.normalsRepaired += repaired.load();
}

RepairReport repairMesh(Mesh& mesh) {
  RepairReport rep;
  const size_t nv = mesh.positions.size();
  std::vector<char> finite(nv);
  tbb::parallel_for(size_t(0), nv, [&](size_t i) { finite[i] = isFinite(mesh.positions[i]); });
  // Each triangle's verdict in parallel; the counts, the kept list and the face normals' sums
  // follow serially in triangle order, so the result is the same bits whatever the thread count.
  enum Verdict : char { Kept, BadIndex, RepeatedIndex, NonFinite, ZeroArea };
  const size_t nt = mesh.indices.size() / 3;
  std::vector<char> verdict(nt);
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
    double area2 = 0.0;
    if (a >= nv || b >= nv || c >= nv) verdict[t] = BadIndex;
    else if (a == b || b == c || a == c) verdict[t] = RepeatedIndex;
    else if (!finite[a] || !finite[b] || !finite[c]) verdict[t] = NonFinite;
    else {
      (void)faceNormal(mesh, a, b, c, area2);
      verdict[t] = area2 > 0.0 && std::isfinite(area2) ? Kept : ZeroArea;
    }
  });
  const bool allKept = mesh.indices.size() % 3 == 0 && std::all_of(verdict.begin(), verdict.end(), [](char v) { return v == Kept; });
  FrameVector<uint32_t> kept;
  kept.reserve(allKept ? 0 : mesh.indices.size());  // nothing to drop: the indices stay as they are
  for (size_t t = 0; t < nt && !allKept; ++t) {
    switch (verdict[t]) {
      case BadIndex: ++rep.badIndex; break;
      case RepeatedIndex: ++rep.repeatedIndex; break;
      case NonFinite: ++rep.nonFiniteVertex; break;
      case ZeroArea: ++rep.zeroArea; break;
      default: kept.insert(kept.end(), {mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]});
    }
  }
  if (mesh.indices.size() % 3 != 0) rep.badIndex += 1;  // trailing partial triangle
  if (!allKept) mesh.indices.swap(kept);

  repairNormals(mesh, rep);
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
