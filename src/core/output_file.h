// Every file Glint writes (EXR, PNG and other images, JSON, CSV, HTML, light-map cache files)
// goes through writeFileAtomically:
//  - the temporary is created exclusively in the target's folder under a random name
//    (".NAME.glint-tmp-RANDOM.EXT", O_CREAT | O_EXCL | O_NOFOLLOW): a file or symbolic link planted
//    at a predictable name is never followed, truncated or reused;
//  - every write is checked (a full disk, a file-size limit, an I/O error), the data is flushed to
//    the disk (fdatasync) and the descriptor closed with its error checked;
//  - only then is the temporary renamed over the target, so the target is either the old file or
//    the complete new one, never a truncated mix; on any failure the temporary is removed and
//    RenderError thrown, and the old file is left as it was;
//  - while it exists, the temporary is registered for removal on SIGINT, SIGTERM and SIGHUP.
#pragma once
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "core/input_file.h"

namespace glint {

class OutputFile {
 public:
  // Appends bytes; throws RenderError naming the target on a failed write.
  void write(const void* data, size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  // Positioned writes and reads, for image writers that seek back (OpenEXR's offset table): a failed
  // write is recorded, not thrown (the image libraries do not all check what their streams return);
  // writeFileAtomically checks the record when the writer is done. Safe from several threads.
  size_t writeAt(const void* data, size_t size, int64_t offset);
  size_t readAt(void* data, size_t size, int64_t offset) const;
  int64_t size() const;  // the end of what has been written
  const std::string& target() const { return target_; }
  // A name that opens the temporary itself again (/proc/self/fd/N), for writers that take only names.
  std::string procPath() const;

  OutputFile(int fd, std::string target) : fd_(fd), target_(std::move(target)) {}
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  // The first write error (errno text), empty if none.
  std::string error() const;

 private:
  void fail(int e);
  int fd_;
  std::string target_;
  mutable std::mutex mutex_;
  std::string failure_;
  int64_t end_ = 0;
};

// Writes `path` through `write` as described above. Throws RenderError on failure.
void writeFileAtomically(const std::string& path, const std::function<void(OutputFile&)>& write);

// A whole text file (JSON, CSV, HTML), atomically.
void writeTextFile(const std::string& path, std::string_view text);

// A file a command is about to write, and what it is ("the output (-o)", "the preview (--preview)").
struct PlannedOutput {
  std::string path;
  std::string what;
};
// Refuses (InputError, exit 2) an output that is the same file as one of the inputs — by device
// and inode, so a hard link, a symbolic link or another spelling of the path counts — or the same
// file or path as another output. Called before the work starts, so nothing is lost.
void refuseOutputsOverInputs(const std::vector<PlannedOutput>& outputs, const std::vector<FileIdentity>& inputs);

}  // namespace glint
