// Which layout an environment image is in (docs/ENVMAPS.md): what the scene or the command line
// states, else what the file declares (OpenEXR's envmap attribute, or the glint:envmap attribute
// that `glint envmap convert` writes), else what its shape says — lat-long 2:1, cube 1:6 (six faces
// stacked vertically, OpenEXR's layout) or 6:1 (side by side, restacked on load), HEALPix 1:12 with
// N_side a power of two, sphere map 1:1. A stated layout that contradicts the file's attribute or
// its shape is an error naming both; so is an image nothing tells the layout of.
#pragma once
#include <memory>
#include <string>

#include "core/diagnostics.h"
#include "texture/environment.h"

namespace glint {

struct ResolvedLayout {
  EnvLayout layout = EnvLayout::LatLong;
  bool sideBySideCube = false;  // a 6:1 cube map: restack it (verticalCubeFrom) before looking it up
  std::string how;              // "stated", "declared by the file", "from its 2:1 shape", … (messages, --stats)
};

// `stated` is "" when no layout was given. Throws InputError at `where`, naming `path`.
ResolvedLayout resolveEnvironmentLayout(const TextureImage& image, const std::string& stated, const std::string& path, const SourceLocation& where);

// The layout a w × h image's shape suggests, if it suggests one.
bool layoutFromShape(int width, int height, EnvLayout& layout, bool& sideBySideCube);

// A 6:1 strip of cube faces (+X −X +Y −Y +Z −Z from left to right) as the 1:6 stack the lookups read.
std::shared_ptr<const TextureImage> verticalCubeFrom(const TextureImage& sideBySide);


}  // namespace glint
