// The code that needs OpenImageIO (reading textures and images, writing PNG/JPEG/TIFF/HDR, merging
// tiles) lives in a module, libglint_imageio.so, loaded the first time one of its functions is
// called. Debian's OpenImageIO links about 260 libraries (GDAL, DCMTK, OpenCV, FFmpeg, …): loading
// them cost 0.52 s at every process start on the project's machine, more than a 4K frame, so a
// render that reads no image file and writes EXR (OpenEXR itself, film/exr_writer) never loads it
// (docs/PERFORMANCE.md, "The render a user runs").
//
// It is one of Glint's modules (core/code_module.h): found next to the executable, then in the
// build tree, and loaded only if no other user could have put it there. Its functions are looked
// up by their extern "C" names (src/imageio/, one file per stage it serves).
#pragma once
#include <string>
#include <utility>

namespace glint {

// The address of `name` in the module (loaded on the first call, once per process); throws
// RenderError naming the module and dlerror() if it cannot be loaded or has no such function.
void* imageModuleFunction(const char* name);

// Whether the module has been loaded in this process (tests: a plain render must not load it).
bool imageModuleLoaded();

// Calls the module's function `name` of type F with `args`.
template <typename F, typename... Args>
decltype(auto) callImageModule(const char* name, Args&&... args) {
  return reinterpret_cast<F*>(imageModuleFunction(name))(std::forward<Args>(args)...);
}

}  // namespace glint
