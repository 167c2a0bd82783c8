// The benchmarks' shared scene: a lit UV sphere filling ~25 % of the frame (eye at (0, 0, 3.3)
// looking down −Z), per-pixel Blinn-Phong with an ambient and a spot light (exponent 15, cutoff
// 40°, quadratic attenuation), exp fog. raster_vs_llvmpipe's GLSL mirrors it.
#pragma once
#include "scene/builtin_shapes.h"
#include "scene/scene.h"

namespace glint {

// A UV sphere of tessellation t has about t² triangles.
inline Scene litSphereScene(int tessellation, int width, int height, ShadowTechnique shadow = ShadowTechnique::None) {
  Scene s;
  s.film.width = width;
  s.film.height = height;
  s.film.pixelType = PixelType::Float;
  s.film.background = Rgb(0.0f);
  s.camera.fovYDegrees = 45.0f;
  s.camera.near = 0.1f;
  s.camera.far = 100.0f;
  DMat4 m(1.0);
  m[3] = DVec4(0, 0, 3.3, 1);  // eye at (0, 0, 3.3) looking down −Z: the sphere fills ~25 % of the frame
  s.camera.worldFromCamera = m;
  Material mat;
  mat.ambient = Rgb(0.1f);
  mat.diffuse = Rgb(0.7f, 0.6f, 0.5f);
  mat.specular = Rgb(0.5f);
  mat.shininess = 32.0f;
  s.materials.push_back(mat);
  Light amb;
  amb.type = LightType::Ambient;
  amb.diffuse = Rgb(0.2f);
  Light spot;
  spot.type = LightType::Spot;
  spot.position = Vec3(2, 3, 4);
  spot.direction = glm::normalize(-Vec3(spot.position));
  spot.cutoffDegrees = 40.0f;
  spot.spotExponent = 15.0f;
  spot.attenuation = {1.0f, 0.0f, 0.05f};
  spot.shadow = shadow;
  s.lights = {amb, spot};
  s.fog.mode = FogMode::Exp;
  s.fog.density = 0.1f;
  s.fog.color = Rgb(0.0f);
  s.meshes.push_back(std::make_shared<const Mesh>(makeSphere(1.0f, tessellation)));
  s.instances.push_back({"sphere", 0, 0, DMat4(1.0)});
  return s;
}

}  // namespace glint
