#include "shading/surface_shader.h"

#include "shading/area_light.h"

namespace glint {

ShadeContext prepareShading(const Scene& scene, const RenderPlan& plan, const RayTracer* tracer) {
  ShadeContext ctx;
  ctx.scene = &scene;
  ctx.view = &plan.view;
  ctx.samplePattern = plan.samplePattern;
  ctx.tracer = tracer;
  ctx.maxDepth = scene.render.maxDepth;
  ctx.instances.reserve(scene.instances.size());
  for (const Instance& inst : scene.instances) {
    const Material& m = scene.materials[inst.material];
    Mat4 renderFromObject = plan.view.renderFrom(inst.worldFromObject);
    const DMat4 clipFromObject = DMat4(plan.view.clipFromRender) * (plan.view.renderFromWorld * inst.worldFromObject);
    ctx.instances.push_back(
        {scene.meshes[inst.mesh].get(), &m, renderFromObject, normalMatrix(renderFromObject), mirrors(renderFromObject), clipFromObject});
  }
  for (size_t i = 0; i < scene.materials.size(); ++i) ctx.tracedReflection.push_back(tracer && plan.tracedReflection[i]);
  for (const DrawItem& d : plan.draws) ctx.drawInstance.push_back(d.instance);
  ctx.lights = prepareLights(scene.lights, plan.view.renderFromWorld);
  ctx.screenShadowSlot.assign(scene.lights.size(), -1);
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const ShadowTechnique t = plan.shadowTechnique[i];
    const bool screen = t == ShadowTechnique::Stencil || t == ShadowTechnique::Projective;
    ctx.tracedShadow.push_back(tracer && (plan.tracedShadow[i] || screen));
  }
  ctx.environment = scene.environment.image ? &scene.environment : nullptr;
  ctx.envmapReflects = plan.envmapReflection;
  ctx.envmapReflection.assign(scene.materials.size(), nullptr);
  ctx.shadowMaps.assign(scene.lights.size(), nullptr);
  ctx.lightmaps.assign(scene.lights.size(), nullptr);
  return ctx;
}

Rgb environmentRadiance(const ShadeContext& ctx, const Vec3& dir) {
  return ctx.environment ? lookupEnvironment(*ctx.environment, dir) : ctx.scene->film.background;
}

CameraRay cameraRay(const ShadeContext& ctx, int px, int py, int width, int height) {
  return cameraRayAt(ctx, float(px) + 0.5f, float(py) + 0.5f, width, height);
}

CameraRay cameraRayAt(const ShadeContext& ctx, float x, float y, int width, int height) {
  const View& view = *ctx.view;
  const Camera& cam = ctx.scene->camera;
  const float w = float(width), h = float(height);
  // The camera's axes in render space (rotation only: render space has the eye at the origin).
  const Mat3 renderFromCamera = Mat3(glm::mat3(cam.worldFromCamera));
  const float aspect = w / h;
  const float ndcX = x / w * 2.0f - 1.0f, ndcY = 1.0f - y / h * 2.0f;
  CameraRay ray;
  if (view.projection == Projection::Perspective) {
    const float tanHalf = std::tan(glm::radians(cam.fovYDegrees) * 0.5f);
    ray.dir = glm::normalize(renderFromCamera * Vec3(ndcX * tanHalf * aspect, ndcY * tanHalf, -1.0f));
    ray.tMin = view.near / std::max(1e-30f, glm::dot(ray.dir, view.forward));  // the near plane, as the rasterizer clips
  } else {
    const float halfH = 0.5f * cam.orthoHeight;
    ray.origin = renderFromCamera * Vec3(ndcX * halfH * aspect, ndcY * halfH, 0.0f);
    ray.dir = view.forward;
    ray.tMin = view.near;
  }
  return ray;
}

SurfaceSample surfaceFromHit(const ShadeContext& ctx, const RayHit& hit, const Vec3& rayDir) {
  const InstanceShading& inst = ctx.instances[hit.instance];
  const Mesh& mesh = *inst.mesh;
  const uint32_t* tri = &mesh.indices[3 * size_t(hit.primitive)];
  const float b0 = 1.0f - hit.u - hit.v, b1 = hit.u, b2 = hit.v;
  Vec3 pObj = b0 * mesh.positions[tri[0]] + b1 * mesh.positions[tri[1]] + b2 * mesh.positions[tri[2]];
  Vec3 nObj = b0 * mesh.normals[tri[0]] + b1 * mesh.normals[tri[1]] + b2 * mesh.normals[tri[2]];
  SurfaceSample s;
  s.material = inst.material;
  s.instance = hit.instance;
  s.primitive = hit.primitive;
  s.bary = Vec3(b0, b1, b2);
  s.position = Vec3(inst.renderFromObject * Vec4(pObj, 1.0f));
  Vec3 pr[3];  // the triangle in render space: the offset scale, and the UV frame below
  for (int k = 0; k < 3; ++k) {
    pr[k] = Vec3(inst.renderFromObject * Vec4(mesh.positions[tri[k]], 1.0f));
    s.scale = std::max({s.scale, std::abs(pr[k].x), std::abs(pr[k].y), std::abs(pr[k].z)});
  }
  Vec3 ng = inst.normalFromObject * glm::cross(mesh.positions[tri[1]] - mesh.positions[tri[0]], mesh.positions[tri[2]] - mesh.positions[tri[0]]);
  float gl = glm::length(ng);
  ng = gl > 0.0f && std::isfinite(gl) ? ng / gl : -rayDir;
  Vec3 n = inst.normalFromObject * nObj;
  float nl = glm::length(n);
  n = nl > 0.0f && std::isfinite(nl) ? n / nl : ng;
  // A ray can reach the back of a one-sided surface (from inside a closed mesh, or an open
  // one): it is shaded like a two-sided surface seen from that side.
  if (glm::dot(ng, rayDir) > 0.0f) {
    ng = -ng;
    n = -n;
    s.backFace = true;
  }
  if (inst.material->textured() || !mesh.colors.empty()) {
    if (!mesh.colors.empty()) s.texture.color = b0 * mesh.colors[tri[0]] + b1 * mesh.colors[tri[1]] + b2 * mesh.colors[tri[2]];
    if (!mesh.lightmapUvs.empty()) s.texture.uv1 = b0 * mesh.lightmapUvs[tri[0]] + b1 * mesh.lightmapUvs[tri[1]] + b2 * mesh.lightmapUvs[tri[2]];
    if (!mesh.uvs.empty()) {
      const Vec2 uv[3] = {mesh.uvs[tri[0]], mesh.uvs[tri[1]], mesh.uvs[tri[2]]};
      s.texture.uv = b0 * uv[0] + b1 * uv[1] + b2 * uv[2];
      triangleUvFrame(pr, uv, s.frame.dpdu, s.frame.dpdv);
    }
    s.texture.objectPosition = pObj;
    if (!mesh.tangents.empty()) {
      Vec4 t = b0 * mesh.tangents[tri[0]] + b1 * mesh.tangents[tri[1]] + b2 * mesh.tangents[tri[2]];
      const float w = mesh.tangents[tri[0]].w < 0.0f ? -1.0f : 1.0f;
      s.frame.tangent = Vec4(Mat3(inst.renderFromObject) * Vec3(t), inst.mirrored ? -w : w);
    }
  }
  s.normal = n;
  s.geometricNormal = ng;
  return s;
}

VisibilitySource visibilitySource(const ShadeContext& ctx, size_t light, bool screenMasks) {
  if (ctx.anyShadowMap && ctx.shadowMaps[light]) return VisibilitySource::ShadowMap;
  if (ctx.anyScreenShadow && screenMasks && ctx.screenShadowSlot[light] >= 0) return VisibilitySource::ScreenMask;
  if (ctx.anyLightmap && ctx.lightmaps[light]) return VisibilitySource::Unshadowed;  // only reached off the baked objects
  return ctx.tracedShadow[light] ? VisibilitySource::Ray : VisibilitySource::Unshadowed;
}

ShadowRay shadowRay(const Vec3& position, const Vec3& geometricNormal, float scale, const Vec3& dir, float distance) {
  const Vec3 ng = glm::dot(geometricNormal, dir) >= 0.0f ? geometricNormal : -geometricNormal;
  // Stop just short of the light so that geometry at the light itself (a lamp's bulb) does not
  // shadow it; the margin is relative, so it scales with the scene.
  const float tFar = std::isfinite(distance) ? distance * (1.0f - 1e-4f) : std::numeric_limits<float>::infinity();
  return {offsetRayOrigin(position, ng, scale), dir, tFar};
}

float areaLightVisibility(const ShadeContext& ctx, size_t light, const Vec3& position, const Vec3& geometricNormal, float scale, const Vec3& dir,
                          TraceCounts& counts) {
  const AreaLight& area = ctx.lights[light].light.area;
  const AreaFrame frame = areaFrame(area, Vec3(ctx.lights[light].position), dir);
  // The offset is on the side of the light's centre; a sample behind the surface's plane (a light
  // straddling the horizon) is not seen from the point, and counts as occluded.
  const Vec3 ng = glm::dot(geometricNormal, dir) >= 0.0f ? geometricNormal : -geometricNormal;
  const Vec3 origin = offsetRayOrigin(position, ng, scale);
  StratumJitter jitter(position, uint32_t(light), area.seed);
  const int n = area.samples;
  Vec3 origins[8], dirs[8];
  float tFar[8];
  bool blocked[8];
  int m = 0, visible = 0;
  auto trace = [&] {
    ctx.tracer->occluded8(m, origins, dirs, tFar, blocked);
    counts.shadowRays += uint64_t(m);
    for (int k = 0; k < m; ++k) visible += blocked[k] ? 0 : 1;
    m = 0;
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float u = (float(i) + jitter.next()) / float(n), v = (float(j) + jitter.next()) / float(n);
      const Vec3 d = areaPoint(frame, u, v) - position;
      const float len = glm::length(d);
      if (!(len > 0.0f) || !(glm::dot(d, ng) > 0.0f)) continue;  // at the point itself, or below its horizon
      origins[m] = origin;
      dirs[m] = d / len;
      tFar[m] = len * (1.0f - 1e-4f);
      if (++m == 8) trace();
    }
  if (m) trace();
  return float(visible) / float(n * n);
}

float lightVisibility(const ShadeContext& ctx, size_t light, const Vec3& position, const Vec3& geometricNormal, float scale,
                      const uint8_t* screenLit, size_t screenStride, const Vec3& dir, float distance, TraceCounts& counts) {
  switch (visibilitySource(ctx, light, screenLit != nullptr)) {
    case VisibilitySource::ShadowMap: {
      const Vec3 ng = glm::dot(geometricNormal, dir) >= 0.0f ? geometricNormal : -geometricNormal;
      const float v = shadowMapVisibility(*ctx.shadowMaps[light], position, ng, dir);
      if (v >= 0.0f) return v;
      // Outside a map fitted to the view (a reflection's hit out of view): a shadow ray where a BVH
      // exists, else unshadowed.
      if (!ctx.tracer) return 1.0f;
      break;
    }
    case VisibilitySource::ScreenMask: return screenLit[size_t(ctx.screenShadowSlot[light]) * screenStride] ? 1.0f : 0.0f;
    case VisibilitySource::Unshadowed: return 1.0f;
    case VisibilitySource::Ray: break;
  }
  if (ctx.lights[light].light.area.present()) return areaLightVisibility(ctx, light, position, geometricNormal, scale, dir, counts);
  const ShadowRay ray = shadowRay(position, geometricNormal, scale, dir, distance);
  ++counts.shadowRays;
  return ctx.tracer->occluded(ray.origin, ray.dir, ray.tFar) ? 0.0f : 1.0f;
}

namespace {

// Shadows: a shadow-map lookup for lights that have a map; otherwise one occlusion ray per light
// with ray-traced shadows, from the surface (offset along the geometric normal on the light's
// side) to the light (point, spot) or to infinity (directional).
struct TracedVisibility {
  const ShadeContext& ctx;
  const SurfaceSample& s;
  TraceCounts& counts;
  template <class T>
  T operator()(size_t light, const TVec3<T>& l, T distance) const {
    return T(lightVisibility(ctx, light, s.position, s.geometricNormal, s.scale, s.screenLit, s.screenStride, Vec3(l), float(distance), counts));
  }
  // A light-mapped light on a baked object: the map's diffuse irradiance factor and visibility.
  template <class T>
  bool baked(size_t light, TVec3<T>& irradiance, T& visibility) const {
    if (!ctx.anyLightmap || !ctx.lightmaps[light] || s.instance == SurfaceSample::kNoInstance || s.backFace) return false;
    const auto& maps = ctx.lightmaps[light]->perInstance;
    if (s.instance >= maps.size() || !maps[s.instance]) return false;
    const Vec4 t = maps[s.instance]->sample(s.primitive, s.bary);
    irradiance = TVec3<T>(Vec3(t));
    visibility = T(t.w);
    return true;
  }
};

}  // namespace

float surfaceLightVisibility(const ShadeContext& ctx, const SurfaceSample& s, size_t light, TraceCounts& counts) {
  const ShadingLight& sl = ctx.lights[light];
  if (sl.light.type == LightType::Ambient) return 1.0f;
  if (!ctx.tracer && !ctx.anyShadowMap && !ctx.anyScreenShadow && !ctx.anyLightmap) return 1.0f;  // shadeSurface's every-light-visible case
  // shadeBlinnPhong's order: a light map's baked visibility first, then the weight test, then the lookup.
  const TracedVisibility v{ctx, s, counts};
  Vec3 irradiance;
  float baked;
  if (v.baked(light, irradiance, baked)) return baked;
  Vec3 l;
  float distance;
  const SurfacePoint<float> p{s.position, s.normal, Vec3(0.0f)};
  if (!(lightDirection(sl, p, l, distance) > 0.0f)) return 1.0f;  // the light does not reach: nothing to occlude
  return v(light, l, distance);
}

Rgb shadeSurface(const ShadeContext& ctx, const SurfaceSample& s, const Vec3& toViewer, int depth, TraceCounts& counts) {
  const Material& m = *s.material;
  ShadedMaterial terms(m);
  Vec3 normal = s.normal;
  if (m.textured() || s.texture.color != Vec4(1.0f)) {  // textures, or the mesh's vertex colours
    TexturePoint tp = s.texture;
    tp.normal = s.normal;
    tp.reflection = glm::reflect(-toViewer, s.normal);
    terms = evaluateMaterial(*ctx.scene, m, tp);
    if (m.normalMap.bound() || m.heightMap.bound()) {
      // The map is defined on the front side; a surface seen from behind bends the flipped normal.
      Vec3 front = s.backFace ? -s.normal : s.normal;
      Vec3 bent = mapNormal(*ctx.scene, m, s.texture, s.frame, front);
      normal = s.backFace ? -bent : bent;
    }
  }
  const SurfacePoint<float> p{s.position, normal, toViewer};
  Rgb c = ctx.tracer || ctx.anyShadowMap || ctx.anyScreenShadow || ctx.anyLightmap ? shadeBlinnPhong(terms, ctx.lights, p, TracedVisibility{ctx, s, counts})
                     : shadeBlinnPhong(terms, ctx.lights, p);
  const size_t materialIndex = static_cast<size_t>(s.material - ctx.scene->materials.data());
  if (terms.reflectivity == Rgb(0.0f)) return c;
  if (!ctx.envmapReflects.empty() && ctx.envmapReflects[materialIndex]) {
    // The environment-mapped approximation: the mirror direction read from a map, as if every
    // reflected object were infinitely far (or the point were at the probe). No bounce limit
    // applies: it is one lookup.
    Vec3 r = glm::reflect(-toViewer, normal);
    if (glm::dot(r, s.geometricNormal) <= 0.0f) r = glm::reflect(-toViewer, s.geometricNormal);
    const EnvironmentMap* map = ctx.envmapReflection[materialIndex];
    return c + terms.reflectivity * (map ? lookupEnvironment(*map, r) : environmentRadiance(ctx, r));
  }
  if (depth >= ctx.maxDepth || !ctx.tracedReflection[materialIndex]) return c;
  // Mirror direction about the shading normal; if that dips below the geometric surface (a
  // shading normal far from the geometric one), mirror about the geometric normal instead.
  Vec3 r = glm::reflect(-toViewer, normal);
  if (glm::dot(r, s.geometricNormal) <= 0.0f) r = glm::reflect(-toViewer, s.geometricNormal);
  float rl = glm::length(r);
  if (!(rl > 0.0f)) return c;
  r /= rl;
  ++counts.reflectionRays;
  RayHit hit;
  Rgb incoming = environmentRadiance(ctx, r);  // escaped: the environment at infinity
  if (ctx.tracer->intersect(offsetRayOrigin(s.position, s.geometricNormal, s.scale), r, hit)) {
    SurfaceSample h = surfaceFromHit(ctx, hit, r);
    incoming = shadeSurface(ctx, h, -r, depth + 1, counts);
  }
  return c + terms.reflectivity * incoming;
}

}  // namespace glint
