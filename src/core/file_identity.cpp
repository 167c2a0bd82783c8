#include "core/file_identity.h"

#include <filesystem>

namespace glint {

std::optional<FileIdentity> fileIdentity(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  FileIdentity id;
  id.path = ec ? path : canonical.string();
  id.size = fs::file_size(id.path, ec);
  if (ec) return std::nullopt;
  id.mtime = fs::last_write_time(id.path, ec).time_since_epoch().count();
  if (ec) return std::nullopt;
  return id;
}

}  // namespace glint
