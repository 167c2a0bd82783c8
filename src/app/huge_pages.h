// Fresh memory costs most of a fresh render on the VMs Glint runs on: a 4 KB page's first touch
// faults (0.37 GB/s for memset on new memory, against 11.6 GB/s with transparent huge pages and
// 30 GB/s once touched), and a 1 M-triangle mesh, its repair and the bins are tens of MB of such
// pages. glibc's malloc asks for huge pages (MADV_HUGEPAGE on what it maps) only when the tunable
// glibc.malloc.hugetlb=1 is set before the process starts, so `glint` sets it and executes itself
// again, once, before doing anything else (docs/PERFORMANCE.md, "The render a user runs").
#pragma once

namespace glint {

// Re-executes /proc/self/exe with GLIBC_TUNABLES extended by glibc.malloc.hugetlb=1, unless the
// variable already names that tunable (then the user's value stands) or the kernel has no
// transparent huge pages to give; returns (doing nothing) where the exec is impossible.
void reexecWithHugePages(char** argv);

}  // namespace glint
