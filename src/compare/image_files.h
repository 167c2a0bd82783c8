// Image files for the compare tools: reading any image's RGB, and heatmap PNGs.
#pragma once
#include <string>
#include <vector>

#include "compare/image_metrics.h"
#include "core/memory.h"

namespace glint {
// What comparing two images holds per pixel: both images and their tone-mapped copies, luminances,
// and FLIP's and SSIM's filtered planes in double. Measured: 170 bytes per pixel for a 1080p pair
// (peak RSS 486 MB against 134 MB for an empty validate); charged with half as much again.
constexpr uint64_t kCompareBytesPerPixel = 256;

// Reads the first three channels (R, G, B) of an image file, opened through core/input_file (a
// regular file, one descriptor). `budget`, if given, is charged the image and its share of the
// metrics' memory before the pixels are read. Throws InputError naming the file.
RgbImage readRgbImage(const std::string& path, MemoryBudget* budget = nullptr);
// Writes values in [0, 1] as a colour-mapped PNG (black → purple → orange → yellow, like magma).
void writeHeatmapPng(const std::vector<float>& values, int width, int height, const std::string& path);
// The bytes of a file, base64-encoded (for self-contained HTML).
std::string base64File(const std::string& path);
}  // namespace glint
