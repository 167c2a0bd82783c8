#include "compare/diff_gate.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>

#include "core/diagnostics.h"

namespace glint {

namespace {
bool higherIsBetter(const std::string& metric) { return metric == "ssim" || metric == "psnr"; }
}  // namespace

const std::vector<std::string>& metricNames() {
  static const std::vector<std::string> names = {"flip", "flip_p99", "rmse", "relmse", "max", "mean", "p99", "percent", "nonfinite", "ssim", "psnr"};
  return names;
}

MetricLimit parseMetricLimit(const std::string& arg, const std::string& option) {
  const size_t eq = arg.find('=');
  std::string choices;
  for (const std::string& n : metricNames()) choices += (choices.empty() ? "" : ", ") + n;
  if (eq == std::string::npos) throw InputError(fmt::format("{} {}: expected METRIC=THRESHOLD (metrics: {})", option, arg, choices));
  MetricLimit l{arg.substr(0, eq), 0.0, arg};
  bool known = false;
  for (const std::string& n : metricNames()) known |= n == l.metric;
  if (!known) throw InputError(fmt::format("{} {}: unknown metric \"{}\" (metrics: {})", option, arg, l.metric, choices));
  const std::string number = arg.substr(eq + 1);
  char* end = nullptr;
  l.threshold = std::strtod(number.c_str(), &end);
  if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(l.threshold))
    throw InputError(fmt::format("{} {}: the threshold \"{}\" is not a finite number", option, arg, number));
  return l;
}

double metricValue(const ImageErrors& e, const std::string& m) {
  if (m == "flip") return e.flip;
  if (m == "flip_p99") return e.flipP99;
  if (m == "rmse") return e.rmse;
  if (m == "relmse") return e.relMse;
  if (m == "max") return e.maxAbs;
  if (m == "mean") return e.meanAbs;
  if (m == "p99") return e.absP99;
  if (m == "percent") return e.percentAbove;
  if (m == "nonfinite") return double(e.nonFiniteTest + e.nonFiniteReference);
  if (m == "ssim") return e.ssim;
  if (m == "psnr") return e.psnr;
  return std::nan("");
}

bool exceeds(const ImageErrors& e, const MetricLimit& l) {
  const double v = metricValue(e, l.metric);
  if (std::isnan(v)) return true;
  return higherIsBetter(l.metric) ? v < l.threshold : v > l.threshold;
}

std::string describeExceeded(const ImageErrors& e, const MetricLimit& l) {
  return fmt::format("{} {:.6g} {} {:g}", l.metric, metricValue(e, l.metric), higherIsBetter(l.metric) ? "<" : ">", l.threshold);
}

}  // namespace glint
