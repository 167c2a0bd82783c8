// The GLSL twin of bench_scene.h's lit sphere (per-pixel Blinn-Phong, a spot light with exponent
// 15, cutoff 40° and quadratic attenuation, exp fog), shared by the llvmpipe benchmarks.
#pragma once
#include <GL/gl.h>
#include <GL/glext.h>

#include "scene/scene.h"

namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 texcoord;
uniform mat4 clipFromWorld;
out vec3 worldPos;
out vec3 worldNormal;
out vec2 uv;
void main() { worldPos = position; worldNormal = normal; uv = texcoord; gl_Position = clipFromWorld * vec4(position, 1.0); })";

const char* kFragmentShader = R"(#version 330 core
in vec3 worldPos;
in vec3 worldNormal;
in vec2 uv;
uniform vec3 eye, lightPos, spotDir;
uniform bool textured;
uniform sampler2D diffuseMap;
out vec4 color;
void main() {
  vec3 n = normalize(worldNormal);
  vec3 v = normalize(eye - worldPos);
  vec3 toL = lightPos - worldPos;
  float d = length(toL);
  vec3 l = toL / d;
  float att = 1.0 / (1.0 + 0.05 * d * d);
  float cosA = dot(-l, spotDir);
  float spot = cosA >= cos(radians(40.0)) ? pow(max(cosA, 0.0), 15.0) : 0.0;
  vec3 h = normalize(l + v);
  vec3 kd = textured ? texture(diffuseMap, uv).rgb : vec3(0.7, 0.6, 0.5);
  vec3 c = vec3(0.2) * vec3(0.1)
         + (kd * max(dot(n, l), 0.0) + vec3(0.5) * pow(max(dot(n, h), 0.0), 32.0)) * att * spot;
  float z = dot(worldPos - eye, vec3(0.0, 0.0, -1.0));
  float f = clamp(exp(-0.1 * z), 0.0, 1.0);
  color = vec4(c * f, 1.0);
})";

// The shaders' uniforms for the scene's camera and spot light (lights[1]), and OpenGL's state for
// it: the standard projection with depth test LESS, back faces culled.
inline void setLitSphereState(GLuint prog, const glint::Scene& scene, int w, int h) {
  using namespace glint;
  const Mat4 proj = glm::perspective(glm::radians(scene.camera.fovYDegrees), float(w) / float(h), scene.camera.near, scene.camera.far);
  const Mat4 clipFromWorld = proj * Mat4(glm::inverse(scene.camera.worldFromCamera));
  glUniformMatrix4fv(glGetUniformLocation(prog, "clipFromWorld"), 1, GL_FALSE, &clipFromWorld[0][0]);
  const Vec3 eye(scene.camera.worldFromCamera[3]), lightPos(scene.lights[1].position);
  glUniform3fv(glGetUniformLocation(prog, "eye"), 1, &eye[0]);
  glUniform3fv(glGetUniformLocation(prog, "lightPos"), 1, &lightPos[0]);
  glUniform3fv(glGetUniformLocation(prog, "spotDir"), 1, &scene.lights[1].direction[0]);
  glViewport(0, 0, w, h);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
}

}  // namespace
