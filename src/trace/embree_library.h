// Embree's functions, loaded the first time a render builds a BVH. Most renders trace no ray (the
// plan says which do: plan/render_plan.h), and linking libembree3 made every process load it at
// start: 1.5–2 ms and 110 page faults of the ~12 ms a `glint` process spent before main() on the
// project's VMs (docs/PERFORMANCE.md, stop 44). Embree's API is C, so the functions are looked up
// by name in Debian's library (the soname of the major version compiled against) and called
// through this table; the headers, types and inline helpers are Embree's own.
#pragma once
#include <embree3/rtcore.h>

namespace glint {

// Every Embree function Glint calls (X-macro: one list for the table and its loader).
#define GLINT_EMBREE_FUNCTIONS(X)                                                                                   \
  X(rtcNewDevice) X(rtcGetDeviceError) X(rtcSetDeviceErrorFunction) X(rtcReleaseDevice) X(rtcNewScene)            \
  X(rtcSetSceneFlags) X(rtcCommitScene) X(rtcReleaseScene) X(rtcNewGeometry) X(rtcSetNewGeometryBuffer)            \
  X(rtcSetGeometryUserData) X(rtcSetGeometryIntersectFilterFunction) X(rtcSetGeometryOccludedFilterFunction)       \
  X(rtcSetGeometryInstancedScene) X(rtcSetGeometryTransform) X(rtcCommitGeometry) X(rtcAttachGeometryByID)         \
  X(rtcReleaseGeometry) X(rtcOccluded1) X(rtcOccluded8) X(rtcIntersect1)

struct EmbreeLibrary {
#define GLINT_EMBREE_MEMBER(name) decltype(&::name) name = nullptr;
  GLINT_EMBREE_FUNCTIONS(GLINT_EMBREE_MEMBER)
#undef GLINT_EMBREE_MEMBER
};

// The table, loaded on the first call (once per process, from any thread); throws RenderError
// naming the library and the loader's reason if it or one of its functions cannot be found.
const EmbreeLibrary& embreeLibrary();

// Whether Embree has been loaded in this process (--stats; tests: a raster render must not load it).
bool embreeLoaded();

}  // namespace glint
