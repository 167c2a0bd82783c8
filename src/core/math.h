// Vector and matrix types used throughout Glint (glm, column vectors, column-major storage).
#pragma once
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <cmath>
#include <cstdint>
#include <limits>

namespace glint {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Mat3 = glm::mat3;
using Mat4 = glm::mat4;
using DVec3 = glm::dvec3;
using DVec2 = glm::dvec2;
using DVec4 = glm::dvec4;
using DMat4 = glm::dmat4;
using DMat3 = glm::dmat3;

// An RGB triple of linear radiance / reflectance.
using Rgb = glm::vec3;

inline bool isFinite(float x) { return std::isfinite(x); }
inline bool isFinite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline bool isFinite(const Vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }
inline bool isFinite(const Mat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

// Axis-aligned bounding box; empty when lo > hi.
struct Bounds3 {
  Vec3 lo{std::numeric_limits<float>::infinity()};
  Vec3 hi{-std::numeric_limits<float>::infinity()};
  bool empty() const { return lo.x > hi.x; }
  void extend(const Vec3& p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
  void extend(const Bounds3& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }
  Vec3 center() const { return 0.5f * (lo + hi); }
  Vec3 extent() const { return hi - lo; }
};

inline Bounds3 transformBounds(const Mat4& m, const Bounds3& b) {
  Bounds3 out;
  if (b.empty()) return out;
  for (int i = 0; i < 8; ++i) {
    Vec3 c{(i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z};
    out.extend(Vec3(m * Vec4(c, 1.0f)));
  }
  return out;
}

// Normal matrix: inverse transpose of the upper 3x3, up to a positive scale (normals are
// renormalised after transforming). Computed as the cofactor matrix, det·M^−T, which also exists
// for a singular matrix (a zero scale); its sign is corrected so that a mirroring transform
// (det < 0) keeps outward normals outward.
inline Mat3 normalMatrix(const Mat4& m) {
  Mat3 a(m);
  Mat3 cof;
  cof[0] = glm::cross(a[1], a[2]);
  cof[1] = glm::cross(a[2], a[0]);
  cof[2] = glm::cross(a[0], a[1]);
  return glm::determinant(a) < 0.0f ? -cof : cof;
}

// The six 90° views of a cube around a point, in the order +X −X +Y −Y +Z −Z (OpenEXR's and
// OpenGL's face order): the view direction and its up vector. Shared by environment probes and
// point-light shadow maps.
struct CubeFaceView {
  Vec3 forward, up;
};
inline constexpr CubeFaceView kCubeFaceViews[6] = {{{1, 0, 0}, {0, 1, 0}}, {{-1, 0, 0}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, -1}},
                                                   {{0, -1, 0}, {0, 0, 1}}, {{0, 0, 1}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}}};

// The face whose view contains direction d: its major axis (ties go to x, then y).
inline int cubeFaceOf(const Vec3& d) {
  const float ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  if (ax >= ay && ax >= az) return d.x > 0 ? 0 : 1;
  if (ay >= az) return d.y > 0 ? 2 : 3;
  return d.z > 0 ? 4 : 5;
}

// A transform with a negative determinant mirrors: it reverses the winding of every triangle.
inline bool mirrors(const Mat4& m) { return glm::determinant(Mat3(m)) < 0.0f; }

}  // namespace glint
