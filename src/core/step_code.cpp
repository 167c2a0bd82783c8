#include "core/step_code.h"

#include <algorithm>

namespace glint {

bool StepCode::build(std::span<const uint32_t> step, uint32_t top) {
  bucket.clear();
  std::vector<uint32_t> sorted(step.begin(), step.end());
  std::sort(sorted.begin(), sorted.end());
  auto codeAt = [&](uint32_t bits) { return uint32_t(std::upper_bound(sorted.begin(), sorted.end(), bits) - sorted.begin()); };
  // The steps a looked-up value can reach, ascending; a repeated one is a jump of two.
  const std::vector<uint32_t> changes(sorted.begin(), std::upper_bound(sorted.begin(), sorted.end(), top));
  if (std::adjacent_find(changes.begin(), changes.end()) != changes.end()) return false;
  shift = 23;  // the offset 2^shift fits the word's 24 bits above the code
  for (size_t i = 1; i < changes.size(); ++i)
    while (shift > 0 && (changes[i - 1] >> shift) == (changes[i] >> shift)) --shift;
  const size_t buckets = size_t(top >> shift) + 1;
  if (buckets > (size_t(1) << 16)) return false;
  bucket.resize(buckets);
  for (size_t k = 0; k < buckets; ++k) bucket[k] = codeAt(uint32_t(k) << shift) | (1u << shift) << 8;
  for (uint32_t at : changes) {
    const uint32_t start = at >> shift << shift;
    if (at != start) bucket[at >> shift] = codeAt(start) | (at - start) << 8;  // at the start: its code has it
  }
  return true;
}

}  // namespace glint
