// One entry of a render plan's pass list: what runs, why, and for which light.
#pragma once
#include <string>

namespace glint {

struct PlannedPass {
  std::string name;    // e.g. "raster.visibility", "shadow.map"
  std::string reason;  // why the scene needs it (a technique appends what it measured: RenderStats::passes)
  int light = -1;      // the light a per-light pass serves (index into Scene::lights), else −1
};

}  // namespace glint
