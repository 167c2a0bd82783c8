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

// How an image's values are encoded: `Auto` takes integer pixels (8- and 16-bit PNG, JPEG, TIFF)
// as sRGB-encoded, as such files nearly always are, and floating-point ones (EXR, HDR) as linear.
enum class ImageEncoding { Auto, Linear, Srgb };

// Reads the first three channels (R, G, B) of an image file, opened through core/input_file (a
// regular file, one descriptor), as linear values (sRGB-encoded ones decoded, by `encoding`).
// `budget`, if given, is charged the image and its share of the metrics' memory before the pixels
// are read. Throws InputError naming the file. `decodedFromSrgb`, if given, says which it did.
// With `channel` (an EXR channel name such as V.key, A or Z): that channel alone, as grey in R, G
// and B (InputError listing the file's channels when it has none of that name).
RgbImage readRgbImage(const std::string& path, MemoryBudget* budget = nullptr, ImageEncoding encoding = ImageEncoding::Auto,
                      bool* decodedFromSrgb = nullptr, const std::string& channel = "");
// The heatmaps' colour map: a piecewise-linear approximation of matplotlib's magma, five stops
// evenly spaced over [0, 1] (black → purple → orange → yellow). report.html draws its colour bar
// from the same stops.
inline constexpr float kHeatmapStops[5][3] = {{0.0f, 0.0f, 0.02f}, {0.32f, 0.07f, 0.43f}, {0.72f, 0.21f, 0.47f}, {0.99f, 0.55f, 0.38f}, {0.99f, 0.99f, 0.75f}};
// Writes values in [0, 1] as a colour-mapped PNG (kHeatmapStops).
void writeHeatmapPng(const std::vector<float>& values, int width, int height, const std::string& path);
// Bytes, and the bytes of a file, base64-encoded (for self-contained HTML).
std::string base64Bytes(const unsigned char* data, size_t size);
std::string base64File(const std::string& path);
}  // namespace glint
