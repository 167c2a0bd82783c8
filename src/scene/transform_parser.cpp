#include "scene/transform_parser.h"

namespace glint {

DMat4 lookAtTransform(const JsonNode& where, DVec3 eye, DVec3 target, DVec3 up) {
  DVec3 forward = target - eye;
  double len = glm::length(forward);
  if (!(len > 0.0) || !std::isfinite(len)) where.fail("look_at: eye and target coincide, so there is no view direction");
  forward /= len;
  DVec3 right = glm::cross(forward, up);
  double rlen = glm::length(right);
  // Singular when up is parallel to the view direction: the roll is undefined.
  if (!(rlen > 1e-6 * std::max(1.0, glm::length(up)))) where.fail("look_at: up is zero or parallel to the view direction");
  right /= rlen;
  DVec3 trueUp = glm::cross(right, forward);
  DMat4 m(1.0);
  m[0] = DVec4(right, 0.0);
  m[1] = DVec4(trueUp, 0.0);
  m[2] = DVec4(-forward, 0.0);
  m[3] = DVec4(eye, 1.0);
  return m;
}

static DMat4 parseRotate(const JsonNode& node) {
  ObjectReader r(node);
  DVec3 axis = r.dvec3("axis", DVec3(0, 1, 0));
  double degrees = r.number("degrees", 0.0, -1e6, 1e6);
  r.finish("rotate (axis, degrees)");
  double len = glm::length(axis);
  if (!(len > 0.0)) node.fail("rotate: the axis must not be zero");
  return glm::rotate(DMat4(1.0), glm::radians(degrees), axis / len);
}

static DMat4 parseOne(const JsonNode& node) {
  ObjectReader r(node);
  DMat4 m(1.0);
  if (auto mat = r.get("matrix")) {
    size_t count = mat->size();
    if (count != 16) mat->fail("expected 16 numbers (a 4×4 matrix, row by row), found " + std::to_string(count));
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col) m[col][row] = (*mat)[size_t(row * 4 + col)].number(-1e30, 1e30);
    if (r.has("translate") || r.has("rotate") || r.has("scale") || r.has("look_at"))
      node.fail("a transform with \"matrix\" cannot also have translate/rotate/scale/look_at; use an array of transforms to combine them");
  } else if (auto la = r.get("look_at")) {
    ObjectReader l(*la);
    DVec3 eye = l.dvec3("eye", DVec3(0, 0, 0));
    DVec3 target = l.dvec3("target", DVec3(0, 0, -1));
    DVec3 up = l.dvec3("up", DVec3(0, 1, 0));
    l.finish("look_at (eye, target, up)");
    m = lookAtTransform(*la, eye, target, up);
    if (r.has("translate") || r.has("rotate") || r.has("scale"))
      node.fail("a transform with \"look_at\" cannot also have translate/rotate/scale; use an array of transforms to combine them");
  } else {
    DMat4 s(1.0), rot(1.0), t(1.0);
    if (auto sc = r.get("scale")) {
      DVec3 f = sc->isNumber() ? DVec3(sc->number(-1e30, 1e30)) : sc->dvec3();
      s = glm::scale(DMat4(1.0), f);
    }
    if (auto ro = r.get("rotate")) rot = parseRotate(*ro);
    if (auto tr = r.get("translate")) t = glm::translate(DMat4(1.0), tr->dvec3());
    m = t * rot * s;
  }
  r.finish("a transform (matrix | translate, rotate, scale | look_at)");
  if (!isFinite(Mat4(m))) node.fail("the transform does not fit in float range (overflow)");
  return m;
}

DMat4 parseTransform(const JsonNode& node) {
  if (node.isArray()) {
    DMat4 m(1.0);
    for (size_t i = 0; i < node.size(); ++i) m = parseOne(node[i]) * m;
    if (!isFinite(Mat4(m))) node.fail("the combined transform does not fit in float range (overflow)");
    return m;
  }
  return parseOne(node);
}

}  // namespace glint
