// Film → files, through OpenImageIO. Every file goes through writeFileAtomically (core/output_file):
// an exclusive temporary in the same folder, every write checked, renamed over the target only
// when complete, so a failed or interrupted write never leaves a partial file over a good one.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "core/output_file.h"
#include "core/pixel_window.h"
#include "film/film.h"

namespace glint {

struct ExrMetadata {
  std::vector<std::pair<std::string, std::string>> strings;  // e.g. glint:scene
  std::vector<std::pair<std::string, float>> floats;         // e.g. glint:renderSeconds
};

// Channels R G B, then A (coverage, unless film.alpha is off), Z (depth AOV), N.X N.Y N.Z
// (normal AOV), P.X P.Y P.Z, UV.U UV.V, albedo.R albedo.G albedo.B (surface AOVs), V.<light> (visibility) in the pixel
// type except P and UV (always float), and id.instance, id.material as uint32 (per-channel formats). RGB is the film as rendered: with a black background (and no environment) it is
// premultiplied by A, ready to composite "over". Half pixels are clamped to ±65504 (half's
// largest finite value) so that no Inf is written. Throws RenderError.
// With a crop window: only its pixels, as a data window inside the full frame's display window.
void writeExr(const Film& film, PixelType type, const std::string& path, const ExrMetadata& meta, ExrCompression compression = ExrCompression::Zip,
              const PixelWindow& crop = {});

// The 8-bit preview (PNG, or JPEG by the extension): 2^exposure × the radiance through the
// OpenColorIO view (film/view_transform.h): standard — the sRGB curve, clipped; filmic — ACES 1.0
// SDR-video.
void writePreviewPng(const Film& film, const std::string& path, const PixelWindow& crop = {}, DisplayView view = DisplayView::Standard,
                     float exposureStops = 0.0f);

// The image formats `glint render -o` writes, by extension: .exr (every channel, the scene's
// pixel type and compression); .tif/.tiff (float, linear RGB and A); .hdr (Radiance RGBE, linear
// RGB); .png, .jpg/.jpeg (8-bit, the preview's view transform, RGB).
const std::vector<std::string>& renderOutputExtensions();
// Writes the film to `path` in the format its extension names (one of renderOutputExtensions()).
// A crop window's pixels only (the non-EXR formats have no data window: the crop is the image).
void writeRenderImage(const Film& film, const FilmSettings& settings, const std::string& path, const ExrMetadata& meta, const PixelWindow& crop = {});

// Any image file OpenImageIO writes, the format chosen by `path`'s extension: `convert(y, row)`
// fills row y with spec.nchannels interleaved floats, converted strip by strip (a frame-sized copy
// is never made). Throws RenderError naming `path`.
void writeImageFile(const std::string& path, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert);

// An OpenImageIO writer opened on `file` (through its I/O proxy where the format supports one), and
// what a failed write on it means (the proxy's errno where it has one). Throws RenderError.
std::unique_ptr<OIIO::ImageOutput> openImageWriter(OutputFile& file, const OIIO::ImageSpec& spec);
std::string writeFailure(OutputFile& file, OIIO::ImageOutput& out);

}  // namespace glint
