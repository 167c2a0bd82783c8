// The camera as the passes need it: matrices for the film's aspect ratio.
#pragma once
#include "scene/scene.h"

namespace glint {

// Render space: world space translated so that the camera sits at the origin (pbrt-v4's
// "camera-world" space). Every pass works in it, in float, after the scene's double-precision
// transforms have been combined with renderFromWorld in double: a scene placed at 1e6 renders
// as well as one at the origin.
struct View {
  DMat4 renderFromWorld{1.0};
  Mat4 clipFromRender{1.0f};
  Vec3 eye{0.0f};                   // in render space: the origin
  Vec3 forward{0.0f, 0.0f, -1.0f};  // unit view direction
  Projection projection = Projection::Perspective;
  float near = 0.1f, far = 1000.0f;

  Mat4 renderFrom(const DMat4& worldFromObject) const { return Mat4(renderFromWorld * worldFromObject); }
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
  const DVec3 eyeWorld(c.worldFromCamera[3]);
  v.renderFromWorld = glm::translate(DMat4(1.0), -eyeWorld);
  const DMat4 cameraFromRender = glm::inverse(c.worldFromCamera) * glm::translate(DMat4(1.0), eyeWorld);
  v.clipFromRender = Mat4(DMat4(clipFromCamera(c, static_cast<float>(width) / static_cast<float>(height))) * cameraFromRender);
  DVec3 f = -DVec3(c.worldFromCamera[2]);
  double len = glm::length(f);
  v.forward = len > 0.0 ? Vec3(f / len) : Vec3(0, 0, -1);
  return v;
}

}  // namespace glint
