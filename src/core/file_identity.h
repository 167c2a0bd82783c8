// What tells a file's contents apart for the caches a compare sweep keeps (decoded images, loaded
// glTF models): its resolved path, size and modification time. A file rewritten between two loads
// differs in one of them (or both) and is read again.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

namespace glint {

struct FileIdentity {
  std::string path;  // weakly canonical where it resolves, else as given
  uintmax_t size = 0;
  long long mtime = 0;  // ticks of the file clock
};

// Nothing when the file cannot be inspected: callers then load without caching, and the loader
// reports why the file cannot be read.
std::optional<FileIdentity> fileIdentity(const std::string& path);

}  // namespace glint
