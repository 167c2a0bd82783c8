#include "scene/transform_parser.h"

namespace glint {

Mat4 lookAtTransform(const JsonNode& where, Vec3 eye, Vec3 target, Vec3 up) {
  Vec3 forward = target - eye;
  float len = glm::length(forward);
  if (!(len > 0.0f) || !std::isfinite(len)) where.fail("look_at: eye and target coincide, so there is no view direction");
  forward /= len;
  Vec3 right = glm::cross(forward, up);
  float rlen = glm::length(right);
  // Singular when up is parallel to the view direction: the roll is undefined.
  if (!(rlen > 1e-6f * std::max(1.0f, glm::length(up)))) where.fail("look_at: up is zero or parallel to the view direction");
  right /= rlen;
  Vec3 trueUp = glm::cross(right, forward);
  Mat4 m(1.0f);
  m[0] = Vec4(right, 0.0f);
  m[1] = Vec4(trueUp, 0.0f);
  m[2] = Vec4(-forward, 0.0f);
  m[3] = Vec4(eye, 1.0f);
  return m;
}

static Mat4 parseRotate(const JsonNode& node) {
  ObjectReader r(node);
  Vec3 axis = r.vec3("axis", Vec3(0, 1, 0));
  double degrees = r.number("degrees", 0.0, -1e6, 1e6);
  r.finish("rotate (axis, degrees)");
  float len = glm::length(axis);
  if (!(len > 0.0f)) node.fail("rotate: the axis must not be zero");
  return glm::rotate(Mat4(1.0f), static_cast<float>(glm::radians(degrees)), axis / len);
}

static Mat4 parseOne(const JsonNode& node) {
  ObjectReader r(node);
  Mat4 m(1.0f);
  if (auto mat = r.get("matrix")) {
    std::vector<float> v = mat->floats();
    if (v.size() != 16) mat->fail("expected 16 numbers (a 4×4 matrix, row by row), found " + std::to_string(v.size()));
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col) m[col][row] = v[row * 4 + col];
    if (r.has("translate") || r.has("rotate") || r.has("scale") || r.has("look_at"))
      node.fail("a transform with \"matrix\" cannot also have translate/rotate/scale/look_at; use an array of transforms to combine them");
  } else if (auto la = r.get("look_at")) {
    ObjectReader l(*la);
    Vec3 eye = l.vec3("eye", Vec3(0, 0, 0));
    Vec3 target = l.vec3("target", Vec3(0, 0, -1));
    Vec3 up = l.vec3("up", Vec3(0, 1, 0));
    l.finish("look_at (eye, target, up)");
    m = lookAtTransform(*la, eye, target, up);
    if (r.has("translate") || r.has("rotate") || r.has("scale"))
      node.fail("a transform with \"look_at\" cannot also have translate/rotate/scale; use an array of transforms to combine them");
  } else {
    Mat4 s(1.0f), rot(1.0f), t(1.0f);
    if (auto sc = r.get("scale")) {
      Vec3 f = sc->isNumber() ? Vec3(static_cast<float>(sc->number(-3e38, 3e38))) : sc->vec3();
      s = glm::scale(Mat4(1.0f), f);
    }
    if (auto ro = r.get("rotate")) rot = parseRotate(*ro);
    if (auto tr = r.get("translate")) t = glm::translate(Mat4(1.0f), tr->vec3());
    m = t * rot * s;
  }
  r.finish("a transform (matrix | translate, rotate, scale | look_at)");
  if (!isFinite(m)) node.fail("the transform is not finite (overflow)");
  return m;
}

Mat4 parseTransform(const JsonNode& node) {
  if (node.isArray()) {
    Mat4 m(1.0f);
    for (size_t i = 0; i < node.size(); ++i) m = parseOne(node[i]) * m;
    if (!isFinite(m)) node.fail("the combined transform is not finite (overflow)");
    return m;
  }
  return parseOne(node);
}

}  // namespace glint
