// Film → files: EXR through OpenEXR itself, the other formats through OpenImageIO in the image module
// (core/image_module.h: loaded only when one is written). Every file goes through writeFileAtomically (core/output_file):
// an exclusive temporary in the same folder, every write checked, renamed over the target only
// when complete, so a failed or interrupted write never leaves a partial file over a good one.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/output_file.h"
#include "core/pixel_window.h"
#include "film/film.h"

namespace glint {

struct ExrMetadata {
  std::vector<std::pair<std::string, std::string>> strings;  // e.g. glint:scene
  std::vector<std::pair<std::string, float>> floats;         // e.g. glint:renderSeconds
};

// A sample type in a file: 8-bit (PNG, JPEG), half or float, or uint32 (EXR ids).
enum class SampleType : uint8_t { Uint8, Half, Float, Uint32 };
inline size_t sampleBytes(SampleType t) { return t == SampleType::Uint8 ? 1 : t == SampleType::Half ? 2 : 4; }

// An image file's layout, but its pixels. `x`, `y`: the data window's place in a full frame of
// fullWidth × fullHeight (EXR only; the other formats write the window as the image).
struct ImageFileSpec {
  int width = 0, height = 0;
  int x = 0, y = 0, fullWidth = 0, fullHeight = 0;  // fullWidth 0: the window is the frame
  std::vector<std::string> channels;
  std::vector<SampleType> types;  // one per channel
  int alphaChannel = -1, zChannel = -1;
  ExrCompression compression = ExrCompression::Zip;  // EXR only
  int zipLevel = kDefaultZipLevel;                    // EXR zip only (scene.h)
  std::string envmap;  // EXR only: OpenEXR's envmap attribute, "latlong" or "cube" (empty: none)
  ExrMetadata meta;
};

// Writes an EXR through OpenEXR: `convert(y, row)` fills row y of the window (0 ≤ y < height) with
// one float per channel, interleaved; a uint32 channel's float carries its bits (std::bit_cast).
// Rows are converted and packed in parallel strip by strip (a frame-sized copy is never made) and
// OpenEXR compresses each strip's blocks on all threads. Throws RenderError naming `path`.
// `lineChannels(y, out, scratch)`, when given, fills each channel c (spec order) of row y into
// out[c]: the window's `width` samples as the file stores them — a half channel's as half bits in
// the first 2·width bytes (film/half_samples.h), a float's as floats, a uint32's as its bits;
// `scratch` holds `width` floats for the filler's own use. Zip and uncompressed files store each
// line channel by channel, so they read this instead of de-interleaving `convert`'s rows. One
// call per line, so that an interleaved plane (RGB) is read once for all its channels.
using LineChannelsFn = std::function<void(int y, float* const* out, float* scratch)>;
void writeExrFile(const std::string& path, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert,
                  const LineChannelsFn& lineChannels = {});

// Any other image file (PNG, JPEG, TIFF, HDR) through OpenImageIO, the format chosen by `path`'s
// extension, in the same way (every channel of spec.types[0]). Throws RenderError naming `path`.
void writeImageFile(const std::string& path, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert);
using WriteImageFileFn = void(const std::string& path, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert);

// A float EXR's first `channels` channels (in OpenEXR's alphabetical order), read from memory with
// OpenEXR; false if it is not such an image of exactly width × height, or lacks the string
// attribute `key` = `value`. The light-map cache's reader: anything unexpected means "bake again".
bool readFloatExr(const std::vector<unsigned char>& bytes, int width, int height, const std::vector<std::string>& channels,
                  const std::string& key, const std::string& value, std::vector<float>& pixels);

// Channels R G B, then A (coverage, unless film.alpha is off), Z (depth AOV), N.X N.Y N.Z
// (normal AOV), P.X P.Y P.Z, UV.U UV.V, albedo.R albedo.G albedo.B (surface AOVs), V.<light> (visibility) in the pixel
// type except P and UV (always float), and id.instance, id.material as uint32 (per-channel formats). RGB is the film as rendered: with a black background (and no environment) it is
// premultiplied by A, ready to composite "over". Half pixels are clamped to ±65504 (half's
// largest finite value) so that no Inf is written. Throws RenderError.
// With a crop window: only its pixels, as a data window inside the full frame's display window.
void writeExr(const Film& film, PixelType type, const std::string& path, const ExrMetadata& meta, ExrCompression compression = ExrCompression::Zip,
              const PixelWindow& crop = {}, int zipLevel = kDefaultZipLevel);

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
// The film writeRenderImage needs for `path`: Half for a half EXR (the film keeps the file's own
// half samples, film/film_precision.h: the same file from half the memory), Float for the rest.
FilmPrecision filmPrecisionFor(const std::string& path, const FilmSettings& settings);

}  // namespace glint
