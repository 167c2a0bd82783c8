#include "core/image_module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

#include "core/diagnostics.h"
#include "core/trusted_path.h"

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
      // can block the first choose which one runs. It must be this user's or root's
      // (core/trusted_path.h): the build tree's path is compiled in, so if that tree is deleted,
      // anyone who can create its folders (a build in /tmp) could plant a module that every later
      // `glint` would load and run.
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
