#include "raster/multisample.h"

#include <algorithm>

namespace glint {

MultisampleTile::MultisampleTile(const SamplePattern& p, int screenSlots) : pattern(p), slots(screenSlots) {
  for (int s = 0; s < p.count; ++s) samples.push_back(std::make_unique<TileTarget>());
  lit.resize(size_t(p.count) * size_t(screenSlots) * TileTarget::kPixels);
  resolved.lit.resize(size_t(screenSlots) * TileTarget::kPixels);
}

namespace {
// Two samples of pixel `i` belong to one fragment when they see the same triangle and, on a
// surface, every screen-space shadow slot gives them the same answer.
bool sameFragment(const MultisampleTile& t, int slots, size_t i, int a, int b) {
  const uint32_t id = t.samples[size_t(a)]->id[i];
  if (id != t.samples[size_t(b)]->id[i]) return false;
  if (id == kNoTriangle) return true;
  const size_t stride = size_t(slots) * TileTarget::kPixels;
  for (int slot = 0; slot < slots; ++slot) {
    const size_t at = size_t(slot) * TileTarget::kPixels + i;
    if (t.lit[size_t(a) * stride + at] != t.lit[size_t(b) * stride + at]) return false;
  }
  return true;
}

void copyLit(const MultisampleTile& t, int slots, size_t i, int sample, ResolvedSamples& out) {
  const size_t stride = size_t(slots) * TileTarget::kPixels;
  for (int slot = 0; slot < slots; ++slot) {
    const size_t at = size_t(slot) * TileTarget::kPixels + i;
    out.lit[at] = t.lit[size_t(sample) * stride + at];
  }
}

// Splits edge pixel `i`'s samples into fragments; returns the one with the most samples.
PixelFragment splitPixel(const MultisampleTile& t, int slots, size_t i, std::vector<PixelFragment>& out) {
  const size_t first = out.size();
  const int n = t.pattern.count;
  std::array<float, SamplePattern::kMaxSamples> sumX{}, sumY{};
  for (int s = 0; s < n; ++s) {
    size_t g = first;
    while (g < out.size() && !sameFragment(t, slots, i, out[g].firstSample, s)) ++g;
    if (g == out.size()) {
      PixelFragment f;
      f.pixel = static_cast<uint16_t>(i);
      f.firstSample = static_cast<uint8_t>(s);
      f.id = t.samples[size_t(s)]->id[i];
      out.push_back(f);
    }
    ++out[g].samples;
    // Offsets from the centre on the 1/16-pixel grid: the sums are exact in float, the mean rounds once.
    sumX[g - first] += float(t.pattern.at[size_t(s)].x - int32_t(kSubpixelHalf)) / float(kSubpixelOne);
    sumY[g - first] += float(t.pattern.at[size_t(s)].y - int32_t(kSubpixelHalf)) / float(kSubpixelOne);
  }
  // The pixel's surface for the single-sample view: the fragment of a triangle with the most
  // samples (ties: the lower first sample), the background only where no triangle is seen, as a
  // supersampled silhouette's AOVs stay on the surface.
  PixelFragment dominant = out[first];
  for (size_t g = first; g < out.size(); ++g) {
    out[g].dx = sumX[g - first] / float(out[g].samples);
    out[g].dy = sumY[g - first] / float(out[g].samples);
    const bool surface = out[g].id != kNoTriangle;
    if (surface && (dominant.id == kNoTriangle || out[g].samples > dominant.samples)) dominant = out[g];
  }
  return dominant;
}
}  // namespace

void resolveSamples(MultisampleTile& t, TileTarget& vis) {
  constexpr size_t kPixels = TileTarget::kPixels;
  const int slots = t.slots;
  ResolvedSamples& out = t.resolved;
  out.fragments.clear();
  const TileTarget& s0 = *t.samples[0];
  vis.rect = s0.rect;
  const int n = t.pattern.count;
  // Which pixels' samples differ, sample-major so that the loops vectorise (most pixels agree):
  // another triangle, or on a surface another screen-space shadow answer.
  uint8_t* edge = out.edge.data();
  std::fill_n(edge, kPixels, uint8_t(0));
  for (int s = 1; s < n; ++s) {
    const uint32_t* ids = t.samples[size_t(s)]->id;
    for (size_t i = 0; i < kPixels; ++i) edge[i] |= uint8_t(ids[i] != s0.id[i]);
    for (int slot = 0; slot < slots; ++slot) {
      const uint8_t* a = t.lit.data() + size_t(slot) * kPixels;
      const uint8_t* b = t.litOf(s) + size_t(slot) * kPixels;
      for (size_t i = 0; i < kPixels; ++i) edge[i] |= uint8_t((a[i] != b[i]) & (s0.id[i] != kNoTriangle));
    }
  }
  // The single-sample view: sample 0's, then the edge pixels' named surfaces.
  std::copy_n(s0.id, kPixels, vis.id);
  std::copy_n(s0.depth, kPixels, vis.depth);
  std::copy_n(t.lit.data(), size_t(slots) * kPixels, out.lit.data());
  for (size_t i = 0; i < kPixels; ++i) {
    if (!edge[i]) continue;
    const PixelFragment d = splitPixel(t, slots, i, out.fragments);
    vis.id[i] = d.id;
    vis.depth[i] = t.samples[d.firstSample]->depth[i];
    copyLit(t, slots, i, d.firstSample, out);
  }
}

}  // namespace glint
