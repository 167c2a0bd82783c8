// The camera as the passes need it: matrices for the film's aspect ratio.
#pragma once
#include "scene/scene.h"

namespace glint {

struct View {
  Mat4 clipFromWorld{1.0f};
  Mat4 cameraFromWorld{1.0f};
  Vec3 eye{0.0f};
  Vec3 forward{0.0f, 0.0f, -1.0f};  // unit view direction in world space
  Projection projection = Projection::Perspective;
  float near = 0.1f, far = 1000.0f;
};

// Reversed-Z projection: depth z/w is 1 at the near plane and 0 at the far plane, which spends
// float precision where perspective needs it (docs/ARCHITECTURE.md, "Depth").
inline Mat4 clipFromCamera(const Camera& c, float aspect) {
  Mat4 p(0.0f);
  const float n = c.near, f = c.far;
  if (c.projection == Projection::Perspective) {
    float cot = 1.0f / std::tan(glm::radians(c.fovYDegrees) * 0.5f);
    p[0][0] = cot / aspect;
    p[1][1] = cot;
    p[2][2] = n / (f - n);       // z_clip = (n·z + n·f) / (f − n), w_clip = −z
    p[3][2] = n * f / (f - n);
    p[2][3] = -1.0f;
  } else {
    float halfH = 0.5f * c.orthoHeight, halfW = halfH * aspect;
    p[0][0] = 1.0f / halfW;
    p[1][1] = 1.0f / halfH;
    p[2][2] = 1.0f / (f - n);     // depth = (f + z) / (f − n) = (f − t) / (f − n)
    p[3][2] = f / (f - n);
    p[3][3] = 1.0f;
  }
  return p;
}

inline View makeView(const Camera& c, int width, int height) {
  View v;
  v.projection = c.projection;
  v.near = c.near;
  v.far = c.far;
  v.cameraFromWorld = glm::inverse(c.worldFromCamera);
  v.clipFromWorld = clipFromCamera(c, static_cast<float>(width) / static_cast<float>(height)) * v.cameraFromWorld;
  v.eye = Vec3(c.worldFromCamera[3]);
  Vec3 f = -Vec3(c.worldFromCamera[2]);
  float len = glm::length(f);
  v.forward = len > 0.0f ? f / len : Vec3(0, 0, -1);
  return v;
}

}  // namespace glint
