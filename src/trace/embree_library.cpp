#include "trace/embree_library.h"

#include <dlfcn.h>

#include <string>

#include "core/diagnostics.h"

namespace glint {
namespace {

#define GLINT_STRINGIFY_(x) #x
#define GLINT_STRINGIFY(x) GLINT_STRINGIFY_(x)
// The soname of the Embree the headers are from: libembree3.so.3 for Embree 3.
constexpr const char* kEmbreeSoname = "libembree" GLINT_STRINGIFY(RTC_VERSION_MAJOR) ".so." GLINT_STRINGIFY(RTC_VERSION_MAJOR);

struct Loaded {
  EmbreeLibrary functions;
  std::string failure;  // empty when every function was found
};

// Found by soname through the loader's ordinary search, as a linked library would be. RTLD_NOW:
// a missing symbol is reported here, not in the middle of a render.
Loaded load() {
  Loaded r;
  void* handle = dlopen(kEmbreeSoname, RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    r.failure = why ? why : "dlopen failed";
    return r;
  }
#define GLINT_EMBREE_LOOKUP(name)                                                                         \
  r.functions.name = reinterpret_cast<decltype(&::name)>(dlsym(handle, #name));                           \
  if (!r.functions.name) r.failure = std::string("it has no function ") + #name + " (another version of Embree?)";
  GLINT_EMBREE_FUNCTIONS(GLINT_EMBREE_LOOKUP)
#undef GLINT_EMBREE_LOOKUP
  return r;  // the handle stays open until the process exits: the table points into it
}

const Loaded& loaded() {
  static const Loaded l = load();
  return l;
}

}  // namespace

const EmbreeLibrary& embreeLibrary() {
  const Loaded& l = loaded();
  if (!l.failure.empty()) throw RenderError(std::string("cannot load Embree (") + kEmbreeSoname + "), which ray-traced passes need: " + l.failure);
  return l.functions;
}

bool embreeLoaded() {
  void* h = dlopen(kEmbreeSoname, RTLD_NOLOAD | RTLD_LAZY);  // finds it only if it is loaded
  if (h) dlclose(h);
  return h != nullptr;
}

}  // namespace glint
