#include "core/memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <fmt/format.h>

#include "core/checked_math.h"

namespace glint {
namespace {
rusage selfUsage() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u;
}
}  // namespace
uint64_t peakResidentBytes() { return static_cast<uint64_t>(selfUsage().ru_maxrss) * 1024u; }  // Linux reports kilobytes
uint64_t pageFaults() {
  const rusage u = selfUsage();
  return static_cast<uint64_t>(u.ru_minflt) + static_cast<uint64_t>(u.ru_majflt);
}
uint64_t physicalMemoryBytes() {
  long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return (pages > 0 && size > 0) ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(size) : 0;
}
uint64_t defaultMemoryLimit() {
  const uint64_t physical = physicalMemoryBytes();
  return physical ? physical / 10 * 9 : UINT64_MAX;  // unknown machine size: no limit of our own
}
std::string formatBytes(uint64_t b) {
  if (b >= (1ull << 30)) return fmt::format("{:.2f} GiB", double(b) / 1073741824.0);
  if (b >= (1ull << 20)) return fmt::format("{:.1f} MiB", double(b) / 1048576.0);
  if (b >= (1ull << 10)) return fmt::format("{:.1f} KiB", double(b) / 1024.0);
  return fmt::format("{} bytes", b);
}

void MemoryBudget::checkTransient(uint64_t bytes, const std::string& what, const SourceLocation& where) const {
  if (saturatingAdd(used_, bytes) <= limit_) return;
  throw InputError(where, fmt::format("{} needs {}; with the {} already loaded that is more than the {} allowed (--max-memory)", what,
                                      formatBytes(bytes), formatBytes(used_), formatBytes(limit_)));
}

void MemoryBudget::charge(uint64_t bytes, const std::string& what, const SourceLocation& where) {
  checkTransient(bytes, what, where);
  used_ += bytes;
}
}  // namespace glint
