#include "texture/environment_layout.h"

#include <fmt/format.h>

#include <cstring>

namespace glint {

bool layoutFromShape(int w, int h, EnvLayout& layout, bool& sideBySideCube) {
  sideBySideCube = false;
  if (int64_t(w) == 2 * int64_t(h)) layout = EnvLayout::LatLong;
  else if (int64_t(h) == 6 * int64_t(w)) layout = EnvLayout::Cube;
  else if (int64_t(w) == 6 * int64_t(h)) layout = EnvLayout::Cube, sideBySideCube = true;
  else if (environmentShapeProblem(EnvLayout::Healpix, w, h).empty()) layout = EnvLayout::Healpix;
  else if (w == h) layout = EnvLayout::Sphere;
  else return false;
  return true;
}

ResolvedLayout resolveEnvironmentLayout(const TextureImage& image, const std::string& stated, const std::string& path, const SourceLocation& where) {
  const int w = image.width(), h = image.height();
  const std::string& declared = image.declaredLayout();
  ResolvedLayout r;
  auto fits = [&](EnvLayout l, const std::string& who) {
    if (l == EnvLayout::Cube && int64_t(w) == 6 * int64_t(h)) { r.sideBySideCube = true; return; }
    if (const std::string want = environmentShapeProblem(l, w, h); !want.empty())
      throw InputError(where, fmt::format("environment \"{}\" is {}×{}, but {} a {} map, which is {}{}", path, w, h, who, layoutName(l), want,
                                          l == EnvLayout::Cube ? " (or six faces side by side, 6:1)" : ""));
  };
  if (!stated.empty()) {
    r.layout = layoutFromName(stated);
    if (!declared.empty() && declared != stated)
      throw InputError(where, fmt::format("environment \"{}\" declares itself a {} map (its envmap attribute), but the layout given is {}: "
                                          "leave the layout out to use the file's, or correct it", path, declared, stated));
    fits(r.layout, "the layout given is");
    r.how = "stated";
    return r;
  }
  if (!declared.empty()) {
    r.layout = layoutFromName(declared);
    fits(r.layout, "its envmap attribute says it is");
    r.how = "declared by the file";
    return r;
  }
  if (!layoutFromShape(w, h, r.layout, r.sideBySideCube))
    throw InputError(where, fmt::format("environment \"{}\" is {}×{} and declares no layout, and that shape is none of latlong (2:1), cube (1:6 "
                                        "or 6:1), healpix (1:12, N_side a power of two) or sphere (1:1): give its layout", path, w, h));
  r.how = fmt::format("from its {}×{} shape", w, h);
  return r;
}

std::shared_ptr<const TextureImage> verticalCubeFrom(const TextureImage& side) {
  const MipLevel& l = side.level(0);
  const int face = l.height, channels = side.channels();
  const size_t texel = texelBytes(side.format());
  const size_t faceRow = size_t(face) * size_t(channels) * texel;
  std::vector<uint8_t> bytes(l.bytes.size());
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < face; ++y)
      std::memcpy(&bytes[(size_t(f) * size_t(face) + size_t(y)) * faceRow], &l.bytes[(size_t(y) * 6 + size_t(f)) * faceRow], faceRow);
  auto out = std::make_shared<TextureImage>(side.name(), face, 6 * face, channels, side.format(), side.colorSpace(), std::move(bytes));
  out->setDeclaredLayout("cube");
  return out;
}

}  // namespace glint
