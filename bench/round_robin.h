// The benches' interleaving: every scene rendered once and discarded (warm-up), then `rounds`
// rounds each rendering every scene once, so that the machine's drift spreads over all of them.
#pragma once
#include <algorithm>
#include <vector>

#include "render/renderer.h"

namespace glint::bench {

// stats[scene][round].
inline std::vector<std::vector<RenderStats>> roundRobin(const std::vector<Scene>& scenes, int rounds) {
  for (const Scene& s : scenes) (void)renderScene(s);  // warm-up, discarded
  std::vector<std::vector<RenderStats>> stats(scenes.size());
  for (int r = 0; r < rounds; ++r)
    for (size_t v = 0; v < scenes.size(); ++v) stats[v].push_back(renderScene(scenes[v]).stats);
  return stats;
}

inline double totalSeconds(const RenderStats& s) {
  double total = 0.0;
  for (const auto& [name, sec] : s.phaseSeconds) total += sec;
  return total;
}

inline double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x.empty() ? 0.0 : x[x.size() / 2];
}

}  // namespace glint::bench
