#include "core/input_file.h"

#include <algorithm>

#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

namespace glint {
namespace fs = std::filesystem;

namespace {

// O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused right after, by fstat);
// O_NOCTTY: opening a terminal must not make it the controlling one.
constexpr int kOpenFlags = O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK;

std::string errnoText(int e) { return std::strerror(e); }

// `path` relative to the sandbox folder, lexically (no file is touched): empty when it is not
// beneath it. The kernel still decides what the components resolve to.
std::string relativeToSandbox(const std::string& path, const Sandbox& sandbox) {
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec).lexically_normal();
  const fs::path root = fs::absolute(sandbox.dir(), ec).lexically_normal();
  if (ec) return {};
  const fs::path rel = p.lexically_relative(root);
  if (rel.empty() || rel.is_absolute() || *rel.begin() == "..") return {};
  return rel.string();
}

// The real path of an open descriptor, from /proc; empty when /proc cannot tell.
std::string realPathOf(int fd) {
  char buf[4096];
  const std::string link = "/proc/self/fd/" + std::to_string(fd);
  const ssize_t n = readlink(link.c_str(), buf, sizeof buf - 1);
  if (n <= 0) return {};
  return std::string(buf, size_t(n));
}

// Opens `rel` beneath the sandbox's descriptor. openat2 with RESOLVE_BENEATH is atomic; without it
// (kernels before 5.6, seccomp filters that refuse it) the opened file's real path is checked.
// Returns the descriptor or −1 with errno (EXDEV: it would leave the folder).
int openBeneath(const Sandbox& sandbox, const std::string& rel) {
  open_how how{};
  how.flags = kOpenFlags;
  how.resolve = RESOLVE_BENEATH | RESOLVE_NO_MAGICLINKS;
  const long r = syscall(SYS_openat2, sandbox.fd(), rel.c_str(), &how, sizeof how);
  if (r >= 0) return int(r);
  if (errno != ENOSYS && errno != EPERM && errno != E2BIG) return -1;
  const int fd = openat(sandbox.fd(), rel.c_str(), kOpenFlags);
  if (fd < 0) return -1;
  const std::string real = realPathOf(fd), root = sandbox.canonical();
  if (real.size() > root.size() && real.compare(0, root.size(), root) == 0 && (root == "/" || real[root.size()] == '/')) return fd;
  close(fd);
  errno = EXDEV;  // outside, or /proc could not say where it is: refused either way
  return -1;
}

}  // namespace

std::string fileKindName(unsigned mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

Sandbox::Sandbox(const std::string& dir) : dir_(dir.empty() ? "." : dir) {
  fd_ = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) throw InputError(fmt::format("--sandbox: cannot open the folder {}: {}", dir_, errnoText(errno)));
  std::error_code ec;
  canonical_ = fs::canonical(dir_, ec).string();
  if (ec) canonical_ = fs::absolute(dir_, ec).lexically_normal().string();
}

Sandbox::~Sandbox() {
  if (fd_ >= 0) close(fd_);
}

namespace {
// A path written with Windows' separators (textures\wood.png) names one file whose name has a
// backslash in it: say so, and whether the path with / exists (not under --sandbox, where
// looking outside the folder is what is refused).
std::string backslashHint(const std::string& path, const Sandbox* sandbox) {
  if (path.find('\\') == std::string::npos) return "";
  std::string slashed = path;
  std::replace(slashed.begin(), slashed.end(), '\\', '/');
  struct stat st {};
  if (!sandbox && ::stat(slashed.c_str(), &st) == 0)
    return fmt::format(" (paths are separated by /, not \\: \"{}\" exists)", slashed);
  return " (paths are separated by /, not \\)";
}
}  // namespace

InputFile InputFile::tryOpen(const std::string& path, const Sandbox* sandbox, OpenFailure& failure, std::string& message) {
  InputFile f;
  f.id_.path = path;
  failure = OpenFailure::None;
  auto refuse = [&](OpenFailure why, std::string text) {
    if (f.fd_ >= 0) close(f.fd_);
    f.fd_ = -1;
    failure = why;
    message = std::move(text);
    return std::move(f);
  };
  if (path.empty()) return refuse(OpenFailure::NotFound, "expected a file path, found an empty string");
  if (sandbox) {
    const std::string rel = relativeToSandbox(path, *sandbox);
    f.fd_ = rel.empty() ? (errno = EXDEV, -1) : openBeneath(*sandbox, rel);
  } else {
    f.fd_ = ::open(path.c_str(), kOpenFlags);
  }
  if (f.fd_ < 0) {
    const int e = errno;
    if (e == EXDEV || e == ELOOP)
      return refuse(OpenFailure::OutsideSandbox,
                    fmt::format("--sandbox: \"{}\" leaves the scene's folder {} (through \"..\", an absolute path or a symbolic link)", path,
                                sandbox ? sandbox->dir() : std::string()));
    if (e == ENOENT || e == ENOTDIR) return refuse(OpenFailure::NotFound, fmt::format("file not found: {}{}", path, backslashHint(path, sandbox)));
    return refuse(OpenFailure::Other, fmt::format("cannot open {}: {}", path, errnoText(e)));
  }
  struct stat st {};
  if (fstat(f.fd_, &st) != 0) return refuse(OpenFailure::Other, fmt::format("cannot inspect {}: {}", path, errnoText(errno)));
  if (!S_ISREG(st.st_mode))
    return refuse(OpenFailure::NotRegularFile, fmt::format("{} is {}; Glint reads only regular files", path, fileKindName(st.st_mode)));
  f.id_.device = uint64_t(st.st_dev);
  f.id_.inode = uint64_t(st.st_ino);
  f.id_.size = uint64_t(st.st_size);
  f.id_.mtimeNs = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return f;
}

InputFile InputFile::open(const std::string& path, const Sandbox* sandbox, const SourceLocation& where) {
  OpenFailure failure;
  std::string message;
  InputFile f = tryOpen(path, sandbox, failure, message);
  if (failure != OpenFailure::None) throw InputError(where, message);
  return f;
}

InputFile::InputFile(InputFile&& o) noexcept : fd_(o.fd_), id_(std::move(o.id_)) { o.fd_ = -1; }

InputFile& InputFile::operator=(InputFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) close(fd_);
    fd_ = o.fd_;
    id_ = std::move(o.id_);
    o.fd_ = -1;
  }
  return *this;
}

InputFile::~InputFile() {
  if (fd_ >= 0) close(fd_);
}

std::string InputFile::procPath() const { return "/proc/self/fd/" + std::to_string(fd_); }

std::vector<unsigned char> InputFile::readAll(uint64_t maxBytes, const SourceLocation& where) const {
  auto tooLarge = [&](uint64_t bytes) {
    return InputError(where, fmt::format("{} is {} bytes, more than the {} bytes Glint reads for it (--max-memory)", path(), bytes, maxBytes));
  };
  if (id_.size > maxBytes) throw tooLarge(id_.size);
  std::vector<unsigned char> out(size_t(id_.size));
  size_t got = 0;
  for (;;) {
    if (got == out.size()) {  // the size from fstat is read; more means the file grew meanwhile
      unsigned char probe;
      const ssize_t n = pread(fd_, &probe, 1, off_t(got));
      if (n == 0) break;
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw InputError(where, fmt::format("cannot read {}: {}", path(), errnoText(errno)));
      if (got >= maxBytes) throw tooLarge(got + 1);
      out.resize(std::min<uint64_t>(std::max<uint64_t>(2 * out.size(), 4096), maxBytes));
      continue;
    }
    const ssize_t n = pread(fd_, out.data() + got, out.size() - got, off_t(got));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(where, fmt::format("cannot read {}: {}", path(), errnoText(errno)));
    if (n == 0) break;
    got += size_t(n);
  }
  out.resize(got);
  return out;
}

}  // namespace glint
