#include "core/image_module.h"

#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

#include "core/diagnostics.h"

namespace glint {
namespace {

constexpr const char* kModuleName = "libglint_imageio.so";

std::string executableFolder() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::vector<std::string> candidatePaths() {
  std::vector<std::string> paths;
  if (const std::string dir = executableFolder(); !dir.empty()) paths.push_back(dir + "/" + kModuleName);
#ifdef GLINT_IMAGEIO_BUILD_PATH
  paths.push_back(GLINT_IMAGEIO_BUILD_PATH);
#endif
  return paths;
}

// Why the file at `path` may have been put there by another user (empty if it cannot have been):
// the file and every folder above it must be owned by this user or root and writable by nobody
// else. A folder writable by others is allowed only if it is sticky (like /tmp: others cannot
// rename or remove what is ours), and group write only for this user's own group. Checked for the
// path as given and as resolved, so neither a planted symlink nor a planted folder passes. Why:
// the build-tree path is compiled in; if that tree is deleted, anyone who can create its folders
// (a build in /tmp) could plant a module that every later `glint` would load and run.
std::string untrustedBecause(const std::filesystem::path& path) {
  const uid_t me = geteuid();
  const gid_t myGroup = getegid();
  auto judge = [&](const std::filesystem::path& p, bool isFile) -> std::string {
    struct stat st {};
    if (lstat(p.c_str(), &st) != 0) return p.string() + " cannot be examined";
    if (st.st_uid != me && st.st_uid != 0) return p.string() + " belongs to another user (uid " + std::to_string(st.st_uid) + ")";
    if (S_ISLNK(st.st_mode)) return {};  // a link's own mode means nothing; its folder and target are judged
    const bool sticky = !isFile && (st.st_mode & S_ISVTX);
    if ((st.st_mode & S_IWOTH) && !sticky) return p.string() + " is writable by every user";
    if ((st.st_mode & S_IWGRP) && st.st_gid != myGroup && !sticky) return p.string() + " is writable by group " + std::to_string(st.st_gid);
    return {};
  };
  std::error_code ec;
  const std::filesystem::path resolved = std::filesystem::canonical(path, ec);
  if (ec) return path.string() + " cannot be resolved: " + ec.message();
  for (const std::filesystem::path& p : {std::filesystem::absolute(path, ec), resolved}) {
    if (std::string why = judge(p, true); !why.empty()) return why;
    for (std::filesystem::path dir = p.parent_path();; dir = dir.parent_path()) {
      if (std::string why = judge(dir, false); !why.empty()) return why;
      if (dir == dir.root_path()) break;
    }
  }
  return {};
}

struct Module {
  void* handle = nullptr;
  std::string failure;
};

// Loaded once; a failure is kept and reported by every call (dlopen is not retried).
const Module& module() {
  static const Module m = [] {
    Module r;
    for (const std::string& path : candidatePaths()) {
      if (access(path.c_str(), F_OK) != 0) continue;
      // The first module found is the only one tried: falling back to another would let whoever
      // can block the first choose which one runs.
      if (std::string why = untrustedBecause(path); !why.empty()) {
        r.failure = "refused " + path + ": " + why + " (another user could have put it there)";
        return r;
      }
      // RTLD_NOW: a missing symbol is reported here, not as a crash in the middle of a write.
      r.handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (r.handle) return r;
      r.failure = dlerror();
      return r;
    }
    r.failure = std::string("not found next to the executable") +
#ifdef GLINT_IMAGEIO_BUILD_PATH
                " or at " GLINT_IMAGEIO_BUILD_PATH;
#else
                "";
#endif
    return r;
  }();
  return m;
}

}  // namespace

void* imageModuleFunction(const char* name) {
  const Module& m = module();
  if (!m.handle) throw RenderError(std::string("cannot load Glint's image module ") + kModuleName + " (it reads and writes image files through OpenImageIO): " + m.failure);
  void* f = dlsym(m.handle, name);
  if (!f) throw RenderError(std::string("Glint's image module ") + kModuleName + " has no function " + name + ": it is from another build");
  return f;
}

bool imageModuleLoaded() {
  for (const std::string& path : candidatePaths())
    if (void* h = dlopen(path.c_str(), RTLD_NOLOAD | RTLD_LAZY)) {  // finds it only if it is loaded
      dlclose(h);
      return true;
    }
  return false;
}

}  // namespace glint
