#include "compare/timing.h"

#include <algorithm>
#include <fstream>
#include <numeric>
#include <random>
#include <thread>

namespace glint {

namespace {

// The p-quantile (p ∈ [0, 1]) of sorted, non-empty `v`, interpolated linearly.
double quantile(const std::vector<double>& v, double p) {
  const double pos = p * double(v.size() - 1);
  const size_t lo = size_t(pos), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - double(lo));
}

}  // namespace

TimingSummary summarizeTimes(std::vector<double> samples, uint64_t seed) {
  TimingSummary t;
  t.samples = samples;
  if (samples.empty()) return t;
  std::sort(samples.begin(), samples.end());
  t.min = samples.front();
  t.median = quantile(samples, 0.5);
  t.q1 = quantile(samples, 0.25);
  t.q3 = quantile(samples, 0.75);
  constexpr int kResamples = 2000;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, samples.size() - 1);
  std::vector<double> medians(kResamples), draw(samples.size());
  for (double& m : medians) {
    for (double& d : draw) d = samples[pick(rng)];
    std::sort(draw.begin(), draw.end());
    m = quantile(draw, 0.5);
  }
  std::sort(medians.begin(), medians.end());
  t.ciLow = quantile(medians, 0.025);
  t.ciHigh = quantile(medians, 0.975);
  return t;
}

std::vector<size_t> roundOrder(size_t n, int round, uint64_t seed) {
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t(0));
  std::mt19937_64 rng(seed ^ (0x9e3779b97f4a7c15ull * uint64_t(round + 1)));
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

MachineInfo machineInfo() {
  MachineInfo m;
  m.hardwareThreads = std::thread::hardware_concurrency();
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      m.cpu = colon == std::string::npos ? line : line.substr(std::min(colon + 2, line.size()));
      break;
    }
  return m;
}

nlohmann::ordered_json timingJson(const TimingSummary& t) {
  return {{"min", t.min}, {"median", t.median}, {"q1", t.q1}, {"q3", t.q3}, {"median_ci95", {t.ciLow, t.ciHigh}}, {"each", t.samples}};
}

}  // namespace glint
