// Reading images for the compare tools, in the image module: any format OpenImageIO reads.
#include "compare/image_files.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <OpenImageIO/filesystem.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "core/checked_math.h"
#include "core/diagnostics.h"
#include "core/input_file.h"
#include "film/exr_writer.h"
#include "imageio/memory_reader.h"
#include "texture/image_checks.h"

namespace glint {

extern "C" decltype(readRgbImage) glint_imageio_read_rgb_image;

RgbImage glint_imageio_read_rgb_image(const std::string& path, MemoryBudget* budget, ImageEncoding encoding, bool* decodedFromSrgb, const std::string& channel) {
  const SourceLocation where{path, 0, 0, ""};
  const InputFile file = InputFile::open(path, nullptr, where);
  std::vector<unsigned char> bytes = file.readAll(budget ? budget->remaining() : UINT64_MAX, where);
  std::string ext = std::filesystem::path(path).extension().string();
  // A JPEG, whatever its name, is read from memory without its metadata (texture/image_checks.h:
  // OpenImageIO's Exif and IPTC parsers trust their lengths), never reopened by name.
  const bool jpeg = isJpeg(bytes);
  if (jpeg) {
    bytes = jpegWithoutMetadata(bytes);
    ext = ".jpg";
  }
  BoundedMemReader proxy(bytes.data(), bytes.size());
  // From memory where the reader can; by the opened descriptor's /proc name where it cannot.
  auto in = OIIO::ImageInput::open("image" + ext, nullptr, &proxy);
  if (!in && !jpeg) in = OIIO::ImageInput::open(file.procPath());
  if (!in) throw InputError(where, "cannot read image: " + OIIO::geterror());
  const auto& spec = in->spec();
  int channelIndex = -1;
  if (!channel.empty()) {
    for (int c = 0; c < spec.nchannels; ++c)
      if (spec.channelnames[size_t(c)] == channel) channelIndex = c;
    if (channelIndex < 0) {
      std::string names;
      for (const std::string& n : spec.channelnames) names += (names.empty() ? "" : ", ") + printable(n);
      throw InputError(where, fmt::format("no channel \"{}\"; the image has {}", printable(channel), names));
    }
  }
  if (channelIndex < 0 && spec.nchannels < 3) throw InputError(where, "expected at least 3 channels (R, G, B), found " + std::to_string(spec.nchannels));
  if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1) throw InputError(where, fmt::format("unsupported image size {}×{}×{}", spec.width, spec.height, spec.depth));
  const uint64_t pixels = uint64_t(spec.width) * uint64_t(spec.height);
  if (budget) budget->charge(saturatingMul(pixels, kCompareBytesPerPixel / 2), fmt::format("{} ({}×{}) read and compared", path, spec.width, spec.height), where);
  RgbImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.rgb.resize(size_t(pixels) * 3);
  bool ok;
  if (channelIndex >= 0) {
    std::vector<float> one(static_cast<size_t>(pixels));
    ok = in->read_image(0, 0, channelIndex, channelIndex + 1, OIIO::TypeDesc::FLOAT, one.data());
    for (size_t i = 0; i < one.size(); ++i) img.rgb[3 * i] = img.rgb[3 * i + 1] = img.rgb[3 * i + 2] = one[i];
  } else {
    ok = in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, img.rgb.data());
  }
  const std::string err = in->geterror();
  if (!ok || !err.empty()) throw InputError(where, "cannot read image: " + (err.empty() ? std::string("unknown error") : err));
  const bool srgb = encoding == ImageEncoding::Srgb || (encoding == ImageEncoding::Auto && !spec.format.is_floating_point());
  if (srgb)
    for (float& v : img.rgb) v = fromSrgb(v);
  if (decodedFromSrgb) *decodedFromSrgb = srgb;
  return img;
}

}  // namespace glint
