// Process memory figures for --stats and for refusing scenes that cannot fit.
#pragma once
#include <cstdint>

namespace glint {
// Peak resident set size of this process so far, in bytes (getrusage).
uint64_t peakResidentBytes();
// Physical memory of the machine, in bytes.
uint64_t physicalMemoryBytes();
}  // namespace glint
