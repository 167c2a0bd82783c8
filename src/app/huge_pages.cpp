#include "app/huge_pages.h"

#include <malloc.h>
#include <stdlib.h>

#include <cstring>
#include <fstream>
#include <string>

namespace glint {

namespace {
// Whether GLIBC_TUNABLES names `tunable`: then the user's value stands.
bool tunableNamed(const char* tunable) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  return tunables && std::strstr(tunables, tunable);
}
}  // namespace

void requestHugePages() {
  if (tunableNamed("glibc.malloc.hugetlb")) return;  // the user's value stands
  // "[madvise]" or "[always]": huge pages for what asks for them; "[never]": nothing to gain.
  std::string thp;
  std::getline(std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled"), thp);
  if (thp.find("[never]") != std::string::npos || thp.empty()) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string value = tunables && *tunables ? std::string(tunables) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
  setenv("GLIBC_TUNABLES", value.c_str(), 1);  // on failure (no memory) the program runs with 4 KB pages
}

void padHeapGrowth() {
  if (tunableNamed("glibc.malloc.top_pad")) return;  // the user's value stands
  constexpr int kTopPad = 128 << 20;  // 64 MiB left set-up at 12–14 ms, 128 and 256 MiB at 10.6–11 (stop 39)
  mallopt(M_TOP_PAD, kTopPad);
  if (tunableNamed("glibc.malloc.mmap_threshold")) return;
  // 32 MiB, glibc's largest: smaller blocks come from the heap (huge pages, reused) instead of a
  // mapping of their own (4 KB pages, zeroed on every first touch, unmapped when freed). Setting
  // it also fixes the trim threshold at twice that.
  constexpr int kMmapThreshold = 32 << 20;
  mallopt(M_MMAP_THRESHOLD, kMmapThreshold);
}

}  // namespace glint
