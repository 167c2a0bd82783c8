// Environment maps: radiance at infinity by direction, in four parameterisations (docs/ENVMAPS.md).
//
//   latlong  — equirectangular, OpenEXR's convention: u = ½ − atan2(x, z)/2π, v = ½ − asin(y)/π
//              (+Z at the centre, +Y up, the seam at −Z). Singular at the poles (every u) and on
//              the seam (u = 0 ≡ 1): filtering wraps u and clamps v, so both are seamless.
//   cube     — six square faces stacked vertically, +X −X +Y −Y +Z −Z, each oriented as OpenEXR's
//              ImfEnvmap; the face is the direction's major axis; bilinear taps that fall off a face
//              are fetched from the face they land on (seamless across edges and corners).
//   sphere   — the lecture's GL_SPHERE_MAP in the map's frame (looking down −Z):
//              m = 2√(f_x² + f_y² + (f_z + 1)²), s = f_x/m + ½, t = f_y/m + ½ (v = 1 − t).
//              Singular at f = (0, 0, −1), the direction straight away from the map's viewer: m = 0
//              there and the whole rim of the disk maps to it; directions within 1e-6 of it read the
//              rim point in the direction of (f_x, f_y) (or (1, ½) when that is zero too).
//   healpix  — Górski et al.'s equal-area HEALPix, NESTED scheme, the 12 base faces of N_side ×
//              N_side pixels stacked vertically (face f's pixel (x, y) is nested index
//              f·N_side² + interleave(x, y), as libchealpix numbers them). Bilinear within a base face,
//              clamped at its edges.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/math.h"
#include "texture/texture_image.h"

namespace glint {

enum class EnvLayout : uint8_t { LatLong, Cube, Sphere, Healpix };

struct EnvironmentMap {
  EnvLayout layout = EnvLayout::LatLong;
  std::shared_ptr<const TextureImage> image;
  Mat3 mapFromWorld{1.0f};  // rotation of the map (world directions → map directions)
  float intensity = 1.0f;
};

// Radiance along the world direction `dir` (any length > 0; zero or non-finite reads +Z).
Rgb lookupEnvironment(const EnvironmentMap& env, Vec3 dir);

// Map direction for a texel-space position of `layout` (texel centres at i + ½): the inverse of
// the lookup, for conversions and tests. For sphere maps outside the disk, returns false.
bool environmentDirection(EnvLayout layout, int width, int height, float x, float y, Vec3& dir);

// Image size for a layout at resolution `size` (latlong: 2s×s; cube: s×6s; sphere: s×s;
// healpix: N_side = s → s×12s).
void environmentImageSize(EnvLayout layout, int size, int& width, int& height);

// What a `layout` image's shape must be, when width × height is not it ("" when it fits):
// lat-long 2:1, cube 1:6 (six square faces stacked), sphere 1:1, HEALPix 1:12 with N_side a power of two.
std::string environmentShapeProblem(EnvLayout layout, int width, int height);

// Builds a map of `layout` at `size` from any radiance-by-direction function: each output texel
// is the solid-angle-weighted mean of the radiance over its footprint, from n × n stratified
// samples weighted by the mapping's solid angle (HEALPix: the centres of the 4^k equal-area
// sub-pixels, 4^k ≥ n²).
EnvironmentMap makeEnvironment(const std::function<Rgb(const Vec3&)>& radiance, EnvLayout layout, int size, int samplesPerSide = 2);
// Resamples `src` into `layout` at `size`, each texel integrating its footprint of the source
// (conversionSamplesPerSide): a small bright source (a sun) keeps its energy at any size.
EnvironmentMap convertEnvironment(const EnvironmentMap& src, EnvLayout layout, int size);
// Samples per side for a conversion: about 4 × 4 per source texel the output texel's footprint
// covers, from 2 × 2 to 128 × 128.
int conversionSamplesPerSide(EnvLayout from, int fromWidth, int fromHeight, EnvLayout to, int size);
// The solid angle texel (x, y) of a w × h `layout` image stands for (the texels partition the
// sphere: a cube map's edge texels count up to their face's edge).
double environmentTexelSolidAngle(EnvLayout layout, int w, int h, int x, int y);
// The map's mean radiance over the whole sphere: its texels (negative and non-finite ones read as
// 0, as lookups do) weighted by their solid angles.
Rgb environmentMean(const EnvironmentMap& env);

// HEALPix, NESTED and RING pixel index of the direction (θ from +Z, φ from +X towards +Y, as
// HEALPix defines it; N_side a power of two ≤ 2^13). Exposed for the test against libchealpix.
int64_t healpixNest(int nside, double theta, double phi);
int64_t healpixRing(int nside, double theta, double phi);
// The centre of NESTED pixel `ipix` (libchealpix's pix2ang_nest).
void healpixNestAngles(int nside, int64_t ipix, double& theta, double& phi);

const char* layoutName(EnvLayout layout);
// The layout of a name: "latlong", "cube", "sphere" or "healpix" (callers validate the choice).
EnvLayout layoutFromName(const std::string& name);
inline const std::vector<std::string>& layoutNames() {
  static const std::vector<std::string> names{"latlong", "cube", "sphere", "healpix"};
  return names;
}

}  // namespace glint
