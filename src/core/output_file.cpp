#include "core/output_file.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>

#include <fmt/format.h>

#include "core/diagnostics.h"
#include "core/interrupt.h"

namespace glint {
namespace fs = std::filesystem;

// Writes go straight to the descriptor with pwrite, each one checked; the first failure is kept.
void OutputFile::fail(int e) {
  std::lock_guard lock(mutex_);
  if (failure_.empty()) failure_ = std::strerror(e);
}

size_t OutputFile::writeAt(const void* data, size_t size, int64_t offset) {
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd_, static_cast<const char*>(data) + done, size - done, off_t(offset) + off_t(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      fail(n < 0 ? errno : ENOSPC);
      break;
    }
    done += size_t(n);
  }
  std::lock_guard lock(mutex_);
  end_ = std::max(end_, offset + int64_t(done));
  return done;
}

size_t OutputFile::readAt(void* data, size_t size, int64_t offset) const {
  const ssize_t n = ::pread(fd_, data, size, off_t(offset));
  return n > 0 ? size_t(n) : 0;
}

int64_t OutputFile::size() const {
  std::lock_guard lock(mutex_);
  return end_;
}

void OutputFile::write(const void* data, size_t size) {
  if (writeAt(data, size, this->size()) != size) throw RenderError(fmt::format("cannot write {}: {}", target_, error()));
}

std::string OutputFile::procPath() const { return "/proc/self/fd/" + std::to_string(fd_); }

std::string OutputFile::error() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

namespace {

// 16 hex digits from the kernel's random source; a clock-and-counter mix if that is unavailable
// (O_EXCL keeps even a guessable name safe; randomness only keeps others from squatting it).
std::string randomSuffix() {
  uint64_t r = 0;
  if (getrandom(&r, sizeof r, GRND_NONBLOCK) != ssize_t(sizeof r)) {
    static std::atomic<uint64_t> counter{0};
    r = uint64_t(getpid()) * 0x9E3779B97F4A7C15ull ^ uint64_t(std::chrono::steady_clock::now().time_since_epoch().count()) ^ ++counter;
  }
  return fmt::format("{:016x}", r);
}

// Creates the temporary exclusively; returns its descriptor and fills `tmp`.
int createTemporary(const fs::path& target, std::string& tmp) {
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  for (int attempt = 0; attempt < 64; ++attempt) {
    std::string name = ".";  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "." + string
    name += target.stem().string();
    name += ".glint-tmp-";
    name += randomSuffix();
    name += target.extension().string();
    tmp = (dir / name).string();
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    if (errno != EEXIST) throw RenderError(fmt::format("cannot create a temporary file in {} for {}: {}", dir.string(), target.string(), std::strerror(errno)));
  }
  throw RenderError(fmt::format("cannot create a temporary file in {} for {}: every name tried exists", dir.string(), target.string()));
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::function<void(OutputFile&)>& write) {
  std::string tmp;
  const int fd = createTemporary(fs::path(path), tmp);
  const int slot = registerTemporaryFile(tmp);  // removed if the process is interrupted while writing
  auto discard = [&] {
    unlink(tmp.c_str());
    unregisterTemporaryFile(slot);
  };
  try {
    // A replaced regular file keeps its permission bits (the new one is created 0666 & ~umask).
    struct stat old {};
    if (lstat(path.c_str(), &old) == 0 && S_ISREG(old.st_mode)) (void)fchmod(fd, old.st_mode & 07777);
    {
      OutputFile out(fd, path);
      write(out);
      if (!out.error().empty()) throw RenderError(fmt::format("cannot write {}: {}", path, out.error()));
    }
    if (fdatasync(fd) != 0 && errno != EINVAL && errno != EROFS)  // EINVAL: a file system without sync (nothing to wait for)
      throw RenderError(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
  } catch (...) {
    close(fd);
    discard();
    throw;
  }
  if (close(fd) != 0) {
    const int e = errno;
    discard();
    throw RenderError(fmt::format("cannot write {}: {}", path, std::strerror(e)));
  }
  if (rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    discard();
    throw RenderError(fmt::format("cannot move the finished {} to {}: {}", tmp, path, std::strerror(e)));
  }
  unregisterTemporaryFile(slot);
}

void refuseOutputsOverInputs(const std::vector<PlannedOutput>& outputs, const std::vector<FileIdentity>& inputs) {
  struct Seen {
    const PlannedOutput* output;
    std::string canonical;
    bool exists;
    uint64_t device, inode;
  };
  std::vector<Seen> seen;
  for (const PlannedOutput& o : outputs) {
    if (o.path.empty()) continue;
    struct stat st {};
    const bool exists = ::stat(o.path.c_str(), &st) == 0;  // follows links: a link to an input is that input
    if (exists)
      for (const FileIdentity& in : inputs)
        if (in.device == uint64_t(st.st_dev) && in.inode == uint64_t(st.st_ino))
          throw InputError(fmt::format("{} {} is the same file as the input {}; Glint never writes over an input: choose another name", o.what, o.path, in.path));
    std::error_code ec;
    std::string canonical = fs::weakly_canonical(fs::absolute(o.path, ec), ec).string();
    for (const Seen& s : seen)
      if (s.canonical == canonical || (exists && s.exists && s.device == uint64_t(st.st_dev) && s.inode == uint64_t(st.st_ino)))
        throw InputError(fmt::format("{} {} is the same file as {} {}: choose another name for one of them", o.what, o.path, s.output->what, s.output->path));
    seen.push_back({&o, canonical, exists, uint64_t(st.st_dev), uint64_t(st.st_ino)});
  }
}

void writeTextFile(const std::string& path, std::string_view text) {
  writeFileAtomically(path, [&](OutputFile& out) { out.write(text); });
}

}  // namespace glint
