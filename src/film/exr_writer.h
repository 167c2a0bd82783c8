// Film → files, through OpenImageIO. Every file is written to a temporary name in the same
// folder and renamed over the target only when complete, so a failed or interrupted write
// never leaves a partial file over a good one.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "film/film.h"

namespace glint {

struct ExrMetadata {
  std::vector<std::pair<std::string, std::string>> strings;  // e.g. glint:scene
  std::vector<std::pair<std::string, float>> floats;         // e.g. glint:renderSeconds
};

// Channels R G B, then Z (depth AOV), then N.X N.Y N.Z (normal AOV). Half pixels are clamped
// to ±65504 (half's largest finite value) so that no Inf is written. Throws RenderError.
void writeExr(const Film& film, PixelType type, const std::string& path, const ExrMetadata& meta);

// Tone-mapped preview: clamp to [0, 1] then the sRGB transfer curve, 8 bits.
void writePreviewPng(const Film& film, const std::string& path);

// Writes via `write(tmpPath)` then renames onto `path`; removes the temporary on failure.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Name of the temporary file used for `path` (same folder and extension; for cleanup on signals).
std::string temporaryPathFor(const std::string& path);

}  // namespace glint
