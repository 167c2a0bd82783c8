// Shading values computed by hand (the numbers in comments), including the lecture's exercise.
#include <gtest/gtest.h>

#include "shading/blinn_phong.h"
#include "shading/fog.h"

using namespace glint;

namespace {
Light spotLight(Vec3 pos, Vec3 dir, float cutoff, float exponent, Attenuation att) {
  Light l;
  l.type = LightType::Spot;
  l.position = pos;
  l.direction = glm::normalize(dir);
  l.cutoffDegrees = cutoff;
  l.spotExponent = exponent;
  l.attenuation = att;
  return l;
}
Light ambient(float i) {
  Light l;
  l.type = LightType::Ambient;
  l.diffuse = Rgb(i);
  return l;
}
}  // namespace

// The lecture: one light, one colour component, specular exponent 10, quadratic attenuation,
// spot exponent 15, exponential fog with coefficient 2, fog colour black:
//   exp(−2|z|) · (I_A M_A + (I_D M_D (n·l)₊ + I_S M_S (n·h)₊^10) · 1/d² · (−l·s)^15)
// Configuration: P = 0, n = +Z, viewer along +Z at eye depth |z| = 1, light at (1, 0, 1)
// pointing along −Z. Then d = √2, l = (1, 0, 1)/√2, n·l = 0.70710678,
// h = normalize(l + v), n·h = cos 22.5° = 0.92387953, (n·h)^10 = 0.45305764,
// −l·s = 0.70710678, ^15 = 0.00552427, 1/d² = 0.5.
// With I_A = 0.2, M_A = 0.5, I_D = I_S = 1, M_D = 0.8, M_S = 0.5:
//   unfogged = 0.1 + (0.8·0.70710678 + 0.5·0.45305764)·0.5·0.00552427 = 0.10218820
//   fogged   = e^−2 · 0.10218820 = 0.01382967
TEST(Shading, LectureBlinnExercise) {
  Material m;
  m.ambient = Rgb(0.5f);
  m.diffuse = Rgb(0.8f);
  m.specular = Rgb(0.5f);
  m.shininess = 10.0f;
  std::vector<Light> lights = {ambient(0.2f), spotLight(Vec3(1, 0, 1), Vec3(0, 0, -1), 60.0f, 15.0f, {0, 0, 1})};
  SurfacePoint<double> s{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  double unfogged = shadeBlinnPhong(m, lights, s).x;
  // The scene's inputs are floats (0.8f is not 0.8), hence 1e-8 rather than 1e-15.
  EXPECT_NEAR(unfogged, 0.10218820337912612, 1e-8);
  Fog fog;
  fog.mode = FogMode::Exp;
  fog.density = 2.0f;
  fog.color = Rgb(0.0f);
  EXPECT_NEAR(applyFog(fog, 1.0, TVec3<double>(unfogged)).x, 0.013829669447754617, 1e-9);
  // Float agrees with double to float precision.
  SurfacePoint<float> sf{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  EXPECT_NEAR(shadeBlinnPhong(m, lights, sf).x, 0.10218820337912612, 2e-7);
}

TEST(Shading, SpotCutoffIsHard) {
  Material m;
  m.ambient = Rgb(0.0f);
  m.diffuse = Rgb(1.0f);
  // Light at (1,0,1) pointing down −Z: the point at the origin is 45° off axis.
  std::vector<Light> inside = {spotLight(Vec3(1, 0, 1), Vec3(0, 0, -1), 45.5f, 0.0f, {1, 0, 0})};
  std::vector<Light> outside = {spotLight(Vec3(1, 0, 1), Vec3(0, 0, -1), 44.5f, 0.0f, {1, 0, 0})};
  SurfacePoint<double> s{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  EXPECT_NEAR(shadeBlinnPhong(m, inside, s).x, std::sqrt(0.5), 1e-12);  // (n·l) = cos 45°
  EXPECT_EQ(shadeBlinnPhong(m, outside, s).x, 0.0);
}

TEST(Shading, AttenuationFormula) {
  Attenuation a{1.0f, 0.5f, 0.25f};
  EXPECT_DOUBLE_EQ(attenuation(a, 2.0), 1.0 / (1.0 + 1.0 + 1.0));
  // d → 0 with k_c = 0: bounded, finite.
  Attenuation q{0.0f, 0.0f, 1.0f};
  EXPECT_TRUE(std::isfinite(attenuation(q, 0.0f)));
  EXPECT_GT(attenuation(q, 0.0f), 1e29f);
}

TEST(Shading, LightOnTheSurfaceIsFinite) {
  Material m;
  m.specular = Rgb(1.0f);
  Light p;
  p.type = LightType::Point;
  p.position = Vec3(0.0f);
  p.attenuation = {0, 0, 1};
  SurfacePoint<float> s{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  Rgb c = shadeBlinnPhong(m, {p}, s);
  EXPECT_TRUE(isFinite(c));
}

TEST(Shading, HalfVectorSingularityGivesNoSpecular) {
  // Light exactly opposite the viewer: l = −v, h undefined → specular 0, diffuse 0 (n·l < 0).
  Material m;
  m.ambient = Rgb(0.0f);
  m.diffuse = Rgb(1.0f);
  m.specular = Rgb(1.0f);
  m.shininess = 0.0f;
  Light d;
  d.type = LightType::Directional;
  d.direction = Vec3(0, 0, 1);  // travels along +Z: l = −Z
  SurfacePoint<double> s{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  EXPECT_EQ(shadeBlinnPhong(m, {d}, s).x, 0.0);
}

TEST(Shading, ExtremeExponentsAreFiniteAndContinuous) {
  Material m;
  m.ambient = Rgb(0.0f);
  m.diffuse = Rgb(0.0f);
  m.specular = Rgb(1.0f);
  Light d;
  d.type = LightType::Directional;
  d.direction = glm::normalize(Vec3(-0.1f, 0.0f, -1.0f));
  for (float e : {0.0f, 1e4f, 1e6f, 1e30f}) {
    m.shininess = e;
    double prev = -1.0;
    for (int i = 0; i <= 100; ++i) {
      float a = 0.0005f * i;
      SurfacePoint<float> s{{0, 0, 0}, {0, 0, 1}, glm::normalize(Vec3(a, 0, 1))};
      float v = shadeBlinnPhong(m, {d}, s).x;
      ASSERT_TRUE(std::isfinite(v)) << "exponent " << e;
      ASSERT_GE(v, 0.0f);
      ASSERT_LE(v, 1.0f);
      if (e == 0.0f) {
        EXPECT_EQ(v, 1.0f);  // pow(x, 0) = 1: constant
      }
      if (prev >= 0.0) {
        EXPECT_LE(std::abs(v - prev), e <= 1e4f ? 0.2 : 1.0);
      }
      prev = v;
    }
  }
}

TEST(Fog, ModesMatchOpenGL) {
  Fog f;
  f.mode = FogMode::Linear;
  f.start = 2.0f;
  f.end = 10.0f;
  EXPECT_DOUBLE_EQ(fogFactor(f, 6.0), 0.5);
  EXPECT_DOUBLE_EQ(fogFactor(f, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(fogFactor(f, 20.0), 0.0);
  f.mode = FogMode::Exp;
  f.density = 0.5f;
  EXPECT_DOUBLE_EQ(fogFactor(f, 2.0), std::exp(-1.0));
  f.mode = FogMode::Exp2;
  EXPECT_DOUBLE_EQ(fogFactor(f, 2.0), std::exp(-1.0));
  EXPECT_DOUBLE_EQ(fogFactor(f, -2.0), std::exp(-1.0));  // |z|
}

TEST(Fog, ExtremeDensitiesAreExact) {
  Fog f;
  f.mode = FogMode::Exp;
  f.density = 1e3f;
  EXPECT_EQ(fogFactor(f, 1.0f), 0.0f);  // e^−1000 underflows to exactly 0: pure fog colour
  EXPECT_EQ(fogFactor(f, 0.0f), 1.0f);
  f.density = 1e-9f;
  EXPECT_EQ(fogFactor(f, 1.0f), 1.0f);  // 1 − 1e−9 rounds to 1 in float
  EXPECT_NEAR(fogFactor(f, 1.0), 1.0 - 1e-9, 1e-15);
}
