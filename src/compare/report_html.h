// report.html for `glint compare`: one self-contained page (images embedded as data URIs) with
// the results table, each variant beside the reference with its FLIP heatmap, and an SVG plot of
// mean FLIP against render time marking the Pareto-optimal variants.
#pragma once
#include <string>

#include "compare/sweep.h"

namespace glint {
std::string reportHtml(const std::string& scenePath, const SweepResult& result, const std::string& dir);
// The plot alone (for tests): an <svg> element.
std::string errorTimePlotSvg(const SweepResult& result);
}  // namespace glint
