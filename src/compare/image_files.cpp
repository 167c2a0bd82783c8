#include "compare/image_files.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <fstream>
#include <sstream>

#include "core/diagnostics.h"
#include "film/exr_writer.h"

namespace glint {

RgbImage readRgbImage(const std::string& path) {
  OIIO::ImageBuf buf(path);
  if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) throw InputError(path + ": cannot read image: " + buf.geterror());
  const auto& spec = buf.spec();
  if (spec.nchannels < 3) throw InputError(path + ": expected at least 3 channels (R, G, B), found " + std::to_string(spec.nchannels));
  RgbImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.rgb.resize(size_t(img.width) * img.height * 3);
  buf.get_pixels(OIIO::ROI(spec.x, spec.x + spec.width, spec.y, spec.y + spec.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, img.rgb.data());
  return img;
}

void writeHeatmapPng(const std::vector<float>& values, int width, int height, const std::string& path) {
  // Piecewise-linear approximation of matplotlib's magma.
  const float stops[5][3] = {{0.0f, 0.0f, 0.02f}, {0.32f, 0.07f, 0.43f}, {0.72f, 0.21f, 0.47f}, {0.99f, 0.55f, 0.38f}, {0.99f, 0.99f, 0.75f}};
  std::vector<float> px(size_t(width) * height * 3);
  for (size_t i = 0; i < values.size(); ++i) {
    float v = std::isfinite(values[i]) ? std::clamp(values[i], 0.0f, 1.0f) * 4.0f : 0.0f;
    int k = std::min(3, static_cast<int>(v));
    float t = v - k;
    for (int c = 0; c < 3; ++c) px[3 * i + c] = stops[k][c] + t * (stops[k + 1][c] - stops[k][c]);
  }
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  writeAtomically(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out || !out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, px.data()) || !out->close())
      throw RenderError("cannot write " + tmp);
  });
}

std::string base64File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string data = ss.str();
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  for (size_t i = 0; i < data.size(); i += 3) {
    uint32_t n = uint8_t(data[i]) << 16;
    if (i + 1 < data.size()) n |= uint8_t(data[i + 1]) << 8;
    if (i + 2 < data.size()) n |= uint8_t(data[i + 2]);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < data.size() ? table[(n >> 6) & 63] : '=';
    out += i + 2 < data.size() ? table[n & 63] : '=';
  }
  return out;
}

}  // namespace glint
