// The view of 8-bit outputs: scene-linear radiance → an exposure in stops → an OpenColorIO
// display view of Glint's own config (film/glint.ocio, embedded at build time): Standard (the sRGB
// curve, clipped) or Filmic (ACES 1.0 SDR-video, OpenColorIO's built-in output transform). No
// curve is written here; OpenColorIO applies them. The Standard view's 8-bit codes are read from
// a table of that curve's steps, which OpenColorIO's own values define (applyToBytes), baked into
// the build (film/standard_view_steps.inc) so that a preview need not parse the config.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "scene/scene.h"

namespace glint {

class ViewTransform {
 public:
  ViewTransform(DisplayView view, float exposureStops);
  ~ViewTransform();
  ViewTransform(const ViewTransform&) = delete;
  ViewTransform& operator=(const ViewTransform&) = delete;
  // Interleaved RGB in place: linear radiance in, display-encoded [0, 1] out (non-finite values
  // become 0 first; exposed values are capped at 2^60, far past where both views saturate). Safe to
  // call from several threads at once.
  void apply(float* rgb, size_t pixels) const;
  // apply()'s values as 8-bit codes, rounded as OpenImageIO converts float to uint8 (×255, +0.5,
  // truncated), into `out` (3 per pixel); `rgb` is left as it is. `scratch` is the caller's, one per
  // thread. The bytes are those of apply() then the rounding, for every input (tests check it).
  void applyToBytes(const float* rgb, size_t pixels, std::vector<float>& scratch, unsigned char* out) const;
  // Whether applyToBytes reads its codes from the table of the curve's steps (the Standard view,
  // when its steps fit the table) rather than through OpenColorIO: the same bytes, faster.
  bool codesFromSteps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The Standard view's 255 steps, found through OpenColorIO: for c = 1…255, the least bits of an
// exposed grey value whose code (apply()'s value, rounded as applyToBytes rounds) is ≥ c. A preview
// reads them from the table baked from this function (scripts/bake-view-steps), which spares it
// the config's parse, the processor and 31 bisection batches (3.5 ms of a 20 ms 4K preview); a
// test checks that the table is this function's result.
std::array<uint32_t, 255> standardViewStepsFromOpenColorIO();
std::span<const uint32_t, 255> bakedStandardViewSteps();
const char* openColorIoVersion();  // the library's, as it reports it (loads the colour module)
// Whether the colour module (OpenColorIO, colorio/view_processor.h) has been loaded in this process.
bool colorModuleLoaded();

}  // namespace glint
