// Image files for the compare tools: reading any EXR's RGB, and heatmap PNGs.
#pragma once
#include <string>
#include <vector>

#include "compare/image_metrics.h"

namespace glint {
// Reads the first three channels (R, G, B) of an image file; throws InputError naming the file.
RgbImage readRgbImage(const std::string& path);
// Writes values in [0, 1] as a colour-mapped PNG (black → purple → orange → yellow, like magma).
void writeHeatmapPng(const std::vector<float>& values, int width, int height, const std::string& path);
// The bytes of a file, base64-encoded (for self-contained HTML).
std::string base64File(const std::string& path);
}  // namespace glint
