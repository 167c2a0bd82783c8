// PNG, JPEG, OpenEXR and Radiance textures decoded with libpng, libjpeg, OpenEXR's library and
// RGBE's few rules, without the image module: loading OpenImageIO costs a process about 0.5 s of
// dynamic linking (its 261 libraries: docs/PERFORMANCE.md), ten times a small textured render,
// and every glTF with images and every environment map paid it.
//
// The texels, channel count, colour space and declared layout are OpenImageIO 2.4's for the same
// bytes — what its readers do (png_pvt.h's read_info and pnginput.cpp's png_associateAlpha;
// jpeginput.cpp; exrinput.cpp; hdrinput.cpp) is reproduced here, and
// Texture.DirectDecodesEqualTheImageModules compares the two on every such file at hand. A file
// whose decoding would take a path not reproduced gives nullptr and goes to the module as before:
// 16-bit PNGs, a linear PNG with Exif (whose ColorSpace tag can make it sRGB), a PNG whose text
// names an oiio: attribute or an environment layout, CMYK and YCCK JPEGs, deep EXRs and EXR
// channels that are subsampled, UINT or in layers, Radiance size lines written unusually, sizes
// beyond the texture limits, and any file libpng fails on, libjpeg warns about or OpenEXR throws
// on (the module then reports it in its words).
#pragma once
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "texture/texture_loader.h"

namespace glint {

// A PNG or JPEG decode in two steps, so that several images can be decoded at once (a glTF's):
// `begin…` reads the header and charges the decoded size with its mips to the budget — in the
// caller's order, so that the budget's messages and its peak are what decoding one at a time
// gives — and `finish` decodes, on any thread (it touches no budget), once. `finish` gives
// nullptr where the decoder fails on the data: the caller then releases `charged` and goes to the
// module. The bytes must outlive `finish`.
struct PendingDecode {
  uint64_t charged = 0;
  std::function<std::shared_ptr<const TextureImage>()> finish;
};
// `bytes` a PNG (signature checked; anything else gives nothing).
std::optional<PendingDecode> beginPngDecode(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                           bool asColor, const SourceLocation& where, const LoadContext& context);
// `bytes` a JPEG already stripped of its metadata (jpegWithoutMetadata), as the module is given it.
std::optional<PendingDecode> beginJpegDecode(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                            bool asColor, const SourceLocation& where, const LoadContext& context);
// Both steps at once: the image, or nullptr (nothing left charged) where the module must decode.
std::shared_ptr<const TextureImage> decodePngDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                      bool asColor, const SourceLocation& where, const LoadContext& context);
std::shared_ptr<const TextureImage> decodeJpegDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                       bool asColor, const SourceLocation& where, const LoadContext& context);

// `bytes` an OpenEXR file (magic checked): the first part's level 0, with the layout it declares.
std::shared_ptr<const TextureImage> decodeExrDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                      bool asColor, const SourceLocation& where, const LoadContext& context);
// `bytes` a Radiance RGBE file (program type checked).
// For Radiance bytes: "" when the pixel data after the header are at least as many bytes as
// OpenImageIO's reader takes for the size it reads from the size line (any of its spellings, not
// only the usual ones decoded here), otherwise what is wrong ("not a valid Radiance image: …"; the loader's check before any
// decoder sees the file: image_checks.h). Other bytes, and headers the reader fails on, give "".
std::string radianceStructureProblem(const std::vector<unsigned char>& bytes);
std::shared_ptr<const TextureImage> decodeRadianceDirectly(const std::vector<unsigned char>& bytes, const std::string& label,
                                                           ColorSpaceRequest space, bool asColor, const SourceLocation& where,
                                                           const LoadContext& context);

// Float pixels, interleaved.
struct FloatPixels {
  int width = 0, height = 0;
  std::vector<float> values;
};
// An OpenEXR file as the image module reads it for the compare tools: `channel` (a full name,
// "V.key") alone as grey in R, G and B, or else the first three channels in OpenImageIO's order,
// as float. `beforeAllocation` (which may throw: a budget) is called with the size before the
// pixels are allocated. Nothing where the module must answer: not an EXR, deep, subsampled or
// UINT channels, fewer than three channels or none of that name (the module lists them), or
// anything OpenEXR throws on.
std::optional<FloatPixels> readExrRgbDirectly(const std::vector<unsigned char>& bytes, const std::string& channel,
                                              const std::function<void(int width, int height)>& beforeAllocation);

}  // namespace glint
