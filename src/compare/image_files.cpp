#include "compare/image_files.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "core/checked_math.h"
#include "core/diagnostics.h"
#include "core/image_module.h"
#include "core/input_file.h"
#include "film/exr_writer.h"
#include "texture/direct_decode.h"
#include "texture/image_checks.h"

namespace glint {

RgbImage readRgbImage(const std::string& path, MemoryBudget* budget, ImageEncoding encoding, bool* decodedFromSrgb, const std::string& channel) {
  // An EXR (what Glint writes, what diff and compare mostly read) is read with OpenEXR itself, as
  // the module would read it (texture/direct_decode.h), without loading OpenImageIO (0.5 s); what
  // that reader leaves, and every other format, goes to the module, which opens the file again.
  const SourceLocation where{path, 0, 0, ""};
  const std::vector<unsigned char> bytes = InputFile::open(path, nullptr, where).readAll(budget ? budget->remaining() : UINT64_MAX, where);
  // Before OpenEXR's reader (ours or the module's) allocates what a header attribute declares.
  if (const std::string problem = exrStructureProblem(bytes); !problem.empty()) throw InputError(where, "not a valid OpenEXR file: " + problem);
  const auto charge = [&](int width, int height) {
    if (budget)
      budget->charge(saturatingMul(uint64_t(width) * uint64_t(height), kCompareBytesPerPixel / 2),
                     fmt::format("{} ({}×{}) read and compared", path, width, height), where);
  };
  if (std::optional<FloatPixels> px = readExrRgbDirectly(bytes, channel, charge)) {
    RgbImage img{px->width, px->height, std::move(px->values)};
    // Float data: linear under `Auto` (ImageEncoding), decoded only when asked.
    if (encoding == ImageEncoding::Srgb)
      for (float& v : img.rgb) v = fromSrgb(v);
    if (decodedFromSrgb) *decodedFromSrgb = encoding == ImageEncoding::Srgb;
    return img;
  }
  return callImageModule<decltype(readRgbImage)>("glint_imageio_read_rgb_image", path, budget, encoding, decodedFromSrgb, channel);
}

void writeHeatmapPng(const std::vector<float>& values, int width, int height, const std::string& path) {
  const auto& stops = kHeatmapStops;
  std::vector<float> px(size_t(width) * height * 3);
  for (size_t i = 0; i < values.size(); ++i) {
    float v = std::isfinite(values[i]) ? std::clamp(values[i], 0.0f, 1.0f) * 4.0f : 0.0f;
    int k = std::min(3, static_cast<int>(v));
    float t = v - k;
    for (int c = 0; c < 3; ++c) px[3 * i + c] = stops[k][c] + t * (stops[k + 1][c] - stops[k][c]);
  }
  ImageFileSpec spec;
  spec.width = width;
  spec.height = height;
  spec.channels = {"R", "G", "B"};
  spec.types.assign(3, SampleType::Uint8);
  writeImageFile(path, spec, [&](int y, float* row) { std::copy_n(&px[size_t(y) * width * 3], size_t(width) * 3, row); });
}

std::string base64File(const std::string& path) {
  const SourceLocation where{path, 0, 0, ""};
  const std::vector<unsigned char> data = InputFile::open(path, nullptr, where).readAll(UINT64_MAX, where);
  return base64Bytes(data.data(), data.size());
}

std::string base64Bytes(const unsigned char* data, size_t size) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    uint32_t n = uint8_t(data[i]) << 16;
    if (i + 1 < size) n |= uint8_t(data[i + 1]) << 8;
    if (i + 2 < size) n |= uint8_t(data[i + 2]);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < size ? table[(n >> 6) & 63] : '=';
    out += i + 2 < size ? table[n & 63] : '=';
  }
  return out;
}

}  // namespace glint
