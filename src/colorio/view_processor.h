// The colour module, libglint_colorio.so (core/code_module.h): OpenColorIO's processors for the
// display views of Glint's config (film/glint.ocio, embedded in the module). film/view_transform
// loads it only when a preview needs OpenColorIO's values: the Filmic view, the float outputs, and
// the bisection that bakes the Standard view's steps. A Standard preview reads its codes from the
// baked table, and most renders write no preview, so linking OpenColorIO made every process load
// it and its libraries (yaml-cpp, expat, pystring) for nothing: ~2 ms and 90 page faults of each
// start on the project's VMs (docs/PERFORMANCE.md, stop 44).
#pragma once
#include <cstddef>
#include <string>

namespace glint::colorio {

struct Processor;  // an OpenColorIO CPU processor, owned by the module

// The module's functions, looked up by these names (extern "C" below).
using MakeProcessorFn = Processor*(const char* view, std::string* error);
using ApplyFn = void(const Processor* processor, float* rgb, size_t pixels);
using ReleaseFn = void(Processor* processor);
using VersionFn = const char*();
constexpr const char* kMakeProcessor = "glint_colorio_make_processor";
constexpr const char* kApply = "glint_colorio_apply";
constexpr const char* kRelease = "glint_colorio_release";
constexpr const char* kVersion = "glint_colorio_version";

}  // namespace glint::colorio

extern "C" {
// The CPU processor of the view `view` ("Standard" or "Filmic") of display sRGB from Linear
// Rec.709; nullptr with OpenColorIO's message in *error if the config or the view fails.
glint::colorio::Processor* glint_colorio_make_processor(const char* view, std::string* error);
// Interleaved RGB in place. Safe from several threads at once (OpenColorIO's CPU processors are).
void glint_colorio_apply(const glint::colorio::Processor* processor, float* rgb, size_t pixels);
void glint_colorio_release(glint::colorio::Processor* processor);
const char* glint_colorio_version();  // OpenColorIO's, as it reports it
}
