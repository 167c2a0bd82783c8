// Encoded bytes in memory as an OpenImageIO I/O proxy, for the module's readers: OpenImageIO's own
// IOMemReader with its one read replaced by a bounded one.
//
// Why: OpenImageIO 2.4's IOMemReader::pread tests `size + offset > buffer size` in unsigned
// arithmetic, so a negative offset, or a size near 2^64, wraps the sum and passes, and memcpy
// reads outside the buffer. Its readers pass on positions and counts that come from a hostile
// file: in tests/data/fuzz/image-exr-oiio-reads-before-its-buffer.exr OpenEXR read through its
// stream adapter at position -1, the byte before the buffer (under ASan; CI's fuzzing found a
// read off the end in the same function). Subclassing keeps proxytype() "memreader" and
// buffer(), which some readers use to read the bytes in place.
#pragma once
#include <OpenImageIO/filesystem.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace glint {

class BoundedMemReader final : public OIIO::Filesystem::IOMemReader {
 public:
  using IOMemReader::IOMemReader;
  // Up to `size` bytes from `offset`, never outside the buffer: 0 for an offset before its start or
  // at or past its end (the reader sees a short read, its "early end of file"), and at most the
  // bytes left. IOMemReader::read reads through this (a virtual call).
  size_t pread(void* buf, size_t size, int64_t offset) override {
    const size_t total = size_t(m_buf.size());  // a span's size is signed, never negative
    if (offset < 0 || uint64_t(offset) >= total || size == 0) return 0;
    const size_t n = std::min(size, total - size_t(offset));
    std::memcpy(buf, m_buf.data() + offset, n);
    return n;
  }
};

}  // namespace glint
