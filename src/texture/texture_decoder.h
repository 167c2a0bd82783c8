// The image module's texture decoder (src/imageio/texture_decoder.cpp, through core/image_module):
// the functions' types, shared by the caller (texture_loader.cpp) and the module that defines them.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "texture/texture_loader.h"

namespace glint {

// Whether OpenImageIO's reader for this extension reads from memory (else: by a name).
using TextureReadsFromMemoryFn = bool(const std::string& extension);
// Decodes the file `reopen` names (/proc/self/fd/N: the descriptor already opened); `label` names it.
using TextureDecodeNamedFn = std::shared_ptr<const TextureImage>(const std::string& reopen, const std::string& label, ColorSpaceRequest space,
                                                                 bool asColor, const SourceLocation& where, const LoadContext& context);
// Decodes an encoded image in memory, the decoder picked by `extension`.
using TextureDecodeMemoryFn = std::shared_ptr<const TextureImage>(const std::vector<unsigned char>& data, const std::string& extension,
                                                                  const std::string& label, ColorSpaceRequest space, bool asColor,
                                                                  const SourceLocation& where, const LoadContext& context);

}  // namespace glint
