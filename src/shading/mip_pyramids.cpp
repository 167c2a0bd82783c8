#include "shading/mip_pyramids.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <vector>

#include "texture/sampler.h"

namespace glint {

int buildMipPyramids(const Scene& scene) {
  std::vector<const TextureImage*> images;
  auto want = [&](const TextureBinding& b) {
    if (!b.bound() || !readsMipLevels(b.sampler.filter)) return;
    const Texture& t = scene.textures[size_t(b.texture)];
    if (t.image && !t.image->mipsBuilt()) images.push_back(t.image.get());
  };
  // The alpha map is read at its finest level only (alpha mask), so it needs no pyramid.
  for (const Material& m : scene.materials) m.forEachShadingBinding(want);
  std::sort(images.begin(), images.end());
  images.erase(std::unique(images.begin(), images.end()), images.end());
  std::atomic<int> built{0};
  tbb::parallel_for(size_t(0), images.size(), [&](size_t i) {
    if (images[i]->mipsBuilt()) return;  // another render sharing the image built it meanwhile
    (void)images[i]->level(1);           // builds the whole pyramid once (TextureImage)
    ++built;
  });
  return built.load();
}

}  // namespace glint
