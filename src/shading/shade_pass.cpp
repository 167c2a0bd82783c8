#include "shading/shade_pass.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>

#include "core/lanes.h"
#include "shading/fog.h"
#include "shading/shade_batch.h"
#include "shading/surface_aovs.h"

namespace glint {

ShadeCounts shadeTileInDouble(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film) {
  const TileRect& rect = vis.rect;
  const View& view = *ctx.view;
  const Scene& scene = *ctx.scene;
  ShadeCounts counts;
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const uint32_t id = vis.id[vis.index(px, py)];
      if (id == kNoTriangle) {
        film.setColor(i, scene.film.background);
        film.setAlpha(i, 0.0f);
        continue;
      }
      const SetupTriangle& t = bins.triangle(id);
      const uint32_t instance = ctx.drawInstance[t.draw];
      const Instance& inst = scene.instances[instance];
      const Mesh& mesh = *scene.meshes[inst.mesh];
      const uint32_t* tri = &mesh.indices[3 * size_t(t.primitive)];
      const DMat4 renderFromObject = view.renderFromWorld * inst.worldFromObject;
      const DMat3 normalFromObject = glm::transpose(glm::inverse(DMat3(renderFromObject)));
      const DVec3 b = originalBarycentricsDouble(ctx, bins, id, px, py);
      DVec3 p(0.0), n(0.0);
      DVec3 pr[3];
      for (int k = 0; k < 3; ++k) {
        pr[k] = DVec3(renderFromObject * DVec4(DVec3(mesh.positions[tri[k]]), 1.0));
        p += b[k] * pr[k];
        n += b[k] * (normalFromObject * DVec3(mesh.normals[tri[k]]));
      }
      DVec3 g = glm::cross(pr[1] - pr[0], pr[2] - pr[0]);
      if (glm::determinant(DMat3(renderFromObject)) < 0.0) g = -g;
      const double gl = glm::length(g);
      g = gl > 0.0 ? g / gl : -DVec3(view.forward);
      const double nl = glm::length(n);
      n = nl > 0.0 && std::isfinite(nl) ? n / nl : g;
      if (t.backFacing) n = -n;
      DVec3 toViewer = view.projection == Projection::Orthographic ? -DVec3(view.forward) : -p;
      const double vl = glm::length(toViewer);
      toViewer = vl > 0.0 ? toViewer / vl : -DVec3(view.forward);
      const SurfacePoint<double> sp{p, n, toViewer};
      DVec3 c = shadeBlinnPhong(scene.materials[inst.material], ctx.lights, sp);
      c = applyFog(scene.fog, glm::dot(p, DVec3(view.forward)), c);
      Rgb out(c);
      if (!isFinite(out)) { out = Rgb(0.0f); ++counts.nonFinite; }
      film.setColor(i, out);
      film.setAlpha(i, 1.0f);
      ++counts.shaded;
    }
  return counts;
}

namespace {

// What the shading loop needs of the triangle under the current pixel; neighbouring pixels
// usually share it, so it is built once per run of equal ids.
struct TriangleShading {
  uint32_t id = kNoTriangle;
  // Screen-space barycentric planes q_k = a_k·x + b_k·y + c_k of the original triangle's corners
  // (from its unsnapped vertices, interpolationPlanes), in pixel units relative to the tile
  // origin so that float keeps full precision; λ_k = q_k / Σ q. Render-space attributes of the
  // three corners; the unit geometric normal of the front side (counter-clockwise).
  BatchTriangle geo;
  const Material* material;
  bool batched;  // shaded through a ShadeBatch (plain Blinn-Phong, shade_batch.h)
  uint32_t instance, primitive;
  // Textured materials only (UVs and object positions are in `geo`): per corner tangent;
  // the triangle's UV frame.
  bool textured;
  bool objectSpace;  // a texture of the material reads the object-space position
  Vec4 tangent[3];
  bool hasTangents;
  SurfaceFrame frame;
  bool hasColors;  // the mesh's vertex colours, per corner
  Vec4 color[3];
  bool hasUv1;  // TEXCOORD_1 for a material that reads it: per corner, and Σ a_i uv1_i, Σ b_i uv1_i
  Vec2 uv1[3], uv1A, uv1B;
};

// What pixelSample reads beyond ts.geo of a textured triangle: the corner tangents, TEXCOORD_1,
// vertex colours and the UV frame (dP/du, dP/dv) that normal maps bend the normal in.
void buildUnbatchedAttributes(const Mesh& mesh, const uint32_t* tri, bool mirrored, const Vec3 pw[3], TriangleShading& ts) {
  if (ts.hasTangents)
    for (int k = 0; k < 3; ++k) ts.tangent[k] = mesh.tangents[tri[k]];
  if (ts.hasUv1) {
    for (int k = 0; k < 3; ++k) ts.uv1[k] = mesh.lightmapUvs[tri[k]];
    ts.uv1A = ts.geo.a[0] * ts.uv1[0] + ts.geo.a[1] * ts.uv1[1] + ts.geo.a[2] * ts.uv1[2];
    ts.uv1B = ts.geo.b[0] * ts.uv1[0] + ts.geo.b[1] * ts.uv1[1] + ts.geo.b[2] * ts.uv1[2];
  }
  if (ts.hasColors)
    for (int k = 0; k < 3; ++k) ts.color[k] = mesh.colors[tri[k]];
  triangleUvFrame(pw, ts.geo.uv, ts.frame.dpdu, ts.frame.dpdv);
  if (ts.hasTangents) {
    const float w = mesh.tangents[tri[0]].w < 0.0f ? -1.0f : 1.0f;
    ts.frame.tangent.w = mirrored ? -w : w;
  }
}

// `planes`: interpolationPlanes(ctx, bins, id, rect.x0, rect.y0), which the caller may have set up
// in lanes with the tile's other triangles.
void buildTriangle(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, const BarycentricPlanes& planes, TriangleShading& ts) {
  const SetupTriangle& t = bins.triangle(id);
  const InstanceShading& d = ctx.instances[ctx.drawInstance[t.draw]];
  const Mesh& mesh = *d.mesh;
  const uint32_t* tri = &mesh.indices[3 * size_t(t.primitive)];
  ts.id = id;
  ts.material = d.material;
  const ShadeContext::MaterialShading& ms = ctx.materialShading[size_t(d.material - ctx.scene->materials.data())];
  // Vertex colours vary per pixel: such triangles take the per-pixel path, with texture points.
  ts.hasColors = !mesh.colors.empty();
  ts.batched = ms.batched && !ts.hasColors;
  ts.textured = ms.textured || ts.hasColors;
  ts.objectSpace = ms.objectSpace;
  ts.instance = ctx.drawInstance[t.draw];
  ts.primitive = t.primitive;
  ts.geo.backFacing = t.backFacing;
  // Planes and attributes are the original triangle's, corner by corner (clipped or not).
  for (int k = 0; k < 3; ++k) {
    ts.geo.a[k] = static_cast<float>(planes.a[k]);
    ts.geo.b[k] = static_cast<float>(planes.b[k]);
    ts.geo.c[k] = static_cast<float>(planes.c[k]);
  }
  Vec3 pw[3];
  for (int k = 0; k < 3; ++k) {
    pw[k] = Vec3(d.renderFromObject * Vec4(mesh.positions[tri[k]], 1.0f));
    ts.geo.position[k] = pw[k];
    ts.geo.normal[k] = d.normalFromObject * mesh.normals[tri[k]];
  }
  if (ts.textured) {
    const bool hasUv = !mesh.uvs.empty();
    for (int k = 0; k < 3; ++k) {
      ts.geo.uv[k] = hasUv ? mesh.uvs[tri[k]] : Vec2(0.0f);
      ts.geo.objectPosition[k] = mesh.positions[tri[k]];
    }
    ts.geo.sumA = ts.geo.a[0] + ts.geo.a[1] + ts.geo.a[2];
    ts.geo.sumB = ts.geo.b[0] + ts.geo.b[1] + ts.geo.b[2];
    ts.geo.uvA = ts.geo.a[0] * ts.geo.uv[0] + ts.geo.a[1] * ts.geo.uv[1] + ts.geo.a[2] * ts.geo.uv[2];
    ts.geo.uvB = ts.geo.b[0] * ts.geo.uv[0] + ts.geo.b[1] * ts.geo.uv[1] + ts.geo.b[2] * ts.geo.uv[2];
    // The rest serves pixelSample only: a batched triangle's pixels read ts.geo alone (its
    // material has no normal or height map and reads no TEXCOORD_1: batchShadable), so its
    // tangent frame and corner tangents are not built.
    ts.hasTangents = !ts.batched && !mesh.tangents.empty();
    ts.hasUv1 = !ts.batched && !mesh.lightmapUvs.empty() && d.material->readsUv1();
    if (!ts.batched) buildUnbatchedAttributes(mesh, tri, d.mirrored, pw, ts);
  }
  ts.geo.scale = 0.0f;
  for (const Vec3& v : pw) ts.geo.scale = std::max({ts.geo.scale, std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  Vec3 g = glm::cross(pw[1] - pw[0], pw[2] - pw[0]);
  if (d.mirrored) g = -g;  // the front side of a mirrored triangle is the other side of its render-space winding
  float gl = glm::length(g);
  ts.geo.geometricNormal = gl > 0.0f && std::isfinite(gl) ? g / gl : -ctx.view->forward;
}

}  // namespace

namespace {
// What a pixel that sees no surface shows: the environment along its camera ray, or the
// background colour.
Rgb backgroundPixel(const ShadeContext& ctx, const Film& film, int px, int py) {
  if (!ctx.environment) return ctx.scene->film.background;
  return lookupEnvironment(*ctx.environment, cameraRay(ctx, px, py, film.width, film.height).dir);
}
}  // namespace

void fillBackground(const ShadeContext& ctx, const TileRect& rect, Film& film) {
  const size_t n = size_t(rect.x1 - rect.x0);
  for (int py = rect.y0; py < rect.y1; ++py) {
    const size_t row = film.index(rect.x0, py);
    if (ctx.environment) {
      for (int px = rect.x0; px < rect.x1; ++px) film.setColor(film.index(px, py), backgroundPixel(ctx, film, px, py));
    } else {
      film.fillColor(row, n, ctx.scene->film.background);  // most of a typical frame's tiles
    }
    if (!film.depth.empty()) std::fill_n(film.depth.begin() + ptrdiff_t(row), n, ctx.view->far);  // background: the far plane
    if (!film.normal.empty()) fillVec3(film.normal.data() + row, n, Vec3(0.0f));
    film.fillAlpha(row, n, 0.0f);  // nothing covers it
    film.clearSurfaceAovs(row, n);
  }
}

// The surface point of an unbatched pixel at (fx, fy) in the tile, from its triangle's shading
// set-up: perspective-correct weights, the interpolated attributes and their exact derivatives.
// Inlined: it is the per-pixel path's body, split out only to be read on its own.
[[gnu::always_inline]] inline SurfaceSample pixelSample(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, const TriangleShading& ts, float fx, float fy,
                                                        const uint8_t* screenLit, int tilePixel) {
  // Perspective-correct weights: the planes already carry 1/w_i; renormalise. The sum is
  // > 0 inside the triangle (w > 0 after clipping); guard it anyway.
  float q0 = std::max(0.0f, ts.geo.a[0] * fx + ts.geo.b[0] * fy + ts.geo.c[0]);
  float q1 = std::max(0.0f, ts.geo.a[1] * fx + ts.geo.b[1] * fy + ts.geo.c[1]);
  float q2 = std::max(0.0f, ts.geo.a[2] * fx + ts.geo.b[2] * fy + ts.geo.c[2]);
  float sum = q0 + q1 + q2;
  if (!(sum > 0.0f)) { q0 = q1 = q2 = 1.0f; sum = 3.0f; }
  const float inv = 1.0f / sum;
  q0 *= inv; q1 *= inv; q2 *= inv;
  const Vec3 position = q0 * ts.geo.position[0] + q1 * ts.geo.position[1] + q2 * ts.geo.position[2];
  Vec3 n = q0 * ts.geo.normal[0] + q1 * ts.geo.normal[1] + q2 * ts.geo.normal[2];
  float nlen = glm::length(n);
  // Opposite vertex normals can cancel: fall back to the geometric normal.
  n = nlen > 0.0f && std::isfinite(nlen) ? n / nlen : ts.geo.geometricNormal;
  // Only two-sided surfaces reach here back-facing: seen from behind, both normals flip.
  if (ts.geo.backFacing) n = -n;
  SurfaceSample sample;
  sample.material = ts.material;
  sample.scale = ts.geo.scale;
  sample.position = position;
  sample.normal = n;
  sample.geometricNormal = ts.geo.backFacing ? -ts.geo.geometricNormal : ts.geo.geometricNormal;
  sample.backFace = ts.geo.backFacing;
  sample.instance = ts.instance;
  sample.primitive = ts.primitive;
  sample.bary = Vec3(q0, q1, q2);  // the planes are the original corners'
  if (screenLit) {
    sample.screenLit = screenLit + tilePixel;
    sample.screenStride = TileTarget::kPixels;
  }
  if (ts.textured) {
    // uv = Σ q_i uv_i / S with S = Σ q_i, each q_i affine in the pixel position: the
    // derivative is exact under perspective, ∂uv/∂x = (Σ a_i uv_i − uv · Σ a_i) / S.
    const Vec2 uv = q0 * ts.geo.uv[0] + q1 * ts.geo.uv[1] + q2 * ts.geo.uv[2];
    sample.texture.uv = uv;
    sample.texture.duv.dx = (ts.geo.uvA - uv * ts.geo.sumA) * inv;
    sample.texture.duv.dy = (ts.geo.uvB - uv * ts.geo.sumB) * inv;
    sample.texture.objectPosition = q0 * ts.geo.objectPosition[0] + q1 * ts.geo.objectPosition[1] + q2 * ts.geo.objectPosition[2];
    sample.frame = ts.frame;
    if (ts.hasColors) sample.texture.color = q0 * ts.color[0] + q1 * ts.color[1] + q2 * ts.color[2];
    if (ts.hasUv1) {  // as uv above
      const Vec2 uv1 = q0 * ts.uv1[0] + q1 * ts.uv1[1] + q2 * ts.uv1[2];
      sample.texture.uv1 = uv1;
      sample.texture.duv1.dx = (ts.uv1A - uv1 * ts.geo.sumA) * inv;
      sample.texture.duv1.dy = (ts.uv1B - uv1 * ts.geo.sumB) * inv;
    }
    if (ts.hasTangents) {
      const Vec4 t = q0 * ts.tangent[0] + q1 * ts.tangent[1] + q2 * ts.tangent[2];
      const InstanceShading& d = ctx.instances[ctx.drawInstance[bins.triangle(id).draw]];
      sample.frame.tangent = Vec4(Mat3(d.renderFromObject) * Vec3(t), ts.frame.tangent.w);
    }
  }
  return sample;
}

namespace {
// A tile's rows meet the same triangles again (a triangle of 25 pixels spans about 5 rows), so
// each one's shading set-up is kept in a small direct-mapped cache for the tile instead of being
// rebuilt for each run. Consecutive ids map to consecutive slots.
//
// The interpolation planes, a fifth of a frame of small triangles when set up one by one, are set
// up in lanes, kLanes triangles at a time, where the tile's builds are known beforehand
// (planBuilds): lookups then take them in order. A lookup that is not the next planned build (if
// the plan and the loop ever disagree) sets its planes up alone: the same bits either way.
struct TriangleCache {
  static constexpr uint32_t kSlots = 32;
  std::array<TriangleShading, kSlots> recent;
  const uint32_t* planned = nullptr;  // the ids this tile's lookups will build, in order
  uint32_t plannedCount = 0, next = 0, chunkBegin = 0, chunkEnd = 0;
  uint64_t builds = 0, buildsInLanes = 0;
  BarycentricPlanesLanes chunk;  // planned[chunkBegin … chunkEnd)'s planes
  TriangleCache() {
    for (TriangleShading& slot : recent) slot.id = kNoTriangle;
  }
  const TriangleShading& get(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, const TileRect& rect) {
    TriangleShading& slot = recent[id % kSlots];
    if (slot.id != id) {
      buildTriangle(ctx, bins, id, planes(ctx, bins, id, rect), slot);
      ++builds;
    }
    return slot;
  }
  BarycentricPlanes planes(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, const TileRect& rect) {
    if (next >= plannedCount || planned[next] != id) return interpolationPlanes(ctx, bins, id, rect.x0, rect.y0);
    if (next == chunkEnd) {
      const int n = int(std::min<uint32_t>(BarycentricPlanesLanes::kLanes, plannedCount - next));
      interpolationPlanesLanes(ctx, bins, planned + next, n, rect.x0, rect.y0, chunk);
      chunkBegin = next;
      chunkEnd = next + uint32_t(n);
    }
    const uint32_t j = next++ - chunkBegin;
    ++buildsInLanes;
    BarycentricPlanes p;
    for (int k = 0; k < 3; ++k) {
      p.a[k] = chunk.a[k][j];
      p.b[k] = chunk.b[k][j];
      p.c[k] = chunk.c[k][j];
    }
    return p;
  }
};

// Bit x of the result: row[x] differs from row[x − 1] (bit 0 always set), for a row of n ≤ 64
// pixels. The comparisons as a lane loop, one byte each; eight such bytes (0 or 1) packed into
// eight bits by one multiplication (byte i lands on bit 56 + i, and no two products carry).
// (File-local: see shade_batch.cpp on target_clones.)
GLINT_LANE_CLONES uint64_t runStarts(const uint32_t* row, int n) {
  alignas(64) uint8_t differs[TileGrid::kTileSize] = {};
  differs[0] = 1;
  for (int x = 1; x < n; ++x) differs[x] = uint8_t(row[x] != row[x - 1]);
  uint64_t bits = 0;
  for (int w = 0; w < TileGrid::kTileSize / 8; ++w) {
    uint64_t bytes;
    std::memcpy(&bytes, differs + 8 * w, 8);
    bits |= ((bytes * 0x0102040810204080ull) >> 56) << (8 * w);
  }
  return bits;
}

// The ids a TriangleCache will build for shadeTile's single-sample loop, in order, into `out`
// (room for a tile's pixels), and each row's run starts (runStarts) into starts[row]; returns
// the count of builds. The loop looks a triangle up at each surface pixel whose id differs from
// the previous surface pixel's (scan order, background skipped), and a lookup builds when the
// id's slot holds another triangle: that, replayed on the ids alone. Only a row's run starts can
// be such pixels (the others repeat the pixel before them).
uint32_t planBuilds(const TileTarget& vis, uint32_t* out, uint64_t* starts) {
  std::array<uint32_t, TriangleCache::kSlots> held;
  held.fill(kNoTriangle);
  uint32_t last = kNoTriangle, count = 0;
  const int width = vis.rect.x1 - vis.rect.x0;
  for (int py = vis.rect.y0; py < vis.rect.y1; ++py) {
    const uint32_t* row = &vis.id[vis.index(vis.rect.x0, py)];
    starts[py - vis.rect.y0] = runStarts(row, width);
    for (uint64_t s = starts[py - vis.rect.y0]; s != 0; s &= s - 1) {
      const uint32_t id = row[std::countr_zero(s)];
      if (id == kNoTriangle || id == last) continue;
      last = id;
      uint32_t& slot = held[id % TriangleCache::kSlots];
      if (slot != id) out[count++] = slot = id;
    }
  }
  return count;
}

// An edge pixel of a multisampled tile, its fragments from fragments[f] on: each shaded once at
// the centroid of its samples with its first sample's screen-space shadow masks (through the
// fragment batch `batch` where its material allows, bit for bit the per-pixel path) into
// resolved.color; resolveEdgePixels sums them. A background fragment shows what a single-sample
// pixel shows there (the environment along the centre ray); depth and normal are the surface's
// that `vis` names. Shaded in scan order with the other pixels, so their triangles' set-up is
// still cached. Returns the next pixel's first fragment.
size_t shadeEdgePixel(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, MultisampleTile& ms, size_t f, TriangleCache& cache,
                      ShadeBatch& batch, Film& film, ShadeCounts& counts) {
  const TileRect& rect = vis.rect;
  const std::vector<PixelFragment>& fragments = ms.resolved.fragments;
  std::vector<Rgb>& color = ms.resolved.color;
  const uint32_t sampleStride = uint32_t(ms.slots) * TileTarget::kPixels;
  const uint16_t pixel = fragments[f].pixel;
  const int px = rect.x0 + pixel % TileGrid::kTileSize, py = rect.y0 + pixel / TileGrid::kTileSize;
  const size_t i = film.index(px, py);
  bool named = false;
  for (; f < fragments.size() && fragments[f].pixel == pixel; ++f) {
    const PixelFragment& fr = fragments[f];
    if (fr.id == kNoTriangle) {
      color[f] = backgroundPixel(ctx, film, px, py);
      continue;
    }
    const bool names = !named && fr.id == vis.id[pixel];
    named |= names;
    const TriangleShading& ts = cache.get(ctx, bins, fr.id, rect);
    const float fx = float(px - rect.x0) + fr.dx, fy = float(py - rect.y0) + fr.dy;
    if (ts.batched) {
      if (batch.material != ts.material || batch.full()) flushShadeBatch(ctx, batch, film, counts);
      batch.material = ts.material;
      batch.textured = ts.textured;
      batch.objectSpace = ts.objectSpace;
      batch.pushFragment(ts.geo, fx, fy, i, fr.firstSample * sampleStride + pixel, uint32_t(f), names);
      continue;
    }
    const SurfaceSample s = pixelSample(ctx, bins, fr.id, ts, fx, fy, ms.slots ? ms.litOf(fr.firstSample) : nullptr, pixel);
    float z = 0.0f;
    color[f] = shadedColor(ctx, s, counts, z);
    ++counts.shaded;
    if (!names) continue;
    if (!film.depth.empty()) film.depth[i] = z;
    if (!film.normal.empty()) film.normal[i] = s.normal;
  }
  if (!named && !film.depth.empty()) film.depth[i] = ctx.view->far;
  if (!named && !film.normal.empty()) film.normal[i] = Vec3(0.0f);
  return f;
}

// The box resolve of the edge pixels once all their fragments are shaded: colour Σ (samples / n)
// × colour in fragment order, coverage the share of samples on a surface.
void resolveEdgePixels(const MultisampleTile& ms, const TileRect& rect, Film& film) {
  const std::vector<PixelFragment>& fragments = ms.resolved.fragments;
  const float perSample = 1.0f / float(ms.pattern.count);
  for (size_t f = 0; f < fragments.size();) {
    const uint16_t pixel = fragments[f].pixel;
    const size_t i = film.index(rect.x0 + pixel % TileGrid::kTileSize, rect.y0 + pixel / TileGrid::kTileSize);
    Rgb sum(0.0f);
    int covered = 0;
    for (; f < fragments.size() && fragments[f].pixel == pixel; ++f) {
      sum += float(fragments[f].samples) * perSample * ms.resolved.color[f];
      covered += fragments[f].id != kNoTriangle ? fragments[f].samples : 0;
    }
    film.setColor(i, sum);
    film.setAlpha(i, float(covered) * perSample);
  }
}
}  // namespace

ShadeCounts shadeTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film, const uint8_t* screenLit, MultisampleTile* msaa) {
  const TileRect& rect = vis.rect;
  const View& view = *ctx.view;
  ShadeCounts counts;
  TriangleCache cache;
  const TriangleShading* current = nullptr;
  ShadeBatch batch;
  batch.screenLit = screenLit;
  // Multisampled: the pixels whose samples differ are shaded by fragment, through their own batch.
  const uint8_t* edge = msaa ? msaa->resolved.edge.data() : nullptr;
  auto centreShaded = [&](int px, int py) { return !edge || !edge[vis.index(px, py)]; };
  ShadeBatch fragments;
  fragments.fragments = true;
  fragments.screenLit = msaa && msaa->slots ? msaa->lit.data() : nullptr;
  if (msaa) {
    msaa->resolved.color.resize(msaa->resolved.fragments.size());
    fragments.fragmentColor = msaa->resolved.color.data();
  }
  std::array<uint32_t, TileTarget::kPixels> planned;
  std::array<uint64_t, TileGrid::kTileSize> starts;  // single-sample: each row's run starts
  if (!msaa) {  // a multisampled tile's fragments look triangles up too: set up one by one
    cache.planned = planned.data();
    cache.plannedCount = planBuilds(vis, planned.data(), starts.data());
  }
  // The end of the run of `id` from (px, py) on: the next run start, or (multisampled, where an
  // edge pixel ends a run too) by scanning.
  auto runEnd = [&](int px, int py, uint32_t id) {
    if (!msaa) {
      const int at = px - rect.x0 + 1;  // ≤ 64: the bits from `at` on
      const uint64_t later = at < 64 ? starts[size_t(py - rect.y0)] >> at : 0;
      return later ? px + 1 + std::countr_zero(later) : rect.x1;
    }
    int end = px + 1;
    while (end < rect.x1 && vis.id[vis.index(end, py)] == id && centreShaded(end, py)) ++end;
    return end;
  };
  size_t nextFragment = 0;
  for (int py = rect.y0; py < rect.y1; ++py) {
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const uint32_t id = vis.id[vis.index(px, py)];
      if (!centreShaded(px, py)) {
        nextFragment = shadeEdgePixel(ctx, bins, vis, *msaa, nextFragment, cache, fragments, film, counts);
        ++counts.edgePixels;
        continue;
      }
      if (id == kNoTriangle) {  // the run of background pixels
        const int end = runEnd(px, py, id);
        for (int x = px; x < end; ++x) {
          const size_t j = film.index(x, py);
          film.setColor(j, backgroundPixel(ctx, film, x, py));
          if (!film.depth.empty()) film.depth[j] = view.far;
          if (!film.normal.empty()) film.normal[j] = Vec3(0.0f);
          film.setAlpha(j, 0.0f);
        }
        px = end - 1;
        continue;
      }
      if (!current || current->id != id) current = &cache.get(ctx, bins, id, rect);
      const TriangleShading& ts = *current;
      if (ts.batched) {
        // The run of pixels of this triangle on this row, interpolated and shaded in batches.
        const int end = runEnd(px, py, id);
        for (int x = px; x < end;) {
          if (batch.material != ts.material || batch.full()) flushShadeBatch(ctx, batch, film, counts);
          batch.material = ts.material;
          batch.textured = ts.textured;
          batch.objectSpace = ts.objectSpace;
          const int n = std::min(end - x, batch.room());
          batch.pushRun(ts.geo, x - rect.x0, py - rect.y0, n, film.index(x, py));
          x += n;
        }
        px = end - 1;
        continue;
      }
      const SurfaceSample sample = pixelSample(ctx, bins, id, ts, float(px - rect.x0), float(py - rect.y0), screenLit, vis.index(px, py));
      writeShadedPixel(ctx, sample, i, film, counts);
    }
  }
  flushShadeBatch(ctx, batch, film, counts);
  flushShadeBatch(ctx, fragments, film, counts);
  counts.setups = cache.builds;
  counts.setupsInLanes = cache.buildsInLanes;
  if (msaa) resolveEdgePixels(*msaa, rect, film);
  return counts;
}

TraceCounts traceSampleShadows(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& target, SampleOffset sample,
                               const std::vector<uint32_t>& lights, uint8_t* lit) {
  const TileRect& rect = target.rect;
  TraceCounts rays;
  TriangleCache cache;
  // The sample's offset from the pixel centre, in pixels (exact: a multiple of 1/256).
  const float dx = float(sample.x - int32_t(kSubpixelHalf)) / float(kSubpixelOne), dy = float(sample.y - int32_t(kSubpixelHalf)) / float(kSubpixelOne);
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = target.index(px, py);
      const uint32_t id = target.id[i];
      if (id == kNoTriangle) {
        for (size_t k = 0; k < lights.size(); ++k) lit[k * TileTarget::kPixels + i] = 1;
        continue;
      }
      // No masks: the visibility of these lights is their ray here.
      const SurfaceSample s = pixelSample(ctx, bins, id, cache.get(ctx, bins, id, rect), float(px - rect.x0) + dx, float(py - rect.y0) + dy, nullptr, 0);
      for (size_t k = 0; k < lights.size(); ++k) lit[k * TileTarget::kPixels + i] = surfaceLightVisibility(ctx, s, lights[k], rays) > 0.5f ? 1 : 0;
    }
  return rays;
}

TraceCounts writeVisibilityTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film, const uint8_t* screenLit) {
  const TileRect& rect = vis.rect;
  TraceCounts rays;
  TriangleShading ts;  // runs of one triangle share its set-up
  ts.id = kNoTriangle;
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const uint32_t id = vis.id[vis.index(px, py)];
      if (id == kNoTriangle) {
        film.clearVisibility(i, 1);
        continue;
      }
      if (ts.id != id) buildTriangle(ctx, bins, id, interpolationPlanes(ctx, bins, id, rect.x0, rect.y0), ts);
      const SurfaceSample s = pixelSample(ctx, bins, id, ts, float(px - rect.x0), float(py - rect.y0), screenLit, vis.index(px, py));
      writeVisibilityAovs(ctx, s, film, i, rays);
    }
  return rays;
}

Rgb shadedColor(const ShadeContext& ctx, const SurfaceSample& s, ShadeCounts& counts, float& z) {
  const View& view = *ctx.view;
  // Render space has the eye at the origin.
  Vec3 toViewer = view.projection == Projection::Orthographic ? -view.forward : -s.position;
  float vlen = glm::length(toViewer);
  toViewer = vlen > 0.0f ? toViewer / vlen : -view.forward;
  Rgb c = shadeSurface(ctx, s, toViewer, 0, counts.rays);
  z = glm::dot(s.position, view.forward);
  c = applyFog(ctx.scene->fog, z, c);
  if (!isFinite(c)) {
    c = Rgb(0.0f);
    ++counts.nonFinite;
  }
  return c;
}

void writeShadedPixel(const ShadeContext& ctx, const SurfaceSample& s, size_t i, Film& film, ShadeCounts& counts) {
  float z = 0.0f;
  film.setColor(i, shadedColor(ctx, s, counts, z));
  if (!film.depth.empty()) film.depth[i] = z;
  if (!film.normal.empty()) film.normal[i] = s.normal;
  film.setAlpha(i, 1.0f);
  ++counts.shaded;
}

}  // namespace glint
