// Interpolation precision, Glint against Mesa's llvmpipe (OSMesa), on the scenes of
// tests/unit/test_interpolation.cpp: a ground plane (one triangle, and a 64×64 grid) seen at a
// grazing angle. Both get the same float render-space vertices and Glint's own float projection
// matrix; llvmpipe interpolates the render-space position as a varying and writes its depth along
// the view axis into a float target, Glint writes its depth AOV. Each is compared with the
// analytic ray–plane depth in double at pixels whose 3×3 neighbourhood both cover.
//
//   interpolation_vs_llvmpipe [--width 320 --height 240]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "osmesa_gl.h"
#include "render/renderer.h"
#include "scene/json_source.h"
#include "scene/scene_parser.h"

using namespace glint;

namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 clipFromRender;
out vec3 renderPos;
void main() { renderPos = position; gl_Position = clipFromRender * vec4(position, 1.0); })";
const char* kFragmentShader = R"(#version 330 core
in vec3 renderPos;
uniform vec3 forward;
out vec4 color;
void main() { color = vec4(dot(renderPos, forward), 0.0, 0.0, 1.0); })";

// llvmpipe's depth along the view axis per pixel (rows top-down, as Glint's film), −1 where uncovered.
std::vector<float> llvmpipeDepth(const Scene& scene) {
  const int w = scene.film.width, h = scene.film.height;
  const bench::OsmesaTarget target = bench::makeFloatTarget(w, h, false);
  const GLuint prog = bench::useProgram(kVertexShader, kFragmentShader);
  // The vertices as Glint's shade pass has them: float render space from the float transform.
  const View view = makeView(scene.camera, w, h);
  const Instance& inst = scene.instances[0];
  const Mesh& mesh = *scene.meshes[inst.mesh];
  const Mat4 renderFromObject = view.renderFrom(inst.worldFromObject);
  std::vector<float> positions;
  for (const Vec3& p : mesh.positions) {
    const Vec3 r(renderFromObject * Vec4(p, 1.0f));
    positions.insert(positions.end(), {r.x, r.y, r.z});
  }
  GLuint vao, vbo, ibo;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(positions.size() * sizeof(float)), positions.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  glEnableVertexAttribArray(0);
  glGenBuffers(1, &ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * 4), mesh.indices.data(), GL_STATIC_DRAW);
  glUniformMatrix4fv(glGetUniformLocation(prog, "clipFromRender"), 1, GL_FALSE, &view.clipFromRender[0][0]);
  glUniform3fv(glGetUniformLocation(prog, "forward"), 1, &view.forward[0]);
  glViewport(0, 0, w, h);
  glDisable(GL_DEPTH_TEST);  // one plane: nothing to occlude
  glDisable(GL_CULL_FACE);
  glClearColor(-1, -1, -1, -1);
  glClear(GL_COLOR_BUFFER_BIT);
  glDrawElements(GL_TRIANGLES, GLsizei(mesh.indices.size()), GL_UNSIGNED_INT, nullptr);
  std::vector<float> rgba(size_t(w) * h * 4), depth(size_t(w) * h);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
  glFinish();
  for (int y = 0; y < h; ++y)  // GL's rows run bottom-up
    for (int x = 0; x < w; ++x) depth[size_t(y) * w + x] = rgba[(size_t(h - 1 - y) * w + x) * 4];
  OSMesaDestroyContext(target.context);
  return depth;
}

struct Errors { std::vector<double> glint, llvmpipe; };

// Relative errors against the analytic depth: with the camera-space direction (x, y, −1) the
// ray parameter t to the plane y = 0 is the depth along the view axis.
Errors depthErrors(const Scene& scene, const Film& film, const std::vector<float>& gl) {
  const Camera& cam = scene.camera;
  const double tanHalf = std::tan(cam.fovYDegrees * M_PI / 360.0), aspect = double(film.width) / film.height;
  const DVec3 eye(cam.worldFromCamera[3]);
  const DMat3 axes(cam.worldFromCamera);
  Errors e;
  for (int y = 1; y + 1 < film.height; ++y)
    for (int x = 1; x + 1 < film.width; ++x) {
      bool interior = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t i = film.index(x + dx, y + dy);
          interior = interior && film.alpha[i] == 1.0f && gl[i] >= 0.0f;
        }
      if (!interior) continue;
      const double nx = (x + 0.5) / film.width * 2.0 - 1.0, ny = 1.0 - (y + 0.5) / film.height * 2.0;
      const DVec3 dir = axes * DVec3(nx * tanHalf * aspect, ny * tanHalf, -1.0);
      const double t = -eye.y / dir.y;
      const size_t i = film.index(x, y);
      e.glint.push_back(std::abs(double(film.depth[i]) - t) / t);
      e.llvmpipe.push_back(std::abs(double(gl[i]) - t) / t);
    }
  return e;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  int width = 320, height = 240;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--width") width = std::atoi(argv[i + 1]);
    else if (a == "--height") height = std::atoi(argv[i + 1]);
  }
  const std::pair<const char*, const char*> shapes[] = {
      {"one triangle", R"({"type": "mesh", "positions": [-30, 0, 8, 30, 0, 8, 0, 0, -60]})"},
      {"64x64 grid", R"({"type": "plane", "size": 24, "subdivisions": 64})"}};
  std::printf("%-14s %9s %14s %14s %14s %14s\n", "mesh", "pixels", "glint median", "llvmpipe med.", "glint p99", "llvmpipe p99");
  for (const auto& [name, shape] : shapes) {
    const std::string text = R"({"glint": 1, "film": {"width": )" + std::to_string(width) + R"(, "height": )" + std::to_string(height) +
                             R"(, "aovs": ["depth"], "pixel_type": "float"},
      "camera": {"fov": 50, "look_at": {"eye": [0.37, 1.3, 4.1], "target": [-0.2, 0, -3], "up": [0, 1, 0]}},
      "objects": [{"shape": )" + std::string(shape) + R"(}], "lights": [{"type": "point", "position": [0, 1, 0]}]})";
    JsonSource doc = JsonSource::parse(text, "<bench>");
    const Scene scene = parseScene(doc, ".");
    const Film film = renderScene(scene).film;
    const Errors e = depthErrors(scene, film, llvmpipeDepth(scene));
    std::printf("%-14s %9zu %14.3g %14.3g %14.3g %14.3g\n", name, e.glint.size(), quantile(e.glint, 0.5), quantile(e.llvmpipe, 0.5),
                quantile(e.glint, 0.99), quantile(e.llvmpipe, 0.99));
  }
  return 0;
}
