// Shared helpers for the test suite: paths, rendering a scene file, image comparison.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "scene/scene_parser.h"

namespace glint::test {

inline std::string sourcePath(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }
std::string outputPath(const std::string& name);  // under build/test-output, created on demand
std::vector<std::string> sceneFiles();           // scenes/*.json, sorted
// A copy of the source tree's file `rel` in the test-output folder `dir` (created), to modify.
std::string copyToOutput(const std::string& rel, const std::string& dir);

Scene sceneFromText(const std::string& json, const std::vector<std::string>& defines = {});

// The glint executable run as a user (or an attacker) runs it: `args` as given (no shell), its
// standard output and error together, under limits. `addressSpace` caps the virtual memory
// (RLIMIT_AS; an allocation past it fails, so an input that would need more ends in exit 1 — or
// in the exit 2 of a refusal, which is what the tests want; not applied under AddressSanitizer,
// whose shadow memory needs terabytes of address space: the Release run checks the limits); `fileSize` caps every file written
// (RLIMIT_FSIZE, with SIGXFSZ ignored: a write past it fails with EFBIG, like a full disk);
// `timeoutSeconds` kills a hang. `beforeExec` runs in the child (its pid is the glint process's).
struct GlintRun {
  int code = -1;      // exit code; −1 when killed by a signal
  int signal = 0;     // the signal that ended it, if any
  bool timedOut = false;
  std::string output;
};
struct GlintLimits {
  uint64_t addressSpace = 0, fileSize = 0;
  int timeoutSeconds = 120;
};
GlintRun runGlint(const std::vector<std::string>& args, const GlintLimits& limits = {}, const std::function<void()>& beforeExec = {});
RenderResult renderText(const std::string& json, int threads = 2);

// An RGB image read from an EXR.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;
};
Image readExrRgb(const std::string& path);
Image filmImage(const Film& film, bool quantizeToHalf);

// Golden-image metric: mean absolute error over all channels, and the fraction of pixels whose
// largest channel error exceeds `pixelThreshold`.
struct ImageDiff {
  double meanAbs = 0.0, maxAbs = 0.0, fractionAbove = 0.0;
};
ImageDiff compareImages(const Image& a, const Image& b, double pixelThreshold);
// Writes a, b and |a − b| (scaled ×10) as EXRs named <stem>.{actual,reference,diff}.exr.
void writeFailureImages(const std::string& stem, const Image& actual, const Image& reference);

}  // namespace glint::test
