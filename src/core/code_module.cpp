#include "core/code_module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <mutex>
#include <vector>

#include "core/diagnostics.h"
#include "core/trusted_path.h"

namespace glint {
namespace {

std::string executableFolder() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::vector<std::string> candidatePaths(const CodeModule& module) {
  std::vector<std::string> paths;
  if (const std::string dir = executableFolder(); !dir.empty()) paths.push_back(dir + "/" + module.fileName);
  if (module.buildPath) paths.emplace_back(module.buildPath);
  return paths;
}

struct Loaded {
  void* handle = nullptr;
  std::string failure;
};

Loaded load(const CodeModule& module) {
  Loaded r;
  for (const std::string& path : candidatePaths(module)) {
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
  r.failure = std::string("not found next to the executable") + (module.buildPath ? std::string(" or at ") + module.buildPath : std::string());
  return r;
}

// Each module is loaded once; a failure is kept and reported by every call (dlopen is not retried).
const Loaded& loaded(const CodeModule& module) {
  static std::mutex mutex;
  static std::map<std::string, Loaded> modules;  // by file name; never erased, so references stay valid
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = modules.find(module.fileName);
  if (it == modules.end()) it = modules.emplace(module.fileName, load(module)).first;
  return it->second;
}

}  // namespace

void* codeModuleFunction(const CodeModule& module, const char* name) {
  const Loaded& m = loaded(module);
  if (!m.handle) throw RenderError(std::string("cannot load Glint's ") + module.name + " " + module.fileName + " (" + module.purpose + "): " + m.failure);
  void* f = dlsym(m.handle, name);
  if (!f) throw RenderError(std::string("Glint's ") + module.name + " " + module.fileName + " has no function " + name + ": it is from another build");
  return f;
}

bool codeModuleLoaded(const CodeModule& module) {
  for (const std::string& path : candidatePaths(module))
    if (void* h = dlopen(path.c_str(), RTLD_NOLOAD | RTLD_LAZY)) {  // finds it only if it is loaded
      dlclose(h);
      return true;
    }
  return false;
}

}  // namespace glint
