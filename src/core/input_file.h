// Every file Glint reads — scene files, glTF files and the buffers and images they name, texture
// and environment images, images to compare, cached light maps — is opened once and read through
// that one descriptor, so what was checked is what is read:
//  - it must be a regular file, checked on the opened descriptor: a FIFO, a device (/dev/zero,
//    /dev/urandom), a socket or a directory is refused with its kind named, instead of hanging;
//  - under --sandbox it is opened beneath the sandbox folder's descriptor with openat2's
//    RESOLVE_BENEATH, so the kernel refuses "..", absolute paths and symbolic links that leave the
//    folder in the same step as the open: a link swapped between a check and the open cannot let
//    an outside file in. Where openat2 is missing, the opened descriptor's real path
//    (/proc/self/fd) is checked against the folder instead, and the file refused if it is outside;
//  - its size is checked against a limit before anything is read.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/diagnostics.h"

namespace glint {

// What tells files apart: device and inode name the same file under any name or link; size and
// modification time tell a file rewritten in place (the caches of a compare sweep key on all four).
struct FileIdentity {
  std::string path;  // as it was named
  uint64_t device = 0, inode = 0, size = 0;
  int64_t mtimeNs = 0;
  bool sameFile(const FileIdentity& o) const { return device == o.device && inode == o.inode; }
};

// --sandbox: the folder every input must stay beneath, opened once (its descriptor is the root the
// kernel resolves every later path against). Not copyable: it owns the descriptor.
class Sandbox {
 public:
  // Throws InputError when `dir` cannot be opened as a folder.
  explicit Sandbox(const std::string& dir);
  ~Sandbox();
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  const std::string& dir() const { return dir_; }              // as given (messages)
  const std::string& canonical() const { return canonical_; }  // resolved (cache keys)
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  std::string dir_, canonical_;
};

// Why an input could not be opened (for callers that treat some failures as warnings: a glTF's
// missing image leaves its material untextured, a FIFO or a sandbox escape is still an error).
enum class OpenFailure { None, NotFound, OutsideSandbox, NotRegularFile, Other };

class InputFile {
 public:
  // As open(), but reports a failure instead of throwing: `message` says what is wrong.
  static InputFile tryOpen(const std::string& path, const Sandbox* sandbox, OpenFailure& failure, std::string& message);
  bool isOpen() const { return fd_ >= 0; }
  // Opens `path` for reading (relative paths from the working directory; with a sandbox, the path
  // must lie beneath its folder). Throws InputError at `where` naming the path and what is wrong:
  // missing, unreadable, not a regular file (and what it is), or outside the sandbox.
  static InputFile open(const std::string& path, const Sandbox* sandbox, const SourceLocation& where);
  InputFile(InputFile&& o) noexcept;
  InputFile& operator=(InputFile&& o) noexcept;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  ~InputFile();

  const FileIdentity& identity() const { return id_; }
  const std::string& path() const { return id_.path; }
  uint64_t size() const { return id_.size; }
  int fd() const { return fd_; }
  // A name that opens this very file again (/proc/self/fd/N), for a library that reads only by name.
  std::string procPath() const;

  // The whole file, read through the descriptor. A file larger than `maxBytes` is refused before
  // anything is read (and one that grows past it while read, too): InputError at `where`.
  std::vector<unsigned char> readAll(uint64_t maxBytes, const SourceLocation& where) const;

 private:
  InputFile() = default;
  int fd_ = -1;
  FileIdentity id_;
};

// "a FIFO (named pipe)", "a character device", … for a st_mode that is not a regular file.
std::string fileKindName(unsigned mode);

}  // namespace glint
