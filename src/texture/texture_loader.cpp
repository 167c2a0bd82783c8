#include "texture/texture_loader.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <functional>

namespace glint {

namespace {

// `open` opens the image (from a file or memory); `path` names it in messages.
std::shared_ptr<const TextureImage> decode(const std::function<std::unique_ptr<OIIO::ImageInput>()>& open, const std::string& path,
                                           ColorSpaceRequest space, bool asColor, const SourceLocation& where) {
  auto fail = [&](const std::string& why) -> std::shared_ptr<const TextureImage> {
    throw InputError(where, fmt::format("texture \"{}\": {}", path, why));
  };
  auto in = open();
  if (!in) {
    std::string err = OIIO::geterror();
    return fail(err.empty() ? "cannot be opened" : err);
  }
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxTextureSide || spec.height > kMaxTextureSide)
    return fail(fmt::format("size {}×{} is outside 1…{} per side", spec.width, spec.height, kMaxTextureSide));
  if (spec.depth > 1) return fail("volume images are not supported as textures");
  const int channels = std::clamp(spec.nchannels, 1, 4);
  TexelFormat format = TexelFormat::Float;
  OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
  if (spec.format == OIIO::TypeDesc::UINT8) { format = TexelFormat::U8; type = OIIO::TypeDesc::UINT8; }
  else if (spec.format == OIIO::TypeDesc::HALF) { format = TexelFormat::Half; type = OIIO::TypeDesc::HALF; }
  const size_t texelSize = format == TexelFormat::U8 ? 1 : format == TexelFormat::Half ? 2 : 4;
  const size_t bytes = size_t(spec.width) * size_t(spec.height) * size_t(channels) * texelSize;
  if (bytes > kMaxTextureBytes) return fail(fmt::format("{} bytes exceed the texture limit of {} bytes", bytes, kMaxTextureBytes));
  std::vector<uint8_t> data(bytes);
  // A truncated or corrupt file fails here, with OIIO's reason.
  if (!in->read_image(0, 0, 0, channels, type, data.data())) {
    std::string err = in->geterror();
    return fail("cannot be read: " + (err.empty() ? std::string("unknown error") : err));
  }
  ColorSpace cs = ColorSpace::Linear;
  if (space == ColorSpaceRequest::Srgb) cs = ColorSpace::Srgb;
  else if (space == ColorSpaceRequest::Auto && asColor && format == TexelFormat::U8) {
    std::string fileSpace = spec.get_string_attribute("oiio:ColorSpace");
    std::transform(fileSpace.begin(), fileSpace.end(), fileSpace.begin(), ::tolower);
    cs = fileSpace == "linear" || fileSpace == "lin_srgb" ? ColorSpace::Linear : ColorSpace::Srgb;
  }
  if (cs == ColorSpace::Srgb && format != TexelFormat::U8) {
    // Encoded half/float data: decode once here, so that only 8-bit texels decode per fetch.
    std::vector<uint8_t> linear(size_t(spec.width) * size_t(spec.height) * size_t(channels) * 4);
    TextureImage tmp(path, spec.width, spec.height, channels, format, ColorSpace::Linear, std::move(data));
    float* out = reinterpret_cast<float*>(linear.data());
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x) {
        Vec4 t = tmp.texel(tmp.level(0), x, y);
        float v[4] = {srgbToLinear(t.x), srgbToLinear(t.y), srgbToLinear(t.z), t.w};
        float* o = out + (size_t(y) * size_t(spec.width) + size_t(x)) * size_t(channels);
        if (channels == 1) o[0] = v[0];
        else if (channels == 2) { o[0] = v[0]; o[1] = v[3]; }
        else std::memcpy(o, v, sizeof(float) * size_t(channels));
      }
    return std::make_shared<TextureImage>(path, spec.width, spec.height, channels, TexelFormat::Float, ColorSpace::Linear, std::move(linear));
  }
  return std::make_shared<TextureImage>(path, spec.width, spec.height, channels, format, cs, std::move(data));
}

}  // namespace

std::shared_ptr<const TextureImage> loadTextureImage(const std::string& path, ColorSpaceRequest space, bool asColor,
                                                     const SourceLocation& where) {
  return decode([&] { return OIIO::ImageInput::open(path); }, path, space, asColor, where);
}

std::shared_ptr<const TextureImage> decodeTextureImage(const std::vector<unsigned char>& bytes, const std::string& extension,
                                                       const std::string& label, ColorSpaceRequest space, bool asColor,
                                                       const SourceLocation& where) {
  // The proxy must outlive the ImageInput, which reads through it until read_image returns.
  OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
  return decode([&] { return OIIO::ImageInput::open("memory" + extension, nullptr, &proxy); }, label, space, asColor, where);
}

std::shared_ptr<const TextureImage> makeCheckerboard(const std::string& name, int width, int height, int squaresX, int squaresY,
                                                     const Rgb& a, const Rgb& b) {
  std::vector<uint8_t> bytes(size_t(width) * size_t(height) * 3 * sizeof(float));
  float* p = reinterpret_cast<float*>(bytes.data());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      // Integer cell index: exact for any size (no float rounding at cell borders).
      const int cx = int(int64_t(x) * squaresX / width), cy = int(int64_t(y) * squaresY / height);
      const Rgb& c = ((cx + cy) & 1) ? b : a;
      float* o = p + (size_t(y) * size_t(width) + size_t(x)) * 3;
      o[0] = c.x; o[1] = c.y; o[2] = c.z;
    }
  return std::make_shared<TextureImage>(name, width, height, 3, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
}

}  // namespace glint
