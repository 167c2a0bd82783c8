// Timing that survives a noisy machine (docs/COMPARE.md): the sweep's renders are interleaved
// round-robin in an order shuffled per round from a fixed seed, and each variant's repeat times
// are summarized by robust statistics with a bootstrap interval of the median.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace glint {

struct TimingSummary {
  std::vector<double> samples;  // seconds, in the order they were measured
  double min = 0, median = 0, q1 = 0, q3 = 0;
  double ciLow = 0, ciHigh = 0;  // bootstrap 95 % interval of the median
};

// Quartiles by linear interpolation between order statistics; the median of an even count is the
// mean of the middle two. The interval: 2000 resamples with replacement, from a generator seeded
// by `seed` (deterministic: the same times give the same interval), their medians' 2.5th and
// 97.5th percentiles. One sample: every statistic is that sample.
TimingSummary summarizeTimes(std::vector<double> samples, uint64_t seed);

// The summary as results.json and report.html both hold it: min, median, q1, q3, median_ci95
// [low, high] and each repeat ("each", in measured order).
nlohmann::ordered_json timingJson(const TimingSummary& t);

// The order of round `round` over `n` renders: a permutation shuffled by a generator seeded from
// (seed, round).
std::vector<size_t> roundOrder(size_t n, int round, uint64_t seed);

// The machine the times were measured on: CPU model (from /proc/cpuinfo), hardware threads.
struct MachineInfo {
  std::string cpu;
  unsigned hardwareThreads = 0;
};
MachineInfo machineInfo();

}  // namespace glint
