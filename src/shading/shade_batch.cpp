#include "shading/shade_batch.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/lanes.h"
#include "shading/fog.h"
#include "shading/material_eval.h"
#include "trace/ray_tracer.h"
#include "raster/rasterizer.h"
#include "shading/shade_pass.h"

namespace glint {

namespace {
bool batchShadable(const ShadeContext& ctx, const Material& m) {
  // Anything that makes shadeSurface leave the lane-uniform Blinn-Phong sum: bent normals
  // (normal and height maps), a per-pixel exponent (the batch's pow shares one exponent across
  // lanes: shininess maps, glTF metallic-roughness per point), reflections, and light maps (baked
  // terms per triangle). Meshes with vertex colours are kept out per triangle by the shade pass. Colour maps only change
  // per-lane factors. A reflectivity map on a material whose reflectivity is 0 reads nothing that
  // matters (0 · texel is 0, and non-finite products are cleared to 0 by evaluateMaterial).
  return ctx.batchedShading && !m.normalMap.bound() && !m.heightMap.bound() && !m.maps[kMapShininess].bound() && !m.pbr.enabled &&
         !m.readsUv1() && m.reflectivity == Rgb(0.0f) && !ctx.anyLightmap;
}
}  // namespace

void decideMaterialShading(ShadeContext& ctx) {
  ctx.materialShading.clear();
  // The lane loops evaluate the lecture's spot and attenuation only: a light with glTF's smooth
  // falloff or range sends the frame to the per-pixel kernel.
  const bool smoothLight = std::any_of(ctx.lights.begin(), ctx.lights.end(), [](const ShadingLight& l) { return l.smooth(); });
  for (const Material& m : ctx.scene->materials) ctx.materialShading.push_back({batchShadable(ctx, m) && !smoothLight, m.textured(), m.readsObjectPosition()});
}

namespace {

constexpr int N = ShadeBatch::kMax;
static_assert(kMaxTextureLanes >= N, "a batch's lanes go to sampleTextureLanes at once");
constexpr float kEps = std::numeric_limits<float>::epsilon();

// clampedPow (blinn_phong.h) lane by lane: the binary exponentiation's loop count depends only
// on the exponent, shared by every lane, so the lane loops inside it vectorize.
inline void powLanes(int n, float* base, float exponent, float* out) {
  for (int k = 0; k < n; ++k) base[k] = std::clamp(base[k], 0.0f, 1.0f);
  if (exponent <= float(1 << 20) && exponent == std::floor(exponent)) {
    uint32_t e = static_cast<uint32_t>(exponent);
    for (int k = 0; k < n; ++k) out[k] = 1.0f;
    while (e) {
      if (e & 1u)
        for (int k = 0; k < n; ++k) out[k] *= base[k];
      for (int k = 0; k < n; ++k) base[k] *= base[k];
      e >>= 1;
    }
    return;
  }
  for (int k = 0; k < n; ++k) out[k] = std::pow(base[k], exponent);
}

// Every array a whole number of 64-byte lines from a 64-byte boundary, as are ShadeBatch's: where
// they fell on the stack otherwise moved a frame by 4 % (the path length of the executable was enough).
struct alignas(64) Lanes {
  float nx[N], ny[N], nz[N];   // unit shading normal, facing the viewer's side
  float tiny[N];               // below this distance a light is at the point (relative to |p|)
  float cr[N], cg[N], cb[N];   // accumulated colour
  float vx[N], vy[N], vz[N];   // unit direction to the viewer
  float lx[N], ly[N], lz[N];   // unit direction to the light
  float weight[N], nl[N], spec[N], tmp[N];
  float dist[N];               // to the light (infinite for directional lights)
  // The material's colour terms per lane (textured: evaluateMaterial at the lane's point).
  float ar[N], ag[N], ab[N], dr[N], dg[N], db[N], sr[N], sg[N], sb[N];
};

// The value of binding `tb` at every lane, as evaluateTexture gives it at the lane's texture
// point (the interpolated UV and derivatives, the object position, the unit shading normal, the
// mirrored view direction). Image lookups go through sampleTextureLanes; look-up tables and
// noise are evaluated lane by lane.
void textureLanes(const ShadeContext& ctx, const ShadeBatch& b, const Lanes& L, const TextureBinding& tb, TexelLanes& out) {
  const int n = b.count;
  const Texture& t = ctx.scene->textures[size_t(tb.texture)];
  auto normal = [&](int k) { return Vec3(L.nx[k], L.ny[k], L.nz[k]); };
  auto reflection = [&](int k) { return glm::reflect(-Vec3(L.vx[k], L.vy[k], L.vz[k]), normal(k)); };
  if (t.kind != TextureKind::Image) {
    for (int k = 0; k < n; ++k) {
      TexturePoint tp;
      tp.uv = Vec2(b.u[k], b.v[k]);
      tp.objectPosition = b.objectSpace ? Vec3(b.ox[k], b.oy[k], b.oz[k]) : Vec3(0.0f);  // not interpolated, not read
      tp.normal = normal(k);
      tp.reflection = reflection(k);
      const Vec4 v = evaluateTexture(t, tb, tp);  // tables and noise read no derivatives
      out.r[k] = v.x; out.g[k] = v.y; out.b[k] = v.z; out.a[k] = v.w;
    }
    return;
  }
  // evaluateTexture's coordinates for an image; only TEXCOORD_0 has derivatives.
  TextureLanes in;
  const UvTransform& x = tb.transform;
  const UvTransform::Rotation r = x.rotation();
  auto put = [&in](int k, Vec2 uv, Vec2 dx, Vec2 dy) {
    in.u[k] = uv.x; in.v[k] = uv.y;
    in.dudx[k] = dx.x; in.dvdx[k] = dx.y; in.dudy[k] = dy.x; in.dvdy[k] = dy.y;
  };
  // The choice of coordinates and the transform's identity test are the same for every lane, so
  // they are made once, outside the lane loops.
  switch (tb.coordinates) {
    case TexCoordSource::Uv:
      if (x.identity()) {
        for (int k = 0; k < n; ++k) {
          in.u[k] = b.u[k]; in.v[k] = b.v[k];
          in.dudx[k] = b.dudx[k]; in.dvdx[k] = b.dvdx[k]; in.dudy[k] = b.dudy[k]; in.dvdy[k] = b.dvdy[k];
        }
      } else {
        for (int k = 0; k < n; ++k) {
          const Vec2 uv(b.u[k], b.v[k]), dx(b.dudx[k], b.dvdx[k]), dy(b.dudy[k], b.dvdy[k]);
          put(k, x.apply(uv, r), x.linear(dx, r), x.linear(dy, r));
        }
      }
      break;
    case TexCoordSource::Object:
      for (int k = 0; k < n; ++k) put(k, x.apply(Vec2(b.ox[k], b.oy[k]), r), Vec2(0.0f), Vec2(0.0f));
      break;
    case TexCoordSource::Normal:
    case TexCoordSource::Reflection:
      for (int k = 0; k < n; ++k) {
        const Vec3 c = 0.5f * ((tb.coordinates == TexCoordSource::Normal ? normal(k) : reflection(k)) + Vec3(1.0f));
        put(k, x.apply(Vec2(c), r), Vec2(0.0f), Vec2(0.0f));
      }
      break;
    case TexCoordSource::Uv1:  // never batched (batchShadable)
      for (int k = 0; k < n; ++k) put(k, Vec2(0.0f), Vec2(0.0f), Vec2(0.0f));
      break;
  }
  sampleTextureLanes(*t.image, tb.sampler, n, in, out);
}

// evaluateMaterial's guard on a colour term, in lane operations: clamped to ≥ 0, and a term with
// a non-finite channel cleared.
[[gnu::always_inline]] inline void settleTerm(float& r, float& g, float& b) {
  constexpr float kMax = std::numeric_limits<float>::max();
  const float cr = maxLane(r, 0.0f), cg = maxLane(g, 0.0f), cb = maxLane(b, 0.0f);
  const bool finite = (cr <= kMax) & (cg <= kMax) & (cb <= kMax);  // ≥ 0 or NaN here
  r = pick(finite, cr, 0.0f);
  g = pick(finite, cg, 0.0f);
  b = pick(finite, cb, 0.0f);
}

// shadeSurface's evaluateMaterial per lane: the material's colour terms times their textures,
// then clamped to ≥ 0 with a non-finite term cleared (evaluateMaterial's guard), in the same
// operations. Shininess and reflectivity maps never reach the batch (or do not matter in it:
// batchShadable).
void evaluateMaterialLanes(const ShadeContext& ctx, const ShadeBatch& b, Lanes& L) {
  const int n = b.count;
  const Material& m = *b.material;
  ShadedMaterial plain(m);
  // A textured batch's term without a map is the same for every lane: settled once, on the
  // constant, by the lanes' own rule.
  auto settled = [&](int slot, Rgb& c) {
    if (b.textured && !m.maps[size_t(slot)].bound()) settleTerm(c.x, c.y, c.z);
  };
  settled(kMapAmbient, plain.ambient);
  settled(kMapDiffuse, plain.diffuse);
  settled(kMapSpecular, plain.specular);
  settled(kMapEmission, plain.emission);
  for (int k = 0; k < n; ++k) {
    L.ar[k] = plain.ambient.x; L.ag[k] = plain.ambient.y; L.ab[k] = plain.ambient.z;
    L.dr[k] = plain.diffuse.x; L.dg[k] = plain.diffuse.y; L.db[k] = plain.diffuse.z;
    L.sr[k] = plain.specular.x; L.sg[k] = plain.specular.y; L.sb[k] = plain.specular.z;
    L.cr[k] = plain.emission.x; L.cg[k] = plain.emission.y; L.cb[k] = plain.emission.z;
  }
  if (!b.textured) return;
  TexelLanes t;
  auto term = [&](int slot, float* r, float* g, float* bl) {
    if (!m.maps[size_t(slot)].bound()) return;  // settled above
    textureLanes(ctx, b, L, m.maps[size_t(slot)], t);
    for (int k = 0; k < n; ++k) { r[k] *= t.r[k]; g[k] *= t.g[k]; bl[k] *= t.b[k]; }
    for (int k = 0; k < n; ++k) settleTerm(r[k], g[k], bl[k]);
  };
  term(kMapAmbient, L.ar, L.ag, L.ab);
  term(kMapDiffuse, L.dr, L.dg, L.db);
  term(kMapSpecular, L.sr, L.sg, L.sb);
  term(kMapEmission, L.cr, L.cg, L.cb);
}

// shadeTile's normal (unit, the geometric one where the interpolated one vanishes, flipped for a
// surface seen from behind), the offset scale and writeShadedPixel's view direction, per lane.
[[gnu::always_inline]] inline void normalAndViewLanes(const ShadeContext& ctx, const ShadeBatch& b, Lanes& L) {
  const int n = b.count;
  const View& view = *ctx.view;
  // Lane loops compute both sides of a choice (the quotients where they are not used, and every
  // load) and `pick` one: see `pick`. The selected values are the scalar kernel's.
  for (int k = 0; k < n; ++k) {
    const float x = b.nx[k], y = b.ny[k], z = b.nz[k];
    const float gx = b.gx[k], gy = b.gy[k], gz = b.gz[k];
    const bool back = b.back[k] != 0;
    const float len = std::sqrt(x * x + y * y + z * z);
    const bool ok = (len > 0.0f) & (len <= std::numeric_limits<float>::max());  // std::isfinite(len) for len ≥ 0
    const float qx = x / len, qy = y / len, qz = z / len;
    const float ux = pick(ok, qx, gx), uy = pick(ok, qy, gy), uz = pick(ok, qz, gz);
    L.nx[k] = pick(back, -ux, ux);
    L.ny[k] = pick(back, -uy, uy);
    L.nz[k] = pick(back, -uz, uz);
  }
  for (int k = 0; k < n; ++k) {
    const float plen = std::sqrt(b.px[k] * b.px[k] + b.py[k] * b.py[k] + b.pz[k] * b.pz[k]);
    L.tiny[k] = kEps * maxLane(1.0f, plen);
  }
  // writeShadedPixel's view direction: −p / |p| (the eye is the origin of render space).
  if (view.projection == Projection::Orthographic) {
    for (int k = 0; k < n; ++k) { L.vx[k] = -view.forward.x; L.vy[k] = -view.forward.y; L.vz[k] = -view.forward.z; }
  } else {
    const Vec3 away = -view.forward;
    for (int k = 0; k < n; ++k) {
      const float x = -b.px[k], y = -b.py[k], z = -b.pz[k];
      const float len = std::sqrt(x * x + y * y + z * z);
      const bool ok = len > 0.0f;
      const float qx = x / len, qy = y / len, qz = z / len;
      L.vx[k] = pick(ok, qx, away.x);
      L.vy[k] = pick(ok, qy, away.y);
      L.vz[k] = pick(ok, qz, away.z);
    }
  }
}

// The direction to `sl` (l), its distance and its attenuation × spot weight, per lane.
[[gnu::always_inline]] inline void lightDirectionLanes(const ShadingLight& sl, const ShadeBatch& b, Lanes& L) {
  const int n = b.count;
  const Light& light = sl.light;
  if (light.type == LightType::Directional) {
    for (int k = 0; k < n; ++k) {
      L.lx[k] = -light.direction.x; L.ly[k] = -light.direction.y; L.lz[k] = -light.direction.z;
      L.weight[k] = 1.0f;
      L.dist[k] = std::numeric_limits<float>::infinity();
    }
  } else {
    const float qx = float(sl.position.x), qy = float(sl.position.y), qz = float(sl.position.z);
    const float kc = light.attenuation.constant, kl = light.attenuation.linear, kq = light.attenuation.quadratic;
    const float minDenominator = float(kMinAttenuationDenominator);
    for (int k = 0; k < n; ++k) {
      const float tx = qx - b.px[k], ty = qy - b.py[k], tz = qz - b.pz[k];
      const float d = std::sqrt(tx * tx + ty * ty + tz * tz);
      L.dist[k] = d;
      const bool far = d > L.tiny[k];
      const float ux = tx / d, uy = ty / d, uz = tz / d;
      const float nx = L.nx[k], ny = L.ny[k], nz = L.nz[k];
      L.lx[k] = pick(far, ux, nx);
      L.ly[k] = pick(far, uy, ny);
      L.lz[k] = pick(far, uz, nz);
      const float denom = kc + kl * d + kq * d * d;
      L.weight[k] = 1.0f / pick(denom < minDenominator, minDenominator, denom);  // std::max(denom, minDenominator)
    }
    if (light.type == LightType::Spot) {
      const float sx = light.direction.x, sy = light.direction.y, sz = light.direction.z;
      const float cosCutoff = float(sl.cosCutoff);
      for (int k = 0; k < n; ++k) L.tmp[k] = -(L.lx[k] * sx + L.ly[k] * sy + L.lz[k] * sz);  // cos of the angle off the axis
      if (light.spotExponent == 0.0f) {
        for (int k = 0; k < n; ++k) L.spec[k] = 1.0f;
      } else {
        alignas(64) float base[N];
        for (int k = 0; k < n; ++k) base[k] = L.tmp[k];  // (std::copy here drew a false -Wstringop-overflow from GCC 12 under ASan)
        powLanes(n, base, light.spotExponent, L.spec);
      }
      for (int k = 0; k < n; ++k) L.weight[k] = L.weight[k] * pick(L.tmp[k] < cosCutoff, 0.0f, L.spec[k]);
    }
  }
}

// The step that is not vectorised: per lit lane (shadeBlinnPhong asks only for lights that
// contribute), a lookup, or a shadow ray — traced as packets of 8 neighbouring pixels.
[[gnu::always_inline]] inline void lightVisibilityLanes(const ShadeContext& ctx, size_t li, const ShadeBatch& b, Lanes& L, TraceCounts& rays) {
  const int n = b.count;
  auto geometric = [&](int k) { return b.back[k] ? -Vec3(b.gx[k], b.gy[k], b.gz[k]) : Vec3(b.gx[k], b.gy[k], b.gz[k]); };
  const VisibilitySource source = visibilitySource(ctx, li, b.screenLit != nullptr);
  if (source == VisibilitySource::Unshadowed) {
    // weight × 1: nothing to look up
  } else if (source == VisibilitySource::Ray && ctx.lights[li].light.area.present()) {
    for (int k = 0; k < n; ++k)
      if (L.weight[k] > 0.0f)
        L.weight[k] *= areaLightVisibility(ctx, li, Vec3(b.px[k], b.py[k], b.pz[k]), geometric(k), b.scale[k], Vec3(L.lx[k], L.ly[k], L.lz[k]), rays);
  } else if (source == VisibilitySource::Ray) {
    Vec3 origin[8], dir[8];
    float tFar[8];
    bool blocked[8];
    int lane[8], m = 0;
    auto trace = [&] {
      ctx.tracer->occluded8(m, origin, dir, tFar, blocked);
      rays.shadowRays += m;
      for (int j = 0; j < m; ++j) L.weight[lane[j]] *= blocked[j] ? 0.0f : 1.0f;
      m = 0;
    };
    for (int k = 0; k < n; ++k) {
      if (!(L.weight[k] > 0.0f)) continue;
      const ShadowRay r = shadowRay(Vec3(b.px[k], b.py[k], b.pz[k]), geometric(k), b.scale[k], Vec3(L.lx[k], L.ly[k], L.lz[k]), L.dist[k]);
      origin[m] = r.origin;
      dir[m] = r.dir;
      tFar[m] = r.tFar;
      lane[m++] = k;
      if (m == 8) trace();
    }
    if (m) trace();
  } else {
    for (int k = 0; k < n; ++k) {
      if (!(L.weight[k] > 0.0f)) continue;
      const uint8_t* lit = b.screenLit ? b.screenLit + b.litOffset[k] : nullptr;
      L.weight[k] *= lightVisibility(ctx, li, Vec3(b.px[k], b.py[k], b.pz[k]), geometric(k), b.scale[k], lit, TileTarget::kPixels,
                                     Vec3(L.lx[k], L.ly[k], L.lz[k]), L.dist[k], rays);
    }
  }
}

// n·l, the Blinn-Phong specular power and the light's weighted diffuse and specular terms added
// to the colour, per lane (lanes the light does not reach keep their colour).
[[gnu::always_inline]] inline void addLightLanes(const ShadingLight& sl, const Material& m, bool materialSpecular, const ShadeBatch& b, Lanes& L) {
  const int n = b.count;
  const Light& light = sl.light;
  for (int k = 0; k < n; ++k) L.nl[k] = std::max(0.0f, L.nx[k] * L.lx[k] + L.ny[k] * L.ly[k] + L.nz[k] * L.lz[k]);
  const bool specular = materialSpecular && sl.hasSpecular;
  if (specular) {
    for (int k = 0; k < n; ++k) {
      const float hx = L.lx[k] + L.vx[k], hy = L.ly[k] + L.vy[k], hz = L.lz[k] + L.vz[k];
      const float hlen = std::sqrt(hx * hx + hy * hy + hz * hz);
      const bool ok = hlen > kEps;
      const float ux = hx / hlen, uy = hy / hlen, uz = hz / hlen;
      L.tmp[k] = L.nx[k] * ux + L.ny[k] * uy + L.nz[k] * uz;
      L.spec[k] = pick(ok, 1.0f, 0.0f);  // mask: h undefined gives 0
    }
    alignas(64) float powered[N];
    powLanes(n, L.tmp, m.shininess, powered);
    for (int k = 0; k < n; ++k) L.spec[k] = pick(L.spec[k] != 0.0f, powered[k], 0.0f);
  } else {
    for (int k = 0; k < n; ++k) L.spec[k] = 0.0f;
  }
  const Rgb ld = light.diffuse, ls = light.specular;
  for (int k = 0; k < n; ++k) {
    const float w = L.weight[k];
    const bool lit = w > 0.0f;  // shadeBlinnPhong skips the light otherwise (its terms may be Inf·0)
    const float r = (ld.x * L.dr[k] * L.nl[k] + ls.x * L.sr[k] * L.spec[k]) * w;
    const float g = (ld.y * L.dg[k] * L.nl[k] + ls.y * L.sg[k] * L.spec[k]) * w;
    const float bl = (ld.z * L.db[k] * L.nl[k] + ls.z * L.sb[k] * L.spec[k]) * w;
    const float cr = L.cr[k], cg = L.cg[k], cb = L.cb[k];
    L.cr[k] = pick(lit, cr + r, cr);
    L.cg[k] = pick(lit, cg + g, cg);
    L.cb[k] = pick(lit, cb + bl, cb);
  }
}

// The Blinn-Phong sum of shadeBlinnPhong (blinn_phong.h) with every light visible, in the same
// operation order; comments there explain the guarded singularities (d → 0, h = 0, 0^0).
// One function per ISA: the AVX2 clone is chosen at load time on CPUs that have it; the helpers
// above are inlined into each clone.
GLINT_LANE_CLONES void shadeLanes(const ShadeContext& ctx, const ShadeBatch& b, Lanes& L, TraceCounts& rays) {
  const int n = b.count;
  const Material& m = *b.material;
  normalAndViewLanes(ctx, b, L);
  evaluateMaterialLanes(ctx, b, L);  // the colour starts at the emission
  // The material's specular colour before texturing: a specular map only scales it, so 0 stays 0
  // (shadeBlinnPhong's per-pixel test of the textured value skips the pow where the batch
  // multiplies a finite power by 0: the same +0).
  const bool materialSpecular = m.specular != Rgb(0.0f);
  // shadeSurface's choice between every light visible and the per-light visibility.
  const bool visibility = ctx.tracer || ctx.anyShadowMap || ctx.anyScreenShadow || ctx.anyLightmap;
  for (const ShadingLight& sl : ctx.lights) {
    const Light& light = sl.light;
    if (light.type == LightType::Ambient) {
      const Rgb a = light.diffuse;
      for (int k = 0; k < n; ++k) { L.cr[k] += a.x * L.ar[k]; L.cg[k] += a.y * L.ag[k]; L.cb[k] += a.z * L.ab[k]; }
      continue;
    }
    lightDirectionLanes(sl, b, L);
    if (visibility) lightVisibilityLanes(ctx, size_t(&sl - ctx.lights.data()), b, L, rays);
    addLightLanes(sl, m, materialSpecular, b, L);
  }
}

}  // namespace

namespace {
// The same operations as shadeTile's per-pixel interpolation, in the same order; the triangle's
// data is shared by every lane. (A file-local function: Clang 14 emits no callable symbol for a
// target_clones function called from another file.)
GLINT_LANE_CLONES void interpolateRun(ShadeBatch& batch, const BatchTriangle& t, float fx, float fy, int n,
                                      size_t firstPixel) {
  float* __restrict px = batch.px; float* __restrict py = batch.py; float* __restrict pz = batch.pz;
  float* __restrict nx = batch.nx; float* __restrict ny = batch.ny; float* __restrict nz = batch.nz;
  float* __restrict gx = batch.gx; float* __restrict gy = batch.gy; float* __restrict gz = batch.gz;
  uint32_t* __restrict back = batch.back;
  float* __restrict scale = batch.scale;
  size_t* __restrict pixel = batch.pixel;
  uint32_t* __restrict litOffset = batch.litOffset;
  const float y = fy;
  const int o = batch.count;
  // The triangle's data as local constants: read through `t`, which GCC must assume the lane
  // stores may overwrite, they would be reloaded every lane and the loop left scalar.
  const float a0 = t.a[0], a1 = t.a[1], a2 = t.a[2], b0 = t.b[0], b1 = t.b[1], b2 = t.b[2], c0 = t.c[0], c1 = t.c[1], c2 = t.c[2];
  const Vec3 p0 = t.position[0], p1 = t.position[1], p2 = t.position[2];
  const Vec3 n0 = t.normal[0], n1 = t.normal[1], n2 = t.normal[2];
  // Whole vectors of 8 lanes (ShadeBatch::kLanes): o + m ≤ kMax + 7.
  const int m = (n + 7) & ~7;
  alignas(64) float w0[ShadeBatch::kLanes], w1[ShadeBatch::kLanes], w2[ShadeBatch::kLanes], winv[ShadeBatch::kLanes];  // for the UVs below
  for (int k = 0; k < m; ++k) {
    const float x = fx + float(k);  // = float(x0 + k) for an integer start: both exact
    float q0 = maxLane(0.0f, a0 * x + b0 * y + c0);
    float q1 = maxLane(0.0f, a1 * x + b1 * y + c1);
    float q2 = maxLane(0.0f, a2 * x + b2 * y + c2);
    float sum = q0 + q1 + q2;
    const bool degenerate = !(sum > 0.0f);
    q0 = pick(degenerate, 1.0f, q0);
    q1 = pick(degenerate, 1.0f, q1);
    q2 = pick(degenerate, 1.0f, q2);
    sum = pick(degenerate, 3.0f, sum);
    const float inv = 1.0f / sum;
    q0 *= inv;
    q1 *= inv;
    q2 *= inv;
    w0[k] = q0;
    w1[k] = q1;
    w2[k] = q2;
    winv[k] = inv;
    px[o + k] = q0 * p0.x + q1 * p1.x + q2 * p2.x;
    py[o + k] = q0 * p0.y + q1 * p1.y + q2 * p2.y;
    pz[o + k] = q0 * p0.z + q1 * p1.z + q2 * p2.z;
    nx[o + k] = q0 * n0.x + q1 * n1.x + q2 * n2.x;
    ny[o + k] = q0 * n0.y + q1 * n1.y + q2 * n2.y;
    nz[o + k] = q0 * n0.z + q1 * n1.z + q2 * n2.z;
  }
  // What every lane of the run shares, and where the lanes go: whole vectors too (a run of 1–7
  // would otherwise store lane by lane in a remainder loop; the lanes past it are scratch).
  const float gnx = t.geometricNormal.x, gny = t.geometricNormal.y, gnz = t.geometricNormal.z, s = t.scale;
  const uint32_t backFacing = t.backFacing ? 1u : 0u;
  for (int k = 0; k < m; ++k) {
    gx[o + k] = gnx;
    gy[o + k] = gny;
    gz[o + k] = gnz;
    back[o + k] = backFacing;
    scale[o + k] = s;
  }
  // A run's lanes are consecutive pixels of the tile (a fragment's offset is set by pushFragment).
  const uint32_t firstTilePixel = uint32_t(fy) * TileGrid::kTileSize + uint32_t(fx);
  for (int k = 0; k < m; ++k) {
    pixel[o + k] = firstPixel + size_t(k);
    litOffset[o + k] = firstTilePixel + uint32_t(k);
  }
  if (batch.textured) {
    float* __restrict u = batch.u; float* __restrict v = batch.v;
    float* __restrict dudx = batch.dudx; float* __restrict dvdx = batch.dvdx;
    float* __restrict dudy = batch.dudy; float* __restrict dvdy = batch.dvdy;
    const Vec2 t0 = t.uv[0], t1 = t.uv[1], t2 = t.uv[2], uvA = t.uvA, uvB = t.uvB;
    const float sumA = t.sumA, sumB = t.sumB;
    for (int k = 0; k < m; ++k) {
      const float q0 = w0[k], q1 = w1[k], q2 = w2[k], inv = winv[k];
      // uv = Σ q_i uv_i; ∂uv/∂x = (Σ a_i uv_i − uv · Σ a_i) / S (shadeTile explains why).
      const float uu = q0 * t0.x + q1 * t1.x + q2 * t2.x;
      const float vv = q0 * t0.y + q1 * t1.y + q2 * t2.y;
      u[o + k] = uu;
      v[o + k] = vv;
      dudx[o + k] = (uvA.x - uu * sumA) * inv;
      dvdx[o + k] = (uvA.y - vv * sumA) * inv;
      dudy[o + k] = (uvB.x - uu * sumB) * inv;
      dvdy[o + k] = (uvB.y - vv * sumB) * inv;
    }
  }
  // Only a solid or object-coordinate texture reads these (most textured materials do not).
  if (batch.objectSpace) {
    float* __restrict ox = batch.ox; float* __restrict oy = batch.oy; float* __restrict oz = batch.oz;
    const Vec3 o0 = t.objectPosition[0], o1 = t.objectPosition[1], o2 = t.objectPosition[2];
    for (int k = 0; k < m; ++k) {
      const float q0 = w0[k], q1 = w1[k], q2 = w2[k];
      ox[o + k] = q0 * o0.x + q1 * o1.x + q2 * o2.x;
      oy[o + k] = q0 * o0.y + q1 * o1.y + q2 * o2.y;
      oz[o + k] = q0 * o0.z + q1 * o1.z + q2 * o2.z;
    }
  }
  batch.count += n;
}
}  // namespace

// A run of one pixel, most runs on a fine mesh, as one lane: interpolateRun would pay for a whole
// vector of lanes and its set-up.
void ShadeBatch::pushRun(const BatchTriangle& t, int fx, int fy, int n, size_t firstPixel) {
  if (n == 1) pushPoint(t, float(fx), float(fy), firstPixel, uint32_t(fy) * TileGrid::kTileSize + uint32_t(fx));
  else interpolateRun(*this, t, float(fx), float(fy), n, firstPixel);
}

// One lane of interpolateRun, the same operations in the same order.
void ShadeBatch::pushPoint(const BatchTriangle& t, float fx, float fy, size_t film, uint32_t lit) {
  const int k = count;
  float q0 = std::max(0.0f, t.a[0] * fx + t.b[0] * fy + t.c[0]);
  float q1 = std::max(0.0f, t.a[1] * fx + t.b[1] * fy + t.c[1]);
  float q2 = std::max(0.0f, t.a[2] * fx + t.b[2] * fy + t.c[2]);
  float sum = q0 + q1 + q2;
  if (!(sum > 0.0f)) { q0 = q1 = q2 = 1.0f; sum = 3.0f; }
  const float inv = 1.0f / sum;
  q0 *= inv;
  q1 *= inv;
  q2 *= inv;
  px[k] = q0 * t.position[0].x + q1 * t.position[1].x + q2 * t.position[2].x;
  py[k] = q0 * t.position[0].y + q1 * t.position[1].y + q2 * t.position[2].y;
  pz[k] = q0 * t.position[0].z + q1 * t.position[1].z + q2 * t.position[2].z;
  nx[k] = q0 * t.normal[0].x + q1 * t.normal[1].x + q2 * t.normal[2].x;
  ny[k] = q0 * t.normal[0].y + q1 * t.normal[1].y + q2 * t.normal[2].y;
  nz[k] = q0 * t.normal[0].z + q1 * t.normal[1].z + q2 * t.normal[2].z;
  gx[k] = t.geometricNormal.x;
  gy[k] = t.geometricNormal.y;
  gz[k] = t.geometricNormal.z;
  back[k] = t.backFacing ? 1u : 0u;
  scale[k] = t.scale;
  if (textured) {
    const float uu = q0 * t.uv[0].x + q1 * t.uv[1].x + q2 * t.uv[2].x;
    const float vv = q0 * t.uv[0].y + q1 * t.uv[1].y + q2 * t.uv[2].y;
    u[k] = uu;
    v[k] = vv;
    dudx[k] = (t.uvA.x - uu * t.sumA) * inv;
    dvdx[k] = (t.uvA.y - vv * t.sumA) * inv;
    dudy[k] = (t.uvB.x - uu * t.sumB) * inv;
    dvdy[k] = (t.uvB.y - vv * t.sumB) * inv;
  }
  if (objectSpace) {
    ox[k] = q0 * t.objectPosition[0].x + q1 * t.objectPosition[1].x + q2 * t.objectPosition[2].x;
    oy[k] = q0 * t.objectPosition[0].y + q1 * t.objectPosition[1].y + q2 * t.objectPosition[2].y;
    oz[k] = q0 * t.objectPosition[0].z + q1 * t.objectPosition[1].z + q2 * t.objectPosition[2].z;
  }
  pixel[k] = film;
  litOffset[k] = lit;
  ++count;
}

void ShadeBatch::pushFragment(const BatchTriangle& t, float fx, float fy, size_t film, uint32_t lit, uint32_t f, bool named) {
  fragment[count] = f;
  names[count] = named ? 1 : 0;
  pushPoint(t, fx, fy, film, lit);
}

namespace {
// writeShadedPixel's fog and non-finite guard, lane by lane: the view depth z = p · forward, the
// fogged colour (back into L.cr/cg/cb) and how many lanes were not finite (then black). Fog's
// exp stays a scalar call per lane (libm's, for the same bits); the rest vectorises.
GLINT_LANE_CLONES int fogLanes(const ShadeContext& ctx, const ShadeBatch& b, Lanes& L, float* z) {
  const int n = b.count;
  const Vec3 fw = ctx.view->forward;
  const Fog& fog = ctx.scene->fog;
  for (int k = 0; k < n; ++k) z[k] = (b.px[k] * fw.x + b.py[k] * fw.y) + b.pz[k] * fw.z;  // glm::dot's order
  if (fog.mode != FogMode::None) {
    alignas(64) float f[N];
    fogFactorLanes(fog, n, z, f);
    const Rgb fc = fog.color;
    for (int k = 0; k < n; ++k) {
      L.cr[k] = fogBlend(L.cr[k], fc.x, f[k]);
      L.cg[k] = fogBlend(L.cg[k], fc.y, f[k]);
      L.cb[k] = fogBlend(L.cb[k], fc.z, f[k]);
    }
  }
  int nonFinite = 0;
  for (int k = 0; k < n; ++k) {
    const float r = L.cr[k], g = L.cg[k], bl = L.cb[k];
    const bool fr = finiteLane(r), fg = finiteLane(g), fb = finiteLane(bl);
    const bool finite = fr & fg & fb;
    L.cr[k] = pick(finite, r, 0.0f);
    L.cg[k] = pick(finite, g, 0.0f);
    L.cb[k] = pick(finite, bl, 0.0f);
    nonFinite += finite ? 0 : 1;
  }
  return nonFinite;
}
}  // namespace

void flushShadeBatch(const ShadeContext& ctx, ShadeBatch& batch, Film& film, ShadeCounts& counts) {
  if (batch.count == 0) return;
  Lanes lanes;
  shadeLanes(ctx, batch, lanes, counts.rays);
  alignas(64) float z[N];
  counts.nonFinite += fogLanes(ctx, batch, lanes, z);
  if (batch.fragments) {  // multisample fragments: their colours for the resolve; the named one's depth and normal
    for (int k = 0; k < batch.count; ++k) {
      batch.fragmentColor[batch.fragment[k]] = Rgb(lanes.cr[k], lanes.cg[k], lanes.cb[k]);
      if (!batch.names[k]) continue;
      if (!film.depth.empty()) film.depth[batch.pixel[k]] = z[k];
      if (!film.normal.empty()) film.normal[batch.pixel[k]] = Vec3(lanes.nx[k], lanes.ny[k], lanes.nz[k]);
    }
    counts.shaded += batch.count;
    counts.batched += batch.count;
    batch.count = 0;
    return;
  }
  film.setColors(batch.pixel, batch.count, lanes.cr, lanes.cg, lanes.cb);
  if (!film.depth.empty())
    for (int k = 0; k < batch.count; ++k) film.depth[batch.pixel[k]] = z[k];
  if (!film.normal.empty())
    for (int k = 0; k < batch.count; ++k) film.normal[batch.pixel[k]] = Vec3(lanes.nx[k], lanes.ny[k], lanes.nz[k]);
  if (film.hasAlpha())
    for (int k = 0; k < batch.count; ++k) film.setAlpha(batch.pixel[k], 1.0f);
  counts.shaded += batch.count;
  counts.batched += batch.count;
  batch.count = 0;
}

}  // namespace glint
