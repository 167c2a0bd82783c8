#include "texture/environment.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include <tbb/parallel_for.h>

#include "texture/sampler.h"

namespace glint {

namespace {

constexpr double kPi = std::numbers::pi;

Vec3 unitOrZ(const Vec3& d) {
  const float l = glm::length(d);
  return l > 0.0f && std::isfinite(l) ? d / l : Vec3(0.0f, 0.0f, 1.0f);
}

// ---- lat-long -------------------------------------------------------------------------------
Vec2 latlongUv(const Vec3& d) {
  return Vec2(0.5f - std::atan2(d.x, d.z) / float(2.0 * kPi), 0.5f - std::asin(std::clamp(d.y, -1.0f, 1.0f)) / float(kPi));
}
Vec3 latlongDir(Vec2 uv) {
  const float lon = (0.5f - uv.x) * float(2.0 * kPi), lat = (0.5f - uv.y) * float(kPi);
  return Vec3(std::sin(lon) * std::cos(lat), std::sin(lat), std::cos(lon) * std::cos(lat));
}

// ---- cube (OpenEXR's ImfEnvmap layout) ------------------------------------------------------
// Face-local texel coordinates have texel centres at integers 0 … s−1, and a face edge direction
// lands on the centre of the edge texel, as ImfEnvmap's pixelPosition.
struct FacePoint {
  int face;
  float x, y;
};

FacePoint cubeFacePoint(const Vec3& d, int s) {
  const float ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  const float S = float(s - 1);
  int face;
  float a, b;
  if (ax >= ay && ax >= az) {
    if (ax == 0.0f) return {0, 0.0f, 0.0f};
    face = d.x > 0 ? 0 : 1;
    a = d.y / ax; b = d.z / ax;
  } else if (ay >= az) {
    face = d.y > 0 ? 2 : 3;
    a = d.x / ay; b = d.z / ay;
  } else {
    face = d.z > 0 ? 4 : 5;
    a = d.x / az; b = d.y / az;
  }
  const float px = (a + 1.0f) * 0.5f * S, py = (b + 1.0f) * 0.5f * S;  // ImfEnvmap's positionInFace
  switch (face) {
    case 0: return {face, py, S - px};
    case 1: return {face, S - py, S - px};
    case 2: return {face, px, S - py};
    case 3: return {face, px, py};
    case 4: return {face, S - px, S - py};
    default: return {face, px, S - py};
  }
}

Vec3 cubeDirection(int face, float x, float y, int s) {
  const float S = float(s - 1);
  float px = 0.0f, py = 0.0f;  // positionInFace
  switch (face) {
    case 0: py = x; px = S - y; break;
    case 1: py = S - x; px = S - y; break;
    case 2: px = x; py = S - y; break;
    case 3: px = x; py = y; break;
    case 4: px = S - x; py = S - y; break;
    default: px = x; py = S - y; break;
  }
  const float a = S > 0.0f ? px / S * 2.0f - 1.0f : 0.0f, b = S > 0.0f ? py / S * 2.0f - 1.0f : 0.0f;
  switch (face) {
    case 0: return Vec3(1.0f, a, b);
    case 1: return Vec3(-1.0f, a, b);
    case 2: return Vec3(a, 1.0f, b);
    case 3: return Vec3(a, -1.0f, b);
    case 4: return Vec3(a, b, 1.0f);
    default: return Vec3(a, b, -1.0f);
  }
}

Vec4 cubeTexel(const TextureImage& img, int s, int face, int x, int y) {
  // A tap off the face: find where its direction lands (the neighbouring face, or at a corner
  // the face the direction's major axis picks) and read the nearest texel there.
  if (x < 0 || y < 0 || x >= s || y >= s) {
    FacePoint p = cubeFacePoint(cubeDirection(face, float(x), float(y), s), s);
    face = p.face;
    x = std::clamp(int(std::lround(p.x)), 0, s - 1);
    y = std::clamp(int(std::lround(p.y)), 0, s - 1);
  }
  return img.texel(img.level(0), x, face * s + y);
}

Rgb cubeLookup(const TextureImage& img, const Vec3& d) {
  const int s = img.width();
  const FacePoint p = cubeFacePoint(d, s);
  const float x0 = std::floor(p.x), y0 = std::floor(p.y);
  const float fx = p.x - x0, fy = p.y - y0;
  const int ix = int(x0), iy = int(y0);
  const Vec4 a = cubeTexel(img, s, p.face, ix, iy), b = cubeTexel(img, s, p.face, ix + 1, iy);
  const Vec4 c = cubeTexel(img, s, p.face, ix, iy + 1), e = cubeTexel(img, s, p.face, ix + 1, iy + 1);
  return Rgb((a * (1.0f - fx) + b * fx) * (1.0f - fy) + (c * (1.0f - fx) + e * fx) * fy);
}

// ---- sphere map (GL_SPHERE_MAP) ---------------------------------------------------------------
Vec2 sphereUv(const Vec3& f) {
  const float m = 2.0f * std::sqrt(f.x * f.x + f.y * f.y + (f.z + 1.0f) * (f.z + 1.0f));
  if (!(m > 2e-6f)) {
    // The singular direction (0, 0, −1): the rim of the disk, towards (f_x, f_y).
    const float r = std::hypot(f.x, f.y);
    const Vec2 dir = r > 0.0f ? Vec2(f.x, f.y) / r : Vec2(1.0f, 0.0f);
    return Vec2(0.5f + 0.5f * dir.x, 1.0f - (0.5f + 0.5f * dir.y));
  }
  return Vec2(f.x / m + 0.5f, 1.0f - (f.y / m + 0.5f));
}

// ---- HEALPix (Górski et al. 2005; the same arithmetic as libchealpix 3.30, in double) --------
double fmodulo(double v1, double v2) {
  if (v1 >= 0) return v1 < v2 ? v1 : std::fmod(v1, v2);
  const double t = std::fmod(v1, v2) + v2;
  return t == v2 ? 0.0 : t;
}

// Continuous face coordinates: face, and (x, y) ∈ [0, N_side)² whose integer parts are the
// pixel's (ix, iy). `s` is sin θ near the poles (the precise branch), else −5.
void healpixFaceXY(int64_t nside, double z, double s, double phi, int& face, double& x, double& y) {
  const double za = std::abs(z);
  const double tt = fmodulo(phi, 2.0 * kPi) * (2.0 / kPi);  // in [0, 4)
  const double n = double(nside);
  if (za <= 2.0 / 3.0) {
    const double t1 = n * (0.5 + tt), t2 = n * (z * 0.75);
    const double jp = t1 - t2, jm = t1 + t2;  // ascending and descending edge lines
    const int64_t ifp = int64_t(jp) / nside, ifm = int64_t(jm) / nside;
    face = int(ifp == ifm ? (ifp | 4) : (ifp < ifm ? ifp : ifm + 8));
    x = jm - n * double(int64_t(jm) / nside);
    y = n - (jp - n * double(int64_t(jp) / nside));
    // Integer parts as libchealpix: ix = jm mod N, iy = N − (jp mod N) − 1.
    const int64_t ix = int64_t(jm) & (nside - 1), iy = nside - (int64_t(jp) & (nside - 1)) - 1;
    x = std::clamp(x, double(ix), std::nextafter(double(ix + 1), double(ix)));
    y = std::clamp(y, double(iy), std::nextafter(double(iy + 1), double(iy)));
  } else {
    int ntt = int(tt);
    if (ntt >= 4) ntt = 3;
    const double tp = tt - ntt;
    const double tmp = (za < 0.99 || s <= -5.0) ? n * std::sqrt(3.0 * (1.0 - za)) : n * s / std::sqrt((1.0 + za) / 3.0);
    double jp = tp * tmp, jm = (1.0 - tp) * tmp;
    jp = std::min(jp, std::nextafter(n, 0.0));
    jm = std::min(jm, std::nextafter(n, 0.0));
    if (z >= 0) {
      face = ntt;
      x = n - jm;  // ix = N − ⌊jm⌋ − 1
      y = n - jp;
      const int64_t ix = nside - int64_t(jm) - 1, iy = nside - int64_t(jp) - 1;
      x = std::clamp(x, double(ix), std::nextafter(double(ix + 1), double(ix)));
      y = std::clamp(y, double(iy), std::nextafter(double(iy + 1), double(iy)));
    } else {
      face = ntt + 8;
      x = jp;
      y = jm;
    }
  }
}

int64_t spreadBits(int64_t v) {
  int64_t r = 0;
  for (int b = 0; b < 31; ++b) r |= ((v >> b) & 1) << (2 * b);
  return r;
}

void zsOf(double theta, double& z, double& s) {
  z = std::cos(theta);
  s = (theta < 0.01 || theta > kPi - 0.01) ? std::sin(theta) : -5.0;
}

// World (map) direction → HEALPix angles: the polar axis is +Y; φ = 0 at +Z, 90° at +X.
void healpixAngles(const Vec3& d, double& z, double& s, double& phi) {
  z = std::clamp(double(d.y), -1.0, 1.0);
  const double r = std::hypot(double(d.x), double(d.z));
  s = r < 0.01 ? r : -5.0;  // sin θ for the precise polar branch, where libchealpix uses it
  phi = std::atan2(double(d.x), double(d.z));
}

Rgb healpixLookup(const TextureImage& img, const Vec3& d) {
  const int nside = img.width();
  double z, s, phi, x, y;
  int face;
  healpixAngles(d, z, s, phi);
  healpixFaceXY(nside, z, s, phi, face, x, y);
  // Bilinear within the base face (texel centres at i + ½), clamped at its edges.
  const float fx = float(x) - 0.5f, fy = float(y) - 0.5f;
  const float x0 = std::floor(fx), y0 = std::floor(fy);
  const float tx = fx - x0, ty = fy - y0;
  auto tap = [&](int ix, int iy) {
    ix = std::clamp(ix, 0, nside - 1);
    iy = std::clamp(iy, 0, nside - 1);
    return img.texel(img.level(0), ix, face * nside + iy);
  };
  const int ix = int(x0), iy = int(y0);
  return Rgb((tap(ix, iy) * (1.0f - tx) + tap(ix + 1, iy) * tx) * (1.0f - ty) + (tap(ix, iy + 1) * (1.0f - tx) + tap(ix + 1, iy + 1) * tx) * ty);
}

}  // namespace

int64_t healpixNest(int nside, double theta, double phi) {
  double z, s, x, y;
  int face;
  zsOf(theta, z, s);
  healpixFaceXY(nside, z, s, phi, face, x, y);
  const int64_t ix = std::min<int64_t>(int64_t(x), nside - 1), iy = std::min<int64_t>(int64_t(y), nside - 1);
  return int64_t(face) * nside * nside + spreadBits(ix) + (spreadBits(iy) << 1);
}

int64_t healpixRing(int nside_, double theta, double phi) {
  const int64_t nside = nside_;
  double z, s;
  zsOf(theta, z, s);
  const double za = std::abs(z);
  const double tt = fmodulo(phi, 2.0 * kPi) * (2.0 / kPi);
  auto imod = [](int64_t a, int64_t b) { a %= b; return a < 0 ? a + b : a; };
  if (za <= 2.0 / 3.0) {
    const double t1 = double(nside) * (0.5 + tt), t2 = double(nside) * z * 0.75;
    const int64_t jp = int64_t(t1 - t2), jm = int64_t(t1 + t2);
    const int64_t ir = nside + 1 + jp - jm;
    const int64_t kshift = 1 - (ir & 1);
    const int64_t ip = imod((jp + jm - nside + kshift + 1) / 2, 4 * nside);
    return nside * (nside - 1) * 2 + (ir - 1) * 4 * nside + ip;
  }
  const double tp = tt - int(tt);
  const double tmp = (za < 0.99 || s <= -5.0) ? double(nside) * std::sqrt(3.0 * (1.0 - za)) : double(nside) * s / std::sqrt((1.0 + za) / 3.0);
  const int64_t jp = int64_t(tp * tmp), jm = int64_t((1.0 - tp) * tmp);
  const int64_t ir = jp + jm + 1;
  const int64_t ip = imod(int64_t(tt * double(ir)), 4 * ir);
  return z > 0 ? 2 * ir * (ir - 1) + ip : 12 * nside * nside - 2 * ir * (ir + 1) + ip;
}

void healpixNestAngles(int nside_, int64_t ipix, double& theta, double& phi) {
  // pix2ang_nest of libchealpix: face, (ix, iy) from the bits, then ring and position.
  static const int jrll[12] = {2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4};
  static const int jpll[12] = {1, 3, 5, 7, 0, 2, 4, 6, 1, 3, 5, 7};
  const int64_t nside = nside_, npface = nside * nside;
  const int face = int(ipix / npface);
  const int64_t ipf = ipix % npface;
  int64_t ix = 0, iy = 0;
  for (int b = 0; b < 31; ++b) {
    ix |= ((ipf >> (2 * b)) & 1) << b;
    iy |= ((ipf >> (2 * b + 1)) & 1) << b;
  }
  const int64_t jr = jrll[face] * nside - ix - iy - 1;
  const double fact2 = 4.0 / double(12 * npface), fact1 = 2.0 / (3.0 * double(nside));
  int64_t nr, kshift;
  double z;
  if (jr < nside) { nr = jr; z = 1.0 - double(nr * nr) * fact2; kshift = 0; }
  else if (jr > 3 * nside) { nr = 4 * nside - jr; z = double(nr * nr) * fact2 - 1.0; kshift = 0; }
  else { nr = nside; z = double(2 * nside - jr) * fact1; kshift = (jr - nside) & 1; }
  int64_t jp = (jpll[face] * nr + ix - iy + 1 + kshift) / 2;
  if (jp > 4 * nside) jp -= 4 * nside;
  if (jp < 1) jp += 4 * nside;
  phi = (double(jp) - double(kshift + 1) * 0.5) * ((kPi / 2.0) / double(nr));
  theta = std::acos(std::clamp(z, -1.0, 1.0));
}

const char* layoutName(EnvLayout layout) {
  switch (layout) {
    case EnvLayout::LatLong: return "latlong";
    case EnvLayout::Cube: return "cube";
    case EnvLayout::Sphere: return "sphere";
    case EnvLayout::Healpix: return "healpix";
  }
  return "?";
}

EnvLayout layoutFromName(const std::string& name) {
  return name == "cube" ? EnvLayout::Cube : name == "sphere" ? EnvLayout::Sphere : name == "healpix" ? EnvLayout::Healpix : EnvLayout::LatLong;
}

Rgb lookupEnvironment(const EnvironmentMap& env, Vec3 dir) {
  if (!env.image) return Rgb(0.0f);
  const Vec3 d = unitOrZ(env.mapFromWorld * unitOrZ(dir));
  const TextureImage& img = *env.image;
  Rgb c(0.0f);
  SamplerSettings s;
  s.filter = FilterMode::Bilinear;
  switch (env.layout) {
    case EnvLayout::LatLong:
      s.wrapU = WrapMode::Repeat;
      s.wrapV = WrapMode::Clamp;
      c = Rgb(sampleTexture(img, s, latlongUv(d)));
      break;
    case EnvLayout::Cube: c = cubeLookup(img, d); break;
    case EnvLayout::Sphere:
      s.wrapU = s.wrapV = WrapMode::Clamp;
      c = Rgb(sampleTexture(img, s, sphereUv(d)));
      break;
    case EnvLayout::Healpix: c = healpixLookup(img, d); break;
  }
  c *= env.intensity;
  return isFinite(c) ? glm::max(c, Rgb(0.0f)) : Rgb(0.0f);
}

std::string environmentShapeProblem(EnvLayout layout, int w, int h) {
  switch (layout) {
    case EnvLayout::LatLong: return int64_t(w) == 2 * int64_t(h) ? "" : "twice as wide as high (2:1)";
    case EnvLayout::Cube: return int64_t(h) == 6 * int64_t(w) ? "" : "six square faces stacked vertically (height = 6 × width)";
    case EnvLayout::Sphere: return w == h ? "" : "square";
    case EnvLayout::Healpix:
      return int64_t(h) == 12 * int64_t(w) && w > 0 && (w & (w - 1)) == 0 ? "" : "12 faces of N_side × N_side stacked vertically, N_side a power of two";
  }
  return "";
}

void environmentImageSize(EnvLayout layout, int size, int& width, int& height) {
  switch (layout) {
    case EnvLayout::LatLong: width = 2 * size; height = size; break;
    case EnvLayout::Cube: width = size; height = 6 * size; break;
    case EnvLayout::Sphere: width = height = size; break;
    case EnvLayout::Healpix: width = size; height = 12 * size; break;
  }
}

bool environmentDirection(EnvLayout layout, int width, int height, float x, float y, Vec3& dir) {
  switch (layout) {
    case EnvLayout::LatLong: dir = latlongDir(Vec2(x / float(width), y / float(height))); return true;
    case EnvLayout::Cube: {
      const int s = width;
      const int face = std::clamp(int(std::floor(y / float(s))), 0, 5);
      dir = glm::normalize(cubeDirection(face, x - 0.5f, y - float(face * s) - 0.5f, s));
      return true;
    }
    case EnvLayout::Sphere: {
      const float nx = 2.0f * x / float(width) - 1.0f, ny = 1.0f - 2.0f * y / float(height);
      const float r2 = nx * nx + ny * ny;
      if (r2 > 1.0f) return false;
      const float nz = std::sqrt(1.0f - r2);
      dir = Vec3(2.0f * nz * nx, 2.0f * nz * ny, 2.0f * nz * nz - 1.0f);
      return true;
    }
    case EnvLayout::Healpix: return false;  // converted by splatting directions (convertEnvironment)
  }
  return false;
}

namespace {

constexpr int kMaxSamplesPerSide = 128;

// The solid angle per unit texel area at texel position (x, y) of a layout, in closed form:
//   lat-long: cos(latitude) · (2π/w) · (π/h);
//   cube: (2/S)² / (1 + a² + b²)^{3/2} at face coordinates (a, b), S = side − 1 (OpenEXR's texel
//     centres span the face edge to edge, so a texel is 2/S wide in a);
//   sphere map: 4 · (2/w) · (2/h) inside the disk — a mirror ball's reflected direction has
//     dω = 4 (n·v) dω_n, and the disk's orthographic area is dA = (n·v) dω_n: a constant 4 —
//     and 0 outside it.
// (HEALPix pixels are all 4π/(12·N²): not used for them.)
double solidAngleDensity(EnvLayout layout, int w, int h, float x, float y) {
  switch (layout) {
    case EnvLayout::LatLong: return std::cos(kPi * (0.5 - double(y) / h)) * (2.0 * kPi / w) * (kPi / h);
    case EnvLayout::Cube: {
      const double S = double(w - 1);
      if (!(S > 0.0)) return 4.0 * kPi / 6.0;
      const double a = 2.0 * (double(x) - 0.5) / S - 1.0, b = 2.0 * (std::fmod(double(y), double(w)) - 0.5) / S - 1.0;
      return (2.0 / S) * (2.0 / S) / std::pow(1.0 + a * a + b * b, 1.5);
    }
    case EnvLayout::Sphere: {
      const double nx = 2.0 * x / w - 1.0, ny = 1.0 - 2.0 * y / h;
      return nx * nx + ny * ny <= 1.0 ? 4.0 * (2.0 / w) * (2.0 / h) : 0.0;
    }
    case EnvLayout::Healpix: return 4.0 * kPi / (12.0 * double(w) * double(w));
  }
  return 0.0;
}

// Every texel the solid-angle-weighted mean of radiance over its footprint: n × n stratified
// samples at (x + (i + ½)/n, y + (j + ½)/n), each weighted by the mapping's solid angle there (a
// lat-long texel near a pole covers less of the sphere at its pole-ward edge). Rows in parallel;
// each texel alone, so the result does not depend on the thread count.
void gridFromRadiance(const std::function<Rgb(const Vec3&)>& radiance, EnvLayout layout, int w, int h, int n, std::vector<float>& data) {
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      DVec3 sum(0.0);
      double weight = 0.0;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const float sx = float(x) + (float(i) + 0.5f) / float(n), sy = float(y) + (float(j) + 0.5f) / float(n);
          Vec3 d;
          if (!environmentDirection(layout, w, h, sx, sy, d)) continue;  // outside a sphere map's disk
          const double wgt = solidAngleDensity(layout, w, h, sx, sy);
          if (!(wgt > 0.0)) continue;
          sum += DVec3(radiance(d)) * wgt;
          weight += wgt;
        }
      const Rgb c = weight > 0.0 ? Rgb(sum / weight) : Rgb(0.0f);
      float* o = &data[(size_t(y) * size_t(w) + size_t(x)) * 3];
      o[0] = c.x; o[1] = c.y; o[2] = c.z;
    }
  });
}

// HEALPix: a NESTED pixel at N_side is exactly the 4^k pixels of index p·4^k … (p + 1)·4^k − 1
// at N_side·2^k, all of equal area; each pixel is the plain mean over their centres.
void healpixFromRadiance(const std::function<Rgb(const Vec3&)>& radiance, int size, int k, std::vector<float>& data) {
  const int64_t fine = int64_t(size) << k, children = int64_t(1) << (2 * k), pixels = 12 * int64_t(size) * size;
  tbb::parallel_for(int64_t(0), pixels, [&](int64_t p) {
    DVec3 sum(0.0);
    for (int64_t c = 0; c < children; ++c) {
      double theta, phi;
      healpixNestAngles(int(fine), p * children + c, theta, phi);
      sum += DVec3(radiance(Vec3(float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)), float(std::sin(theta) * std::cos(phi)))));
    }
    // The image row and column of nested pixel p: face f's pixel (x, y) is f·N² + interleave(x, y).
    const int64_t npface = int64_t(size) * size, face = p / npface, ipf = p % npface;
    int64_t ix = 0, iy = 0;
    for (int b = 0; b < 31; ++b) {
      ix |= ((ipf >> (2 * b)) & 1) << b;
      iy |= ((ipf >> (2 * b + 1)) & 1) << b;
    }
    const Rgb mean(sum / double(children));
    float* o = &data[(size_t(face * size + iy) * size_t(size) + size_t(ix)) * 3];
    o[0] = mean.x; o[1] = mean.y; o[2] = mean.z;
  });
}

// Texels of a layout's image that lie on the sphere (a sphere map's disk is π/4 of its square).
double texelsOnSphere(EnvLayout layout, int w, int h) { return double(w) * double(h) * (layout == EnvLayout::Sphere ? kPi / 4.0 : 1.0); }

}  // namespace

int conversionSamplesPerSide(EnvLayout from, int fromWidth, int fromHeight, EnvLayout to, int size) {
  int w = 0, h = 0;
  environmentImageSize(to, size, w, h);
  // n² samples per output texel, about sixteen (4 × 4) per source texel its footprint covers (the
  // ratio of their mean solid angles), at least 2 × 2, at most 128 × 128. Four per source texel
  // keep the whole-sphere mean within 0.2 % even for a sun of 1678; sixteen also bring each texel
  // of a tiny map near its exact area average (tests/unit/test_environment.cpp, docs/results/ENVMAPS.md).
  const double ratio = texelsOnSphere(from, fromWidth, fromHeight) / texelsOnSphere(to, w, h);
  return std::clamp(int(std::ceil(4.0 * std::sqrt(std::max(ratio, 0.0)))), 2, kMaxSamplesPerSide);
}

EnvironmentMap convertEnvironment(const EnvironmentMap& src, EnvLayout layout, int size) {
  // The source applies its own rotation and intensity; the result has neither.
  const int n = src.image ? conversionSamplesPerSide(src.layout, src.image->width(), src.image->height(), layout, size) : 2;
  return makeEnvironment([&](const Vec3& d) { return lookupEnvironment(src, d); }, layout, size, n);
}

EnvironmentMap makeEnvironment(const std::function<Rgb(const Vec3&)>& radiance, EnvLayout layout, int size, int samplesPerSide) {
  int w = 0, h = 0;  // set by environmentImageSize (GCC cannot see that every layout sets them)
  environmentImageSize(layout, size, w, h);
  std::vector<float> data(size_t(w) * size_t(h) * 3, 0.0f);
  EnvironmentMap out;
  out.layout = layout;
  out.intensity = 1.0f;
  out.mapFromWorld = Mat3(1.0f);
  const int n = std::clamp(samplesPerSide, 1, kMaxSamplesPerSide);
  if (layout == EnvLayout::Healpix) {
    int k = 0;
    while ((1 << k) < n) ++k;  // 4^k ≥ n² children per pixel
    healpixFromRadiance(radiance, size, k, data);
  } else {
    gridFromRadiance(radiance, layout, w, h, n, data);
  }
  std::vector<uint8_t> bytes(data.size() * 4);
  std::memcpy(bytes.data(), data.data(), bytes.size());
  out.image = std::make_shared<TextureImage>(std::string("converted ") + layoutName(layout), w, h, 3, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
  return out;
}

double environmentTexelSolidAngle(EnvLayout layout, int w, int h, int x, int y) {
  switch (layout) {
    case EnvLayout::LatLong: {  // a band of latitude times its share of longitude
      const double lat0 = kPi * (0.5 - double(y) / h), lat1 = kPi * (0.5 - double(y + 1) / h);
      return (2.0 * kPi / w) * (std::sin(lat0) - std::sin(lat1));
    }
    case EnvLayout::Cube: {
      // The texel's square on its face, clipped to the face (OpenEXR puts the edge texels' centres
      // on the cube's edges, so their squares reach past them): the solid angle of a rectangle on
      // the plane at distance 1 is Σ ± atan2(a·b, √(a² + b² + 1)) over its corners.
      const double S = double(w - 1), px = double(x);
      const double py = double(y % w);
      auto coord = [&](double p) { return S > 0.0 ? std::clamp(p / S * 2.0 - 1.0, -1.0, 1.0) : 0.0; };
      const double a0 = coord(px - 0.5), a1 = coord(px + 0.5), b0 = coord(py - 0.5), b1 = coord(py + 0.5);
      auto F = [](double a, double b) { return std::atan2(a * b, std::sqrt(a * a + b * b + 1.0)); };
      return S > 0.0 ? F(a1, b1) - F(a0, b1) - F(a1, b0) + F(a0, b0) : 4.0 * kPi / 6.0;
    }
    case EnvLayout::Healpix: return 4.0 * kPi / (12.0 * double(w) * double(w));
    case EnvLayout::Sphere: {
      // 4 × the texel's area inside the unit disk: whole inside or outside it by its corners, else
      // counted on 256 × 256 points (only the texels the rim crosses).
      auto in = [&](double px, double py) { const double nx = 2.0 * px / w - 1.0, ny = 1.0 - 2.0 * py / h; return nx * nx + ny * ny <= 1.0; };
      const int corners = in(x, y) + in(x + 1, y) + in(x, y + 1) + in(x + 1, y + 1);
      const double texel = 4.0 * (2.0 / w) * (2.0 / h);
      if (corners == 4) return texel;  // the disk is convex: a texel with all four corners inside is inside
      const double cx = 2.0 * (x + 0.5) / w - 1.0, cy = 1.0 - 2.0 * (y + 0.5) / h;
      if (corners == 0 && std::sqrt(cx * cx + cy * cy) > 1.0 + 2.0 / std::min(w, h)) return 0.0;  // clearly outside
      int inside = 0;
      for (int j = 0; j < 256; ++j)
        for (int i = 0; i < 256; ++i) inside += in(x + (i + 0.5) / 256.0, y + (j + 0.5) / 256.0);
      return texel * double(inside) / 65536.0;
    }
  }
  return 0.0;
}

Rgb environmentMean(const EnvironmentMap& env) {
  const TextureImage& img = *env.image;
  const MipLevel& l = img.level(0);
  const int w = img.width(), h = img.height();
  DVec3 sum(0.0);
  double weight = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double omega = environmentTexelSolidAngle(env.layout, w, h, x, y);
      // As lookups read the map: radiance is never negative or non-finite (a file may hold both).
      const Vec3 t(img.texel(l, x, y));
      sum += DVec3(isFinite(t) ? glm::max(t, Vec3(0.0f)) : Vec3(0.0f)) * omega;
      weight += omega;
    }
  return weight > 0.0 ? Rgb(sum / weight) : Rgb(0.0f);
}

}  // namespace glint
