// Process memory figures for --stats, and the memory budget that refuses inputs which cannot fit.
#pragma once
#include <cstdint>
#include <string>

#include "core/diagnostics.h"

namespace glint {
// Peak resident set size of this process so far, in bytes (getrusage).
uint64_t peakResidentBytes();
// Page faults this process has taken so far, minor and major (getrusage): each is a page the
// kernel mapped, and zeroed if new, on first touch — a fresh render's cost that a warm frame's
// reused memory does not pay.
uint64_t pageFaults();
// Physical memory of the machine, in bytes.
uint64_t physicalMemoryBytes();
// The limit when --max-memory is not given: 90 % of the machine's memory.
uint64_t defaultMemoryLimit();
// "1.5 GiB", "12.0 MiB", "300 bytes".
std::string formatBytes(uint64_t bytes);

// What loading may allocate (--max-memory): every decoded image, mesh and buffer is charged
// before it is allocated, from the sizes its header or accessor declares, so a small file that
// declares a huge size (a decompression bomb, an accessor count of 10⁸) is refused with exit 2
// before any of it is allocated. Not thread-safe: a scene is loaded on one thread.
class MemoryBudget {
 public:
  explicit MemoryBudget(uint64_t limitBytes = defaultMemoryLimit()) : limit_(limitBytes) {}
  // Adds `bytes` for `what` (e.g. "texture \"wood.png\" decoded (4096×4096, 4 channels, with mips)");
  // throws InputError at `where` when the total would exceed the limit.
  void charge(uint64_t bytes, const std::string& what, const SourceLocation& where);
  // The same test for memory held only for a while (an encoded file while it is decoded).
  void checkTransient(uint64_t bytes, const std::string& what, const SourceLocation& where) const;
  // Gives back what was charged for memory that is freed (a glTF's buffers once its meshes are built).
  void release(uint64_t bytes) { used_ = bytes > used_ ? 0 : used_ - bytes; }
  uint64_t used() const { return used_; }
  uint64_t limit() const { return limit_; }
  uint64_t remaining() const { return used_ >= limit_ ? 0 : limit_ - used_; }

 private:
  uint64_t limit_;
  uint64_t used_ = 0;
};
}  // namespace glint
