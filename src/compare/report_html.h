// report.html for `glint compare`: one self-contained page. C++ writes the data (every variant's
// numbers, timing and worst region; each image's linear radiance as RGBE; the FLIP heatmaps as
// PNG) as JSON into a template, src/compare/report_page.html, whose script draws the
// error-against-time plot (log or linear time), the results table and a synchronized
// zoom-and-pan viewer over reference, variant and heatmap with A/B flipping and exposure.
#pragma once
#include <string>
#include <vector>

#include "compare/image_metrics.h"
#include "compare/sweep.h"

namespace glint {
// Reads the sweep's EXRs and heatmaps from `dir` (as runSweep wrote them) and returns the page.
std::string reportHtml(const std::string& scenePath, const SweepResult& result, const std::string& dir);

// An image's linear RGB as Ward's RGBE (a shared exponent per pixel, 4 bytes, about 1 % relative
// precision: enough for viewing at any exposure), zlib-compressed, base64. Negative, NaN and
// values below 2^-127 encode as 0; values above 2^127 as the largest encodable. The page inflates
// it with the browser's DecompressionStream("deflate").
std::string rgbePayload(const RgbImage& image);
// The RGBE bytes alone (for tests): 4 per pixel, row-major.
std::vector<unsigned char> rgbeBytes(const RgbImage& image);
}  // namespace glint
