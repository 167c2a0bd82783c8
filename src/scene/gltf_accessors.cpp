#include "scene/gltf_accessors.h"

#include <fmt/format.h>

#include <cstring>

#include "core/checked_math.h"

namespace glint {

void GltfAccessors::fail(const std::string& msg) const { throw InputError(where_, path_ + ": " + msg); }

const tinygltf::Accessor& GltfAccessors::accessor(int index, const char* what) const {
  if (index < 0 || index >= static_cast<int>(model_.accessors.size())) fail(fmt::format("{} accessor {} does not exist", what, index));
  const auto& acc = model_.accessors[size_t(index)];
  if (acc.sparse.isSparse) fail(fmt::format("{} accessor {} is sparse, which Glint does not read", what, index));
  return acc;
}

uint64_t GltfAccessors::count(int index) const {
  return index >= 0 && index < static_cast<int>(model_.accessors.size()) ? uint64_t(model_.accessors[size_t(index)].count) : 0;
}

int GltfAccessors::components(int index) const {
  return index >= 0 && index < static_cast<int>(model_.accessors.size()) ? tinygltf::GetNumComponentsInType(uint32_t(model_.accessors[size_t(index)].type)) : 0;
}

// Where the elements lie, after checking that the last byte of the last element is inside the
// view and the view inside its buffer; every sum and product is checked (core/checked_math).
GltfAccessors::View GltfAccessors::view(const tinygltf::Accessor& acc, int comps, const char* what, int index) const {
  const int compSize = tinygltf::GetComponentSizeInBytes(uint32_t(acc.componentType));
  if (compSize <= 0) fail(fmt::format("{} accessor {} has an invalid component type {}", what, index, acc.componentType));
  if (acc.bufferView < 0) return {};
  if (acc.bufferView >= static_cast<int>(model_.bufferViews.size()))
    fail(fmt::format("{} accessor {} names bufferView {} which does not exist", what, index, acc.bufferView));
  const auto& bv = model_.bufferViews[size_t(acc.bufferView)];
  if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model_.buffers.size()))
    fail(fmt::format("bufferView {} names buffer {} which does not exist", acc.bufferView, bv.buffer));
  const auto& buf = model_.buffers[size_t(bv.buffer)];
  const uint64_t elem = uint64_t(compSize) * uint64_t(comps);
  const uint64_t stride = bv.byteStride ? uint64_t(bv.byteStride) : elem;
  if (stride < elem) fail(fmt::format("bufferView {} has byteStride {} smaller than an element ({} bytes)", acc.bufferView, bv.byteStride, elem));
  const std::optional<uint64_t> viewEnd = checkedAdd(bv.byteOffset, bv.byteLength);
  if (!viewEnd || *viewEnd > buf.data.size())
    fail(fmt::format("bufferView {} (byteOffset {}, byteLength {}) runs past the end of buffer {} ({} bytes{})", acc.bufferView, bv.byteOffset,
                     bv.byteLength, bv.buffer, buf.data.size(), buf.data.empty() ? "; is the .bin file missing?" : ""));
  const std::optional<uint64_t> first = checkedAdd(bv.byteOffset, acc.byteOffset);
  std::optional<uint64_t> end = first;
  if (acc.count > 0 && end) {
    const std::optional<uint64_t> span = checkedMul(uint64_t(acc.count) - 1, stride);
    end = span ? checkedAdd(*end, *span) : std::nullopt;
    end = end ? checkedAdd(*end, elem) : std::nullopt;
  }
  if (!end || *end > *viewEnd)
    fail(fmt::format("{} accessor {} ({} elements of {} bytes, stride {}, byteOffset {}) reads past the end of bufferView {} ({} bytes)", what,
                     index, acc.count, elem, stride, acc.byteOffset, acc.bufferView, bv.byteLength));
  return {buf.data.data() + *first, stride};
}

float GltfAccessors::component(const unsigned char* e, int c, int type, bool normalized, const char* what, int index) const {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, e + 4 * c, 4); return v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { float v = e[c]; return normalized ? v / 255.0f : v; }
    case TINYGLTF_COMPONENT_TYPE_BYTE: { float v = static_cast<int8_t>(e[c]); return normalized ? std::max(v / 127.0f, -1.0f) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t u; std::memcpy(&u, e + 2 * c, 2); return normalized ? u / 65535.0f : u; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t s; std::memcpy(&s, e + 2 * c, 2); return normalized ? std::max(s / 32767.0f, -1.0f) : s; }
    default: fail(fmt::format("{} accessor {} has component type {}, which is not allowed for vertex attributes", what, index, type));
  }
}

std::vector<float> GltfAccessors::floats(int index, int comps, const char* what) const {
  const auto& acc = accessor(index, what);
  const int nc = tinygltf::GetNumComponentsInType(uint32_t(acc.type));
  if (nc != comps) fail(fmt::format("{} accessor {} has {} components, expected {}", what, index, nc, comps));
  const View v = view(acc, comps, what, index);  // checked before anything is allocated
  const uint64_t values = saturatingMul(uint64_t(acc.count), uint64_t(comps));
  context_.charge(saturatingMul(values, sizeof(float)), fmt::format("{}: {} accessor {} ({} elements)", path_, what, index, acc.count), where_);
  std::vector<float> out(size_t(values), 0.0f);
  if (!v.base) return out;  // all zeros, per the spec
  for (size_t i = 0; i < acc.count; ++i) {
    const unsigned char* e = v.base + i * v.stride;
    for (int c = 0; c < comps; ++c) out[i * size_t(comps) + size_t(c)] = component(e, c, acc.componentType, acc.normalized, what, index);
  }
  return out;
}

FrameVector<uint32_t> GltfAccessors::indices(int index) const {
  const auto& acc = accessor(index, "index");
  if (acc.type != TINYGLTF_TYPE_SCALAR) fail(fmt::format("index accessor {} is not SCALAR", index));
  if (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    fail(fmt::format("index accessor {} has component type {}, expected an unsigned integer", index, acc.componentType));
  const View v = view(acc, 1, "index", index);
  context_.charge(saturatingMul(uint64_t(acc.count), sizeof(uint32_t)), fmt::format("{}: index accessor {} ({} indices)", path_, index, acc.count), where_);
  FrameVector<uint32_t> out;
  if (!v.base) {  // no buffer view: zeros (glTF)
    out.assign(acc.count, 0u);
    return out;
  }
  out.resize(acc.count);  // every index written below
  for (size_t i = 0; i < acc.count; ++i) {
    const unsigned char* e = v.base + i * v.stride;
    switch (acc.componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[i] = *e; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t u; std::memcpy(&u, e, 2); out[i] = u; break; }
      default: { uint32_t u; std::memcpy(&u, e, 4); out[i] = u; break; }
    }
  }
  return out;
}

}  // namespace glint
