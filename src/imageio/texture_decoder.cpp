// The texture decoder of the image module (core/image_module.h): files and memory decoded with
// OpenImageIO into TextureImages, their size charged before any pixel is allocated.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <functional>

#include "core/checked_math.h"
#include "imageio/memory_reader.h"
#include "texture/image_checks.h"
#include "texture/texture_decoder.h"

namespace glint {

namespace {

// What the decoder will produce from a header: the texel format, the channels kept, and whether
// encoded half/float data is decoded from sRGB into a float copy.
struct DecodePlan {
  int width = 0, height = 0, channels = 0;
  TexelFormat format = TexelFormat::Float;
  OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
  ColorSpace space = ColorSpace::Linear;
  uint64_t rawBytes = 0;  // level 0 as read
};

DecodePlan planDecode(const OIIO::ImageSpec& spec, ColorSpaceRequest request, bool asColor) {
  DecodePlan p;
  p.width = spec.width;
  p.height = spec.height;
  p.channels = std::clamp(spec.nchannels, 1, 4);
  if (spec.format == OIIO::TypeDesc::UINT8) { p.format = TexelFormat::U8; p.type = OIIO::TypeDesc::UINT8; }
  else if (spec.format == OIIO::TypeDesc::HALF) { p.format = TexelFormat::Half; p.type = OIIO::TypeDesc::HALF; }
  p.rawBytes = uint64_t(p.width) * uint64_t(p.height) * uint64_t(p.channels) * texelBytes(p.format);
  std::string fileSpace = spec.get_string_attribute("oiio:ColorSpace");
  std::transform(fileSpace.begin(), fileSpace.end(), fileSpace.begin(), ::tolower);
  // Half and float data stay linear under `Auto` whatever the file says (only 8-bit is encoded).
  p.space = eightBitColorSpace(request, asColor && p.format == TexelFormat::U8, fileSpace == "linear" || fileSpace == "lin_srgb");
  return p;
}

// The layout an environment file declares: OpenEXR's envmap attribute, which OpenImageIO reads as
// "textureformat" ("LatLong Environment", "CubeFace Environment"), or the "glint:envmap" that
// `glint envmap convert` writes for every layout (OpenEXR has no value for sphere or HEALPix maps).
std::string declaredEnvironmentLayout(const OIIO::ImageSpec& spec) {
  std::string glint = spec.get_string_attribute("glint:envmap");
  if (glint == "latlong" || glint == "cube" || glint == "sphere" || glint == "healpix") return glint;
  const std::string format = spec.get_string_attribute("textureformat");
  if (format == "LatLong Environment") return "latlong";
  if (format == "CubeFace Environment") return "cube";
  return "";
}

// `open` opens the image (from memory, or by a name that reopens the opened file); `label` names
// it in messages. The header decides the size, which is charged before the pixels are allocated.
std::shared_ptr<const TextureImage> decode(const std::function<std::unique_ptr<OIIO::ImageInput>()>& open, const std::string& label,
                                           ColorSpaceRequest request, bool asColor, const SourceLocation& where, const LoadContext& ctx) {
  auto fail = [&](const std::string& why) -> std::shared_ptr<const TextureImage> {
    throw InputError(where, fmt::format("texture \"{}\": {}", label, why));
  };
  auto in = open();
  if (!in) {
    std::string err = condenseImageError(OIIO::geterror());
    return fail(err.empty() ? "cannot be opened as an image" : err);
  }
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxTextureSide || spec.height > kMaxTextureSide)
    return fail(fmt::format("size {}×{} is outside 1…{} per side", spec.width, spec.height, kMaxTextureSide));
  if (spec.depth > 1) return fail("volume images are not supported as textures");
  const DecodePlan p = planDecode(spec, request, asColor);
  if (p.rawBytes > kMaxTextureBytes) return fail(fmt::format("{} bytes exceed the texture limit of {} bytes", p.rawBytes, kMaxTextureBytes));
  const bool toFloat = p.space == ColorSpace::Srgb && p.format != TexelFormat::U8;
  const TexelFormat kept = toFloat ? TexelFormat::Float : p.format;
  // While a float copy is made both are held; afterwards the image and the mips it may build.
  const uint64_t held = textureBytesWithMips(p.width, p.height, p.channels, kept);
  const std::string what = textureChargeLabel(label, p.width, p.height, p.channels);
  ctx.checkTransient(saturatingAdd(held, toFloat ? p.rawBytes : 0), what, where);
  ctx.charge(held, what, where);
  std::vector<uint8_t> data(p.rawBytes);
  // A truncated or corrupt file fails here, with OIIO's reason; so does a reader that completed
  // but recorded an error on the way.
  const bool ok = in->read_image(0, 0, 0, p.channels, p.type, data.data());
  std::string err = condenseImageError(in->geterror());
  if (!ok || !err.empty()) return fail("cannot be read: " + (err.empty() ? std::string("unknown error") : err));
  auto image = toFloat ? linearFloatCopy(label, p.width, p.height, p.channels, p.format, std::move(data))
                       : std::make_shared<TextureImage>(label, p.width, p.height, p.channels, p.format, p.space, std::move(data));
  image->setDeclaredLayout(declaredEnvironmentLayout(spec));
  return image;
}

}  // namespace

extern "C" TextureReadsFromMemoryFn glint_imageio_texture_reads_from_memory;
extern "C" TextureDecodeNamedFn glint_imageio_texture_decode_named;
extern "C" TextureDecodeMemoryFn glint_imageio_texture_decode_memory;

// Most OpenImageIO readers read from memory; the few that cannot read the opened file itself.
bool glint_imageio_texture_reads_from_memory(const std::string& extension) {
  auto probe = OIIO::ImageInput::create(extension.empty() ? std::string("x.png") : "x" + extension);
  return !probe || probe->supports("ioproxy");
}

std::shared_ptr<const TextureImage> glint_imageio_texture_decode_named(const std::string& reopen, const std::string& label, ColorSpaceRequest space,
                                                                       bool asColor, const SourceLocation& where, const LoadContext& context) {
  return decode([&] { return OIIO::ImageInput::open(reopen); }, label, space, asColor, where, context);
}

std::shared_ptr<const TextureImage> glint_imageio_texture_decode_memory(const std::vector<unsigned char>& data, const std::string& extension,
                                                                        const std::string& label, ColorSpaceRequest space, bool asColor,
                                                                        const SourceLocation& where, const LoadContext& context) {
  // The proxy must outlive the ImageInput, which reads through it until read_image returns.
  BoundedMemReader proxy(data.data(), data.size());
  return decode([&] { return OIIO::ImageInput::open("memory" + extension, nullptr, &proxy); }, label, space, asColor, where, context);
}

}  // namespace glint
