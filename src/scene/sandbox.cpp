#include "scene/sandbox.h"

#include <filesystem>

namespace fs = std::filesystem;

namespace glint {

std::string sandboxRoot(const std::string& dir) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(dir.empty() ? "." : dir), ec);
  return ec ? fs::absolute(dir).lexically_normal().string() : p.string();
}

bool insideSandbox(const std::string& root, const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path), ec);  // follows links that exist
  if (ec) return false;
  fs::path r(root);
  auto [rootEnd, pathIt] = std::mismatch(r.begin(), r.end(), p.begin(), p.end());
  return rootEnd == r.end();
}

}  // namespace glint
