// PNG and JPEG textures decoded with libpng and libjpeg themselves, without the image module:
// loading OpenImageIO costs a process about 0.5 s of dynamic linking (its 261 libraries:
// docs/PERFORMANCE.md), ten times a small textured render, and every glTF with images paid it.
//
// The texels, channel count and colour space are OpenImageIO 2.4's for the same bytes — what its
// readers do (png_pvt.h's read_info and pnginput.cpp's png_associateAlpha; jpeginput.cpp) is
// reproduced here, and Texture.DirectDecodesEqualTheImageModules compares the two on every PNG
// and JPEG at hand. A file whose decoding would take a path not reproduced gives nullptr and goes
// to the module as before: 16-bit PNGs, a linear PNG with Exif (whose ColorSpace tag can make it
// sRGB), a PNG whose text names an oiio: attribute or an environment layout, CMYK and YCCK JPEGs,
// sizes beyond the texture limits, and any file libpng fails on or libjpeg warns about (the module
// then reports it in its words).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "texture/texture_loader.h"

namespace glint {

// `bytes` a PNG (signature checked; anything else gives nullptr).
std::shared_ptr<const TextureImage> decodePngDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                      bool asColor, const SourceLocation& where, const LoadContext& context);
// `bytes` a JPEG already stripped of its metadata (jpegWithoutMetadata), as the module is given it.
std::shared_ptr<const TextureImage> decodeJpegDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                       bool asColor, const SourceLocation& where, const LoadContext& context);


}  // namespace glint
