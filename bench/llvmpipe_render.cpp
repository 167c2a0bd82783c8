// The llvmpipe twin of `glint render` for bench/process_vs_llvmpipe: one process that does what a
// user's OpenGL program does for one image of bench_scene.h's lit sphere — create an OSMesa
// context (llvmpipe, LP_NUM_THREADS threads), compile the shaders, build and upload the sphere,
// draw once, read the float image back, and write it with OpenImageIO as a half-float, zip EXR
// (the file `glint render` writes by default).
//
//   llvmpipe_render TESSELLATION WIDTH HEIGHT OUT.exr
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_scene.h"
#include "lit_sphere_glsl.h"
#include "osmesa_gl.h"

using namespace glint;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: llvmpipe_render TESSELLATION WIDTH HEIGHT OUT.exr\n");
    return 2;
  }
  const int t = std::atoi(argv[1]), w = std::atoi(argv[2]), h = std::atoi(argv[3]);
  const Scene scene = litSphereScene(t, w, h);
  const bench::OsmesaTarget target = bench::makeFloatTarget(w, h, true);
  const GLuint prog = bench::useProgram(kVertexShader, kFragmentShader);
  const Mesh& mesh = *scene.meshes[0];
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 8);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 6; ++k) interleaved.push_back(k < 3 ? mesh.positions[i][k] : mesh.normals[i][k - 3]);
    interleaved.insert(interleaved.end(), {mesh.uvs[i].x, mesh.uvs[i].y});
  }
  GLuint vao, vbo, ibo;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(interleaved.size() * sizeof(float)), interleaved.data(), GL_STATIC_DRAW);
  for (GLuint a = 0; a < 3; ++a) {
    glVertexAttribPointer(a, a == 2 ? 2 : 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(size_t(a) * 3 * sizeof(float)));
    glEnableVertexAttribArray(a);
  }
  glGenBuffers(1, &ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * 4), mesh.indices.data(), GL_STATIC_DRAW);
  glUniform1i(glGetUniformLocation(prog, "textured"), 0);
  setLitSphereState(prog, scene, w, h);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glDrawElements(GL_TRIANGLES, GLsizei(mesh.indices.size()), GL_UNSIGNED_INT, nullptr);
  std::vector<float> rgba(size_t(w) * size_t(h) * 4);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
  glFinish();
  OSMesaDestroyContext(target.context);
  // GL's rows run bottom-up; the file's top-down.
  OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::HALF);
  spec.attribute("compression", "zip");
  auto out = OIIO::ImageOutput::create(argv[4]);
  if (!out || !out->open(argv[4], spec)) {
    std::fprintf(stderr, "cannot write %s: %s\n", argv[4], OIIO::geterror().c_str());
    return 1;
  }
  const size_t row = size_t(w) * 4;
  const bool ok = out->write_image(OIIO::TypeDesc::FLOAT, rgba.data() + (size_t(h) - 1) * row, OIIO::AutoStride, -OIIO::stride_t(row * sizeof(float)));
  return ok && out->close() ? 0 : 1;
}
