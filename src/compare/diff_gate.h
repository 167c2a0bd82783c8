// `glint diff` as a gate (like idiff's -fail/-warn): limits on named metrics, each either an upper
// bound (errors: flip, rmse, …) or a lower bound (similarities: ssim, psnr), checked against an
// image pair's ImageErrors.
#pragma once
#include <string>
#include <vector>

#include "compare/image_metrics.h"

namespace glint {

struct MetricLimit {
  std::string metric;  // one of metricNames()
  double threshold = 0.0;
  std::string text;    // as written, "flip=0.01"
};

// The names a limit may use, in the order they are listed.
const std::vector<std::string>& metricNames();
// "flip=0.01" → a limit; throws InputError naming `option` (e.g. "--fail") and the choices.
MetricLimit parseMetricLimit(const std::string& arg, const std::string& option);
// The metric's value, and whether it is worse than the limit (above an error's, below a
// similarity's; NaN counts as worse).
double metricValue(const ImageErrors& e, const std::string& metric);
bool exceeds(const ImageErrors& e, const MetricLimit& limit);
// "flip 0.0231 > 0.01" (or "ssim 0.91 < 0.95").
std::string describeExceeded(const ImageErrors& e, const MetricLimit& limit);

}  // namespace glint
