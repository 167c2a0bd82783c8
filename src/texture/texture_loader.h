// Reading texture images: PNG and JPEG with libpng and libjpeg (texture/direct_decode.h), the rest
// (EXR, HDR, TIFF, … — whatever OpenImageIO reads) through the image module; and generating the
// built-in ones (checkerboards) that tests and scenes use.
//
// A file is opened once (core/input_file: a regular file, beneath the sandbox) and decoded from
// what was read through that descriptor. Its header is read first: the decoded size it declares
// (with the mip levels a filter may build) is charged to the load's memory budget before any
// pixel is allocated, so a small file declaring a huge image is refused with exit 2. A truncated
// or corrupt file is an error, not an image filled with grey.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/diagnostics.h"
#include "core/load_context.h"
#include "texture/texture_image.h"

namespace glint {

enum class ColorSpaceRequest : uint8_t { Auto, Srgb, Linear };

// Largest texture side and total size accepted; larger files are refused before allocation.
constexpr int kMaxTextureSide = 65536;
constexpr size_t kMaxTextureBytes = size_t(4) << 30;

// Loads the first subimage's level 0. 8-bit files keep 8-bit texels, half keeps half, anything
// else becomes float; at most 4 channels are kept. `Auto` means sRGB for an 8-bit image that is
// sampled as a colour (`asColor`) unless the file says it is linear, and linear otherwise.
// Errors (missing, not a regular file, unreadable, truncated, too large) throw InputError naming
// the file at `where`.
std::shared_ptr<const TextureImage> loadTextureImage(const std::string& path, ColorSpaceRequest space, bool asColor,
                                                     const SourceLocation& where, const LoadContext& context = {});
// The same for a file already opened (the image cache opens first, to key on what it opened).
std::shared_ptr<const TextureImage> loadTextureImage(const InputFile& file, ColorSpaceRequest space, bool asColor,
                                                     const SourceLocation& where, const LoadContext& context = {});

// The same from an encoded image in memory (a glTF's embedded or buffer-view image);
// `extension` (".png", ".jpg") picks the decoder, `label` names the image in messages.
std::shared_ptr<const TextureImage> decodeTextureImage(const std::vector<unsigned char>& bytes, const std::string& extension,
                                                       const std::string& label, ColorSpaceRequest space, bool asColor,
                                                       const SourceLocation& where, const LoadContext& context = {});

// Several encoded images (a glTF's) decoded as decodeTextureImage decodes each, the PNGs and JPEGs
// at once: checks and headers in order, each size charged to the budget in that order (so the
// budget's messages and peak are one-at-a-time decoding's), then the decodes in parallel, then
// what the direct decoders fail on to the module, in order. Each result is the image or the
// InputError's message; the images are the same whatever the thread count.
struct TextureDecodeRequest {
  const std::vector<unsigned char>* bytes = nullptr;  // outlives the call
  std::string extension, label;
  bool asColor = true;
};
struct TextureDecodeResult {
  std::shared_ptr<const TextureImage> image;
  std::string error;  // when there is no image
};
std::vector<TextureDecodeResult> decodeTextureImages(const std::vector<TextureDecodeRequest>& requests, ColorSpaceRequest space,
                                                     const SourceLocation& where, const LoadContext& context = {});

// The colour space an 8-bit texture gets, given whether its file says it is linear (the image
// module's and the direct decoders' rule): sRGB when asked, by the file for `Auto` colour maps,
// linear otherwise.
ColorSpace eightBitColorSpace(ColorSpaceRequest request, bool asColor, bool fileSaysLinear);
// What a texture's charge to the memory budget is called in messages (module and direct decoders).
std::string textureChargeLabel(const std::string& label, int width, int height, int channels);

// The memory an image of this size holds decoded, with every mip level a filter may build.
uint64_t textureBytesWithMips(int width, int height, int channels, TexelFormat format);

// Half or float texels that a request says are sRGB-encoded, decoded from sRGB once into a float
// copy (only 8-bit texels decode per fetch); `texels` interleaved, `channels` 1…4.
std::shared_ptr<TextureImage> linearFloatCopy(const std::string& label, int width, int height, int channels, TexelFormat format,
                                              std::vector<uint8_t>&& texels);

// A width × height checkerboard of squares × squares cells, cell (0, 0) in colour a; stored as
// float RGB (no encoding) so that tests can reason about exact texel values.
std::shared_ptr<const TextureImage> makeCheckerboard(const std::string& name, int width, int height, int squaresX, int squaresY,
                                                     const Rgb& a, const Rgb& b);

}  // namespace glint
