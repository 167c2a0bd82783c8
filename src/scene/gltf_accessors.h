// glTF accessors → arrays of floats or indices, with every offset, stride, count and length
// checked before anything is read or allocated: byteOffset + byteLength, the accessor's own offset
// and (count − 1) × stride + element are summed in checked 64-bit arithmetic (a sum that wraps
// once let a bufferView offset of 2⁶⁴ − k read the heap before the buffer), every read must end
// inside its buffer view and the view inside its buffer, and the output is charged to the memory
// budget (an accessor without a bufferView is count zeros: a 500-byte file may not ask for 4 GB).
#pragma once
#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/large_buffer.h"
#include "core/load_context.h"

namespace glint {

class GltfAccessors {
 public:
  GltfAccessors(const tinygltf::Model& model, const std::string& path, const SourceLocation& where, const LoadContext& context)
      : model_(model), path_(path), where_(where), context_(context) {}

  // Accessor `index` as `comps` floats per element (normalized integers scaled to [0, 1] or
  // [−1, 1] as the glTF spec says). `what` names the attribute in messages.
  std::vector<float> floats(int index, int comps, const char* what) const;
  // A SCALAR accessor of unsigned integers (triangle indices).
  FrameVector<uint32_t> indices(int index) const;
  // Elements in accessor `index` (0 when it does not exist; the readers say why).
  uint64_t count(int index) const;
  // Components per element (3 for VEC3, …; 0 when the accessor does not exist).
  int components(int index) const;

  [[noreturn]] void fail(const std::string& msg) const;

 private:
  struct View {
    const unsigned char* base = nullptr;  // first element; null for an accessor without a bufferView
    uint64_t stride = 0;
  };
  const tinygltf::Accessor& accessor(int index, const char* what) const;
  View view(const tinygltf::Accessor& acc, int comps, const char* what, int index) const;
  float component(const unsigned char* e, int c, int type, bool normalized, const char* what, int index) const;

  const tinygltf::Model& model_;
  const std::string& path_;
  const SourceLocation& where_;
  const LoadContext& context_;
};

}  // namespace glint
