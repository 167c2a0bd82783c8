// A path's extension in lower case (".EXR" → ".exr"): how Glint chooses a reader or a writer.
#pragma once
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace glint {

inline std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace glint
