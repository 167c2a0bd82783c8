// The maps that environment-mapped reflections read, built before the main passes: the scene's
// environment converted to another layout, or a probe — six 90° views of the scene rendered by
// the rasterizer itself from a point (the reflecting objects hidden), resampled into the layout.
#pragma once
#include <functional>
#include <memory>
#include <vector>

#include "film/film.h"
#include "plan/render_plan.h"
#include "texture/environment.h"

namespace glint {

struct ReflectionMaps {
  std::vector<std::unique_ptr<EnvironmentMap>> maps;  // owned
  std::vector<const EnvironmentMap*> perMaterial;     // null: the environment itself
  int probesRendered = 0;
};

// How a probe's views are rendered: the frame's nested render (Frame::render).
using SceneRenderer = std::function<Film(const Scene&)>;

ReflectionMaps buildReflectionMaps(const Scene& scene, const RenderPlan& plan, const SceneRenderer& render);

// Six 90° views from `position` rendered as `scene` with the given instances hidden, as a
// radiance-by-direction map of `layout` at `size`. Exposed for tests.
EnvironmentMap renderProbe(const Scene& scene, const DVec3& position, const std::vector<char>& hidden, EnvLayout layout, int size,
                           const SceneRenderer& render);

}  // namespace glint
