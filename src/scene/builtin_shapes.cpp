#include "scene/builtin_shapes.h"

#include <tbb/parallel_for.h>

#include <numbers>

namespace glint {

static void finishBounds(Mesh& m) {
  m.bounds = Bounds3{};
  for (const auto& p : m.positions) m.bounds.extend(p);
}

Mesh makePlane(float sizeX, float sizeZ, int subdivisions) {
  Mesh m;
  m.name = "plane";
  int n = std::max(1, subdivisions);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      float u = static_cast<float>(i) / n, v = static_cast<float>(j) / n;
      m.positions.push_back(Vec3((u - 0.5f) * sizeX, 0.0f, (v - 0.5f) * sizeZ));
      m.normals.push_back(Vec3(0, 1, 0));
      m.uvs.push_back(Vec2(u, 1.0f - v));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + (n + 1), d = c + 1;
      // Counter-clockwise seen from +Y.
      m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
    }
  finishBounds(m);
  return m;
}

Mesh makeBox(Vec3 size) {
  Mesh m;
  m.name = "box";
  Vec3 h = 0.5f * size;
  // For each face: normal, and two tangent axes whose cross product is the normal.
  const Vec3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const Vec3& n : normals) {
    Vec3 t = std::abs(n.y) > 0.5f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    Vec3 b = glm::cross(n, t);  // b × t = n orientation: (t, b) right-handed around n
    uint32_t base = static_cast<uint32_t>(m.positions.size());
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (auto& c : corners) {
      Vec3 p = n + c[0] * b + c[1] * t;
      m.positions.push_back(p * h);
      m.normals.push_back(n);
      m.uvs.push_back(Vec2(0.5f * (c[0] + 1), 0.5f * (c[1] + 1)));
    }
    // b × t = -n... choose winding so that the triangle faces along n.
    Vec3 e1 = m.positions[base + 1] - m.positions[base], e2 = m.positions[base + 2] - m.positions[base];
    if (glm::dot(glm::cross(e1, e2), n) > 0)
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    else
      m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
  }
  finishBounds(m);
  return m;
}

Mesh makeSphere(float radius, int tessellation) {
  Mesh m;
  m.name = "sphere";
  int segments = std::max(3, tessellation);
  int rings = std::max(2, tessellation / 2);
  const float pi = std::numbers::pi_v<float>;
  const size_t vertices = size_t(rings + 1) * size_t(segments + 1);
  // Rows in parallel (a 1 M-triangle sphere is 0.5 M vertices and 3 M indices): each row's
  // vertices and indices are written at their own offsets, so the mesh is the same bits as a
  // serial loop's whatever the thread count.
  m.positions.resize(vertices);
  m.normals.resize(vertices);
  m.uvs.resize(vertices);
  tbb::parallel_for(0, rings + 1, [&](int j) {
    float theta = pi * j / rings;  // from +Y down to −Y
    for (int i = 0; i <= segments; ++i) {
      // The seam column repeats column 0's position exactly (only its uv differs), so that the
      // mesh is closed once equal positions are welded (shadow volumes need the adjacency).
      float phi = i == segments ? 0.0f : 2.0f * pi * i / segments;
      Vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
      if (j == 0 || j == rings) n = Vec3(0, j == 0 ? 1.0f : -1.0f, 0);  // exact poles
      const size_t v = size_t(j) * size_t(segments + 1) + size_t(i);
      m.positions[v] = radius * n;
      m.normals[v] = n;
      m.uvs[v] = Vec2(static_cast<float>(i) / segments, 1.0f - static_cast<float>(j) / rings);
    }
  });
  // Row 0 and the last row have one triangle per quad (the zero-area ones at the poles are
  // skipped), the rows between two.
  auto firstIndex = [&](int j) { return j == 0 ? size_t(0) : size_t(3) * segments + size_t(j - 1) * 6 * segments; };
  m.indices.resize(firstIndex(rings - 1) + size_t(3) * segments);
  tbb::parallel_for(0, rings, [&](int j) {
    uint32_t* out = m.indices.data() + firstIndex(j);
    for (int i = 0; i < segments; ++i) {
      uint32_t a = j * (segments + 1) + i, b = a + 1, c = a + (segments + 1), d = c + 1;
      if (j != 0) out = std::copy_n(std::initializer_list<uint32_t>{a, c, b}.begin(), 3, out);
      if (j != rings - 1) out = std::copy_n(std::initializer_list<uint32_t>{b, c, d}.begin(), 3, out);
    }
  });
  // Check the winding faces outward; flip everything if not (keeps the code independent of
  // the sign conventions of phi above).
  {
    Vec3 p0 = m.positions[m.indices[0]], p1 = m.positions[m.indices[1]], p2 = m.positions[m.indices[2]];
    if (glm::dot(glm::cross(p1 - p0, p2 - p0), p0 + p1 + p2) < 0)
      for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
  }
  finishBounds(m);
  return m;
}

Mesh makeTorus(float majorRadius, float minorRadius, int tessellation) {
  Mesh m;
  m.name = "torus";
  const int segments = std::max(3, tessellation), sides = std::max(3, tessellation / 2);
  const float pi = std::numbers::pi_v<float>;
  for (int j = 0; j <= sides; ++j) {
    const float theta = j == sides ? 0.0f : 2.0f * pi * j / sides;  // around the tube; seam exact
    for (int i = 0; i <= segments; ++i) {
      const float phi = i == segments ? 0.0f : 2.0f * pi * i / segments;  // around the ring
      const Vec3 ring(std::cos(phi), 0.0f, -std::sin(phi));
      const Vec3 n = std::cos(theta) * ring + Vec3(0.0f, std::sin(theta), 0.0f);
      m.positions.push_back(majorRadius * ring + minorRadius * n);
      m.normals.push_back(n);
      m.uvs.push_back(Vec2(static_cast<float>(i) / segments, static_cast<float>(j) / sides));
    }
  }
  for (int j = 0; j < sides; ++j)
    for (int i = 0; i < segments; ++i) {
      uint32_t a = j * (segments + 1) + i, b = a + 1, c = a + (segments + 1), d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, c, b, d, c});
    }
  // Outward winding: the first triangle's normal agrees with its vertex normal.
  {
    const uint32_t* t = m.indices.data();
    Vec3 g = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    if (glm::dot(g, m.normals[t[0]] + m.normals[t[1]] + m.normals[t[2]]) < 0)
      for (size_t k = 0; k < m.indices.size(); k += 3) std::swap(m.indices[k + 1], m.indices[k + 2]);
  }
  finishBounds(m);
  return m;
}

}  // namespace glint
