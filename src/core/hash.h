// FNV-1a, 64 bits: content hashes for cache keys (light-map bakes, shared BVHs). Not a security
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
  template <class T>
  void vec(const std::vector<T>& v) { value(v.size()); bytes(v.data(), v.size() * sizeof(T)); }
};

}  // namespace glint
