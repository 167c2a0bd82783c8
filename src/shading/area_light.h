// Points on an area light (scene.h's AreaLight), for the ray-traced visibility V: the fraction of
// the light's area a shaded point sees, estimated by n × n stratified occlusion rays (one jittered
// point per stratum) — the reference the soft shadow-map techniques are measured against
// (docs/SOFT_SHADOWS.md) — and the light-map bake's visibility samples.
#pragma once
#include <cstdint>

#include "core/math.h"
#include "scene/scene.h"

namespace glint {

// The light's face as seen from a point: centre, two half-axes spanning it, and the shape.
struct AreaFrame {
  Vec3 centre, axisU, axisV;  // half-extents: the face is centre + a·axisU + b·axisV
  bool round = true;          // sphere, disk: (a, b) in the unit disk; rect: in [−1, 1]²
};

// `centre` in render space; `toLight` unit from the point to the centre. A sphere is the disk
// of its radius facing the point (its silhouette, exact as the point recedes).
AreaFrame areaFrame(const AreaLight& a, const Vec3& centre, const Vec3& toLight);

// The light point for (u, v) ∈ [0, 1)²: uniform in area (Shirley and Chiu's concentric map for
// round faces, so that strata stay compact).
Vec3 areaPoint(const AreaFrame& f, float u, float v);

// A deterministic per-point stream of jitters: the same point, light and seed give the same
// strata offsets whatever thread shades it (bit-identical frames at any thread count).
struct StratumJitter {
  uint32_t state;
  StratumJitter(const Vec3& p, uint32_t light, uint32_t seed);
  float next();  // in [0, 1)
};

}  // namespace glint
