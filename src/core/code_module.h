// Glint's own modules: shared objects built with the program, holding the code that needs a large
// library, and loaded the first time one of their functions is called, so that a process that
// needs none of that library never loads it. Two exist: the image module (OpenImageIO,
// core/image_module.h) and the colour module (OpenColorIO, film/view_transform.h).
//
// A module is found next to the executable, then at its place in the build tree; the first one
// found is loaded only if no other user could have put it there (core/trusted_path.h, docs/SECURITY.md
// "The image module"), else refused with the reason. Its functions are looked up by their
// extern "C" names and called with Glint's own C++ types: it is built from this source tree with
// the same compiler.
#pragma once
#include <string>

namespace glint {

struct CodeModule {
  const char* name;       // for messages: "image module"
  const char* fileName;   // e.g. "libglint_imageio.so"
  const char* buildPath;  // where the build tree puts it (compiled in), or nullptr
  const char* purpose;    // for messages: "it reads and writes image files through OpenImageIO"
};

// The address of `name` in the module (loaded on the first call, once per process and module);
// throws RenderError naming the module, its purpose and the reason if it cannot be loaded or has
// no such function.
void* codeModuleFunction(const CodeModule& module, const char* name);

// codeModuleFunction's address as the function type F its header declares.
template <typename F>
F* codeModuleFunctionAs(const CodeModule& module, const char* name) {
  return reinterpret_cast<F*>(codeModuleFunction(module, name));
}

// Whether the module has been loaded in this process (--stats; tests: what a render must not load).
bool codeModuleLoaded(const CodeModule& module);

}  // namespace glint
