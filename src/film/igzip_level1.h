// Intel ISA-L's igzip at level 1, the fastest deflate on this project's machines (the EXR's
// default zip level and the preview PNG: docs/PERFORMANCE.md). One per thread, reused from
// chunk to chunk: it owns igzip's stream state (its 32 KB window and more, too large for a
// worker's stack) and the level's hash tables, allocated once instead of per call.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

struct isal_zstream;

namespace glint {

class IgzipLevel1 {
 public:
  IgzipLevel1();
  ~IgzipLevel1();
  IgzipLevel1(IgzipLevel1&&) noexcept;
  IgzipLevel1& operator=(IgzipLevel1&&) noexcept;

  // `in` as one whole zlib stream (header and Adler-32) into out: its size, or 0 if it does not
  // fit in `capacity` bytes or n does not fit igzip's 32-bit counts.
  size_t zlibStream(const uint8_t* in, size_t n, uint8_t* out, size_t capacity);

  // `in` as a raw deflate stream into out, sync-flushed (ending byte-aligned, ready for another
  // stream's bytes to follow) unless `last`, which ends it with a final block. Its size, or 0 if
  // it did not fit in `capacity` bytes or n does not fit igzip's 32-bit counts.
  size_t rawStream(const uint8_t* in, size_t n, bool last, uint8_t* out, size_t capacity);

 private:
  void start(bool stateless);
  std::unique_ptr<isal_zstream> stream_;
  std::vector<uint8_t> levelBuffer_;
};

}  // namespace glint
