// Fresh memory costs most of a fresh render on the VMs Glint runs on: a 4 KB page's first touch
// faults (0.37 GB/s for memset on new memory, against 11.6 GB/s with transparent huge pages and
// 30 GB/s once touched), and a 1 M-triangle mesh, its repair and the bins are tens of MB of such
// pages. glibc's malloc asks for huge pages (MADV_HUGEPAGE on what it maps) only when the tunable
// glibc.malloc.hugetlb=1 is set before the process starts, so the `glint` launcher sets it for the
// program it starts (app/launcher.cpp; docs/PERFORMANCE.md, "The render a user runs").
#pragma once

namespace glint {

// Adds glibc.malloc.hugetlb=1 to this process's GLIBC_TUNABLES, for a program it executes next,
// unless the variable already names that tunable (then the user's value stands) or the kernel has
// no transparent huge pages to give.
void requestHugePages();

// Lets the heap grow 128 MiB beyond each request that extends it and keep that much when memory
// is freed (glibc's M_TOP_PAD), unless the user's GLIBC_TUNABLES names glibc.malloc.top_pad.
// Without it, what loading frees (the mesh's scratch, the parse) is trimmed or unmapped and the
// frame's set-up (a hundred half-MB chunk arrays at 1 M triangles) faults in new pages that the
// kernel zeroes: a fresh 1080p 1 M-triangle render took 4100 page faults against 1550 with the
// padding, its set-up 31 ms against 10 (a warm frame's: 8), its release 5 ms against 0.2
// (docs/PERFORMANCE.md, stop 39). The padding is address space; only pages written are memory
// (peak resident +18 % on a 4K 1 M render: freed memory stays).
// Also raises glibc's M_MMAP_THRESHOLD to 32 MiB (unless GLIBC_TUNABLES names
// glibc.malloc.mmap_threshold): glibc maps each block above 128 KiB on its own, so the set-up's
// 1.25 MiB chunk arrays, the sphere's vertex arrays and the EXR writer's chunk buffers were
// mappings of 4 KB pages, each page a fault (~13 µs on these VMs): 570 of a fresh 1080p render's
// 1100 faults. From the heap they share its huge pages, and freeing them keeps them for the next.
void padHeapGrowth();

}  // namespace glint
