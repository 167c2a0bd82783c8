// FNV-1a, 64 bits (and PCG's integer hash, below): content hashes for cache keys (light-map bakes, shared BVHs). Not a security
// boundary: whoever reads a cached result also checks what it can (sizes, the key it records).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace glint {

struct Hasher {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) { bytes(&v, sizeof v); }
  template <class T, class Allocator>
  void vec(const std::vector<T, Allocator>& v) { value(v.size()); bytes(v.data(), v.size() * sizeof(T)); }
};

// PCG's output permutation as a 32-bit integer hash (Jarzynski and Olano, "Hash Functions for GPU
// Rendering", 2020): decorrelated jitter from a point's coordinates, the same on every thread.
inline uint32_t pcgHash(uint32_t v) {
  const uint32_t state = v * 747796405u + 2891336453u;
  const uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

}  // namespace glint
