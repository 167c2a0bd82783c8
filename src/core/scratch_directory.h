// A directory of one's own under the temporary directory, for the benchmarks and fuzzers that
// write files: made exclusively by mkdtemp (a fixed or guessable name could be planted, e.g. as a
// symlink to somewhere else) and removed, with what it holds, when this goes. Glint's own
// outputs go through core/output_file instead.
#pragma once
#include <stdlib.h>

#include <cerrno>
#include <filesystem>
#include <string>
#include <system_error>

namespace glint {

class ScratchDirectory {
 public:
  // `prefix`: the name's start, as "glint-bench-exr-write"; six random characters follow it.
  explicit ScratchDirectory(const std::string& prefix) : path_((std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string()) {
    if (!mkdtemp(path_.data())) throw std::system_error(errno, std::generic_category(), "mkdtemp " + path_);
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace glint
