#include "texture/texture_loader.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>

#include "core/file_extension.h"
#include "core/checked_math.h"
#include "core/image_module.h"
#include "texture/direct_decode.h"
#include "texture/image_checks.h"
#include "texture/texture_decoder.h"

namespace glint {

namespace {

}  // namespace

ColorSpace eightBitColorSpace(ColorSpaceRequest request, bool asColor, bool fileSaysLinear) {
  if (request == ColorSpaceRequest::Srgb) return ColorSpace::Srgb;
  if (request == ColorSpaceRequest::Auto && asColor) return fileSaysLinear ? ColorSpace::Linear : ColorSpace::Srgb;
  return ColorSpace::Linear;
}

std::string textureChargeLabel(const std::string& label, int width, int height, int channels) {
  return fmt::format("texture \"{}\" ({}×{}, {} channels, decoded with its mip levels)", label, width, height, channels);
}

uint64_t textureBytesWithMips(int width, int height, int channels, TexelFormat format) {
  // The OpenGL chain TextureImage builds: level k is max(1, w >> k) × max(1, h >> k).
  uint64_t texels = 0;
  const int w = std::max(width, 1), h = std::max(height, 1);
  for (int k = 0; (w >> k) > 0 || (h >> k) > 0; ++k) texels += uint64_t(std::max(1, w >> k)) * uint64_t(std::max(1, h >> k));
  return saturatingMul(texels, uint64_t(channels) * texelBytes(format));
}

std::shared_ptr<TextureImage> linearFloatCopy(const std::string& label, int width, int height, int channels, TexelFormat format,
                                              std::vector<uint8_t>&& texels) {
  std::vector<uint8_t> linear(size_t(width) * size_t(height) * size_t(channels) * 4);
  TextureImage tmp(label, width, height, channels, format, ColorSpace::Linear, std::move(texels));
  float* out = reinterpret_cast<float*>(linear.data());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      Vec4 t = tmp.texel(tmp.level(0), x, y);
      float v[4] = {srgbToLinear(t.x), srgbToLinear(t.y), srgbToLinear(t.z), t.w};
      float* o = out + (size_t(y) * size_t(width) + size_t(x)) * size_t(channels);
      if (channels == 1) o[0] = v[0];
      else if (channels == 2) { o[0] = v[0]; o[1] = v[3]; }
      else std::memcpy(o, v, sizeof(float) * size_t(channels));
    }
  return std::make_shared<TextureImage>(label, width, height, channels, TexelFormat::Float, ColorSpace::Linear, std::move(linear));
}

std::shared_ptr<const TextureImage> loadTextureImage(const std::string& path, ColorSpaceRequest space, bool asColor,
                                                     const SourceLocation& where, const LoadContext& context) {
  const InputFile file = context.open(path, where);
  return loadTextureImage(file, space, asColor, where, context);
}

namespace {
// The checks every encoded image passes before a decoder sees it (image_checks.h): each returns ""
// for bytes that are not its format, so all run on every file.
void checkStructure(const std::vector<unsigned char>& bytes, const std::string& extension, const std::string& label, const SourceLocation& where) {
  if (const std::string problem = jpegStructureProblem(bytes); !problem.empty())
    throw InputError(where, fmt::format("texture \"{}\": not a valid JPEG: {}", label, problem));
  if (const std::string problem = pngStructureProblem(bytes); !problem.empty())
    throw InputError(where, fmt::format("texture \"{}\": not a valid PNG: {}", label, problem));
  if (const std::string problem = exrStructureProblem(bytes); !problem.empty())
    throw InputError(where, fmt::format("texture \"{}\": not a valid OpenEXR file: {}", label, problem));
  for (const std::string& problem : {radianceStructureProblem(bytes), uncompressedImageProblem(bytes, extension)})
    if (!problem.empty()) throw InputError(where, fmt::format("texture \"{}\": {}", label, problem));
}
}  // namespace

std::shared_ptr<const TextureImage> loadTextureImage(const InputFile& file, ColorSpaceRequest space, bool asColor,
                                                     const SourceLocation& where, const LoadContext& context) {
  context.checkTransient(file.size(), fmt::format("texture \"{}\" (the file itself, {} bytes)", file.path(), file.size()), where);
  const std::vector<unsigned char> bytes = file.readAll(context.readLimit(), where);
  const std::string ext = lowerExtension(file.path());
  // JPEG, PNG, OpenEXR and Radiance files are decoded from memory by their signatures, whatever
  // their names say: the structure checks, the direct decoders, and the module for what those
  // leave (decodeTextureImage), without asking the module anything first (which would load it).
  // A JPEG also loses its metadata there (image_checks.h): OpenImageIO tries every reader on a
  // file its extension's reader refuses, so a JPEG named .tga would otherwise reach the JPEG
  // reader's metadata parsers whole.
  if (isJpeg(bytes) || isPng(bytes) || isExr(bytes) || isRadiance(bytes))
    return decodeTextureImage(bytes, isJpeg(bytes) ? ".jpg" : isPng(bytes) ? ".png" : ext, file.path(), space, asColor, where, context);
  checkStructure(bytes, ext, file.path(), where);  // the same checks: here a BMP's, a TGA's or a PNM's size
  // Most OpenImageIO readers read from memory; the few that cannot read the opened file itself
  // through /proc/self/fd (the same descriptor, so still no second lookup by name). No format the
  // structure checks or the direct decoders know is left here: the module decodes the bytes.
  if (!callImageModule<TextureReadsFromMemoryFn>("glint_imageio_texture_reads_from_memory", ext))
    return callImageModule<TextureDecodeNamedFn>("glint_imageio_texture_decode_named", file.procPath(), file.path(), space, asColor, where, context);
  return callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, ext, file.path(), space, asColor, where, context);
}

namespace {

// checkStructure, and the bytes the decoders are then given: a JPEG without its metadata (dropped
// before OpenImageIO parses it), kept in `stripped`; anything else itself.
const std::vector<unsigned char>& checkedBytes(const std::vector<unsigned char>& bytes, const std::string& extension, const std::string& label,
                                               const SourceLocation& where, std::vector<unsigned char>& stripped) {
  checkStructure(bytes, extension, label, where);
  if (!isJpeg(bytes)) return bytes;
  stripped = jpegWithoutMetadata(bytes);
  return stripped;
}

std::shared_ptr<const TextureImage> moduleDecode(const std::vector<unsigned char>& data, const std::string& extension, const std::string& label,
                                                 ColorSpaceRequest space, bool asColor, const SourceLocation& where, const LoadContext& context) {
  return callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", data, extension, label, space, asColor, where, context);
}

// Checked bytes decoded: by the direct decoder their signature names, else by the module.
std::shared_ptr<const TextureImage> decodeChecked(const std::vector<unsigned char>& data, const std::string& extension, const std::string& label,
                                                  ColorSpaceRequest space, bool asColor, const SourceLocation& where, const LoadContext& context) {
  if (auto direct = isJpeg(data) ? decodeJpegDirectly(data, label, space, asColor, where, context)
                    : isPng(data) ? decodePngDirectly(data, label, space, asColor, where, context)
                    : isExr(data) ? decodeExrDirectly(data, label, space, asColor, where, context)
                    : isRadiance(data) ? decodeRadianceDirectly(data, label, space, asColor, where, context) : nullptr)
    return direct;
  return moduleDecode(data, extension, label, space, asColor, where, context);
}

}  // namespace

std::shared_ptr<const TextureImage> decodeTextureImage(const std::vector<unsigned char>& bytes, const std::string& extension,
                                                       const std::string& label, ColorSpaceRequest space, bool asColor,
                                                       const SourceLocation& where, const LoadContext& context) {
  std::vector<unsigned char> stripped;
  return decodeChecked(checkedBytes(bytes, extension, label, where, stripped), extension, label, space, asColor, where, context);
}

std::vector<TextureDecodeResult> decodeTextureImages(const std::vector<TextureDecodeRequest>& requests, ColorSpaceRequest space,
                                                     const SourceLocation& where, const LoadContext& context) {
  struct Slot {
    std::vector<unsigned char> stripped;
    const std::vector<unsigned char>* data = nullptr;
    std::optional<PendingDecode> pending;
  };
  std::vector<Slot> slots(requests.size());
  std::vector<TextureDecodeResult> results(requests.size());
  const auto attempt = [&](size_t i, const auto& step) {
    try {
      step();
    } catch (const InputError& e) {
      results[i].error = e.what();
    }
  };
  // In order: the checks and headers, each direct decode's size charged; what the direct decoders
  // do not take goes to the module there and then, as one-at-a-time decoding would send it.
  for (size_t i = 0; i < requests.size(); ++i)
    attempt(i, [&] {
      const TextureDecodeRequest& r = requests[i];
      slots[i].data = &checkedBytes(*r.bytes, r.extension, r.label, where, slots[i].stripped);
      const std::vector<unsigned char>& data = *slots[i].data;
      slots[i].pending = isJpeg(data) ? beginJpegDecode(data, r.label, space, r.asColor, where, context)
                                      : beginPngDecode(data, r.label, space, r.asColor, where, context);
      // Not taken: a PNG or JPEG whose header the direct decoders refused (the module's), or
      // another format (the others' try first).
      if (!slots[i].pending)
        results[i].image = isJpeg(data) || isPng(data) ? moduleDecode(data, r.extension, r.label, space, r.asColor, where, context)
                                                       : decodeChecked(data, r.extension, r.label, space, r.asColor, where, context);
    });
  // At once: the decodes themselves (each touches only its own state and texels).
  tbb::parallel_for(size_t(0), slots.size(), [&](size_t i) {
    if (slots[i].pending) results[i].image = slots[i].pending->finish();
  });
  // In order: a file a direct decoder failed on goes to the module, which says what is wrong.
  for (size_t i = 0; i < requests.size(); ++i)
    if (slots[i].pending && !results[i].image)
      attempt(i, [&] {
        if (context.budget) context.budget->release(slots[i].pending->charged);
        results[i].image = moduleDecode(*slots[i].data, requests[i].extension, requests[i].label, space, requests[i].asColor, where, context);
      });
  return results;
}

namespace {

std::shared_ptr<const TextureImage> finishOrRelease(std::optional<PendingDecode> pending, const LoadContext& context) {
  if (!pending) return nullptr;
  auto image = pending->finish();
  if (!image && context.budget) context.budget->release(pending->charged);
  return image;
}

}  // namespace

std::shared_ptr<const TextureImage> decodePngDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                      bool asColor, const SourceLocation& where, const LoadContext& context) {
  return finishOrRelease(beginPngDecode(bytes, label, space, asColor, where, context), context);
}

std::shared_ptr<const TextureImage> decodeJpegDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                       bool asColor, const SourceLocation& where, const LoadContext& context) {
  return finishOrRelease(beginJpegDecode(bytes, label, space, asColor, where, context), context);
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
