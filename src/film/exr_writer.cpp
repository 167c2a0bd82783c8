#include "film/exr_writer.h"

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <functional>

#include "core/diagnostics.h"
#include "core/output_file.h"
#include "film/view_transform.h"

namespace glint {

// Rows converted and handed to OpenImageIO per call. A film is never copied whole (a 16384² float
// film is 3 GiB): each strip is converted in parallel and written, and OpenEXR compresses a
// strip's 16-row zip blocks on its own worker threads. A multiple of 16 so no block straddles.
constexpr int kStripRows = 256;

// OpenImageIO writes through the output file's I/O proxy, so the bytes go to the exclusively
// created temporary and every write is checked. A writer without proxy support (a few rare
// formats) writes by name to /proc/self/fd/N, which reopens that same temporary.
// A row of mixed channel types (half or float colours beside uint32 ids): `row` holds one float
// per channel, the uint32 channels' bits stored as they are (std::bit_cast), packed into `out`
// in each channel's own type. Half conversion is Imath's, as OpenImageIO's own.
static void packMixedRow(const OIIO::ImageSpec& spec, const float* row, unsigned char* out) {
  const int nch = spec.nchannels;
  for (int x = 0; x < spec.width; ++x)
    for (int c = 0; c < nch; ++c) {
      const float v = row[size_t(x) * nch + c];
      const OIIO::TypeDesc t = spec.channelformats[size_t(c)];
      if (t == OIIO::TypeDesc::HALF) {
        const uint16_t bits = Imath::half(v).bits();
        std::memcpy(out, &bits, 2);
      } else {  // FLOAT, or UINT32 whose bits the float carries
        std::memcpy(out, &v, 4);
      }
      out += t.size();
    }
}

std::string writeFailure(OutputFile& file, OIIO::ImageOutput& out) {
  // OpenImageIO's message for a failed write is its own ("Write failed"); the proxy's errno says why.
  return file.error().empty() ? out.geterror() : file.error();
}

std::unique_ptr<OIIO::ImageOutput> openImageWriter(OutputFile& file, const OIIO::ImageSpec& spec) {
  const std::string& path = file.target();
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw RenderError("cannot create an image writer for " + path + ": " + OIIO::geterror());
  const bool proxied = out->supports("ioproxy") && out->set_ioproxy(&file.proxy());
  if (!out->open(proxied ? path : file.procPath(), spec)) throw RenderError("cannot open " + path + " for writing: " + writeFailure(file, *out));
  return out;
}

static void writeImage(OutputFile& file, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert) {
  const std::string& path = file.target();
  auto out = openImageWriter(file, spec);
  auto why = [&] { return writeFailure(file, *out); };
  const size_t rowFloats = static_cast<size_t>(spec.width) * spec.nchannels;
  const int stripRows = std::min(kStripRows, spec.height);
  std::vector<float> strip(rowFloats * stripRows);
  // Files of another pixel type (half EXR, 8-bit PNG) get their rows converted here, in parallel,
  // by the routine OpenImageIO would call on one thread inside write_scanlines: the same bits.
  const bool mixed = !spec.channelformats.empty();
  const bool native = mixed || spec.format != OIIO::TypeDesc::FLOAT;
  const size_t rowBytes = mixed ? spec.scanline_bytes(true) : rowFloats * spec.format.size();
  std::vector<unsigned char> nativeStrip(native ? rowBytes * stripRows : 0);
  const OIIO::TypeDesc nativeType = mixed ? OIIO::TypeDesc::UNKNOWN : spec.format;  // UNKNOWN: each channel in its own format
  for (int y0 = 0; y0 < spec.height; y0 += kStripRows) {
    const int y1 = std::min(spec.height, y0 + kStripRows);
    tbb::parallel_for(y0, y1, [&](int y) {
      float* row = &strip[(y - y0) * rowFloats];
      convert(y, row);
      if (mixed) packMixedRow(spec, row, &nativeStrip[(y - y0) * rowBytes]);
      else if (native) OIIO::convert_pixel_values(OIIO::TypeDesc::FLOAT, row, spec.format, &nativeStrip[(y - y0) * rowBytes], int(rowFloats));
    });
    // Scanline numbers are in the data window's coordinates (an EXR crop starts at spec.y).
    const bool ok = native ? out->write_scanlines(spec.y + y0, spec.y + y1, 0, nativeType, nativeStrip.data())
                           : out->write_scanlines(spec.y + y0, spec.y + y1, 0, OIIO::TypeDesc::FLOAT, strip.data());
    if (!ok) throw RenderError("cannot write " + path + ": " + why());
  }
  if (!out->close()) throw RenderError("cannot finish writing " + path + ": " + why());
}

void writeImageFile(const std::string& path, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert) {
  writeFileAtomically(path, [&](OutputFile& file) { writeImage(file, spec, convert); });
}

namespace {
const char* compressionName(ExrCompression c) {
  switch (c) {
    case ExrCompression::Piz: return "piz";
    case ExrCompression::Dwaa: return "dwaa";
    case ExrCompression::None: return "none";
    case ExrCompression::Zip: break;
  }
  return "zip";
}
}  // namespace

namespace {
// A spec for the window's pixels: for EXR a data window inside the full frame's display window.
OIIO::ImageSpec windowSpec(const Film& film, const PixelWindow& crop, int nch, OIIO::TypeDesc type, bool dataWindow) {
  const PixelWindow w = crop.within(film.width, film.height);
  OIIO::ImageSpec spec(w.width(), w.height(), nch, type);
  if (dataWindow) {
    spec.x = w.x0;
    spec.y = w.y0;
    spec.full_x = spec.full_y = 0;
    spec.full_width = film.width;
    spec.full_height = film.height;
  }
  return spec;
}
}  // namespace

void writeExr(const Film& film, PixelType type, const std::string& path, const ExrMetadata& meta, ExrCompression compression, const PixelWindow& crop) {
  // Each channel in the film's pixel type, except positions and UVs, always float (half's 11 bits
  // would place a point 1 unit from the origin to 1/2048 of a unit, one at 1000 to 0.5), and the
  // ids, uint32 after every float channel.
  const OIIO::TypeDesc pixel = type == PixelType::Half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
  std::vector<std::string> names;
  std::vector<OIIO::TypeDesc> formats;
  auto add = [&](std::initializer_list<std::string> channels, OIIO::TypeDesc t) {
    for (const std::string& c : channels) {
      names.push_back(c);
      formats.push_back(t);
    }
  };
  add({"R", "G", "B"}, pixel);
  if (!film.alpha.empty()) add({"A"}, pixel);
  const int zChannel = static_cast<int>(names.size());
  if (!film.depth.empty()) add({"Z"}, pixel);
  if (!film.normal.empty()) add({"N.X", "N.Y", "N.Z"}, pixel);
  if (!film.position.empty()) add({"P.X", "P.Y", "P.Z"}, OIIO::TypeDesc::FLOAT);
  if (!film.uv.empty()) add({"UV.U", "UV.V"}, OIIO::TypeDesc::FLOAT);
  if (!film.albedo.empty()) add({"albedo.R", "albedo.G", "albedo.B"}, pixel);
  for (size_t l = 0; l < film.visibility.size(); ++l)
    if (!film.visibility[l].empty()) add({"V." + film.visibilityNames[l]}, pixel);
  const int floatChannels = static_cast<int>(names.size());  // the ids follow, as uint32
  if (!film.instanceId.empty()) add({"id.instance"}, OIIO::TypeDesc::UINT32);
  if (!film.materialId.empty()) add({"id.material"}, OIIO::TypeDesc::UINT32);
  const int nch = static_cast<int>(names.size());
  // Finite values within each channel's range: half's largest is 65504.
  std::vector<float> limit(size_t(nch), std::numeric_limits<float>::max());
  for (int c = 0; c < nch; ++c)
    if (formats[size_t(c)] == OIIO::TypeDesc::HALF) limit[size_t(c)] = 65504.0f;
  const PixelWindow w = crop.within(film.width, film.height);
  OIIO::ImageSpec spec = windowSpec(film, crop, nch, pixel, true);
  spec.channelnames = names;
  if (std::any_of(formats.begin(), formats.end(), [&](OIIO::TypeDesc t) { return t != pixel; })) spec.channelformats = formats;
  spec.alpha_channel = film.alpha.empty() ? -1 : 3;
  spec.z_channel = film.depth.empty() ? -1 : zChannel;
  spec.attribute("compression", compressionName(compression));
  spec.attribute("Software", std::string("Glint ") + GLINT_VERSION);
  for (const auto& [k, v] : meta.strings) spec.attribute(k, v);
  for (const auto& [k, v] : meta.floats) spec.attribute(k, v);
  auto convert = [&](int y, float* row) {
    for (int x = 0; x < w.width(); ++x) {
      const size_t i = film.index(w.x0 + x, w.y0 + y);
      float* o = row + static_cast<size_t>(x) * nch;
      int k = 0;
      for (int c = 0; c < 3; ++c) o[k++] = film.color[i][c];
      if (!film.alpha.empty()) o[k++] = film.alpha[i];
      if (!film.depth.empty()) o[k++] = film.depth[i];
      if (!film.normal.empty())
        for (int c = 0; c < 3; ++c) o[k++] = film.normal[i][c];
      if (!film.position.empty())
        for (int c = 0; c < 3; ++c) o[k++] = film.position[i][c];
      if (!film.uv.empty())
        for (int c = 0; c < 2; ++c) o[k++] = film.uv[i][c];
      if (!film.albedo.empty())
        for (int c = 0; c < 3; ++c) o[k++] = film.albedo[i][c];
      for (const auto& v : film.visibility)
        if (!v.empty()) o[k++] = v[i];
      for (int c = 0; c < floatChannels; ++c) o[c] = std::isfinite(o[c]) ? std::clamp(o[c], -limit[size_t(c)], limit[size_t(c)]) : 0.0f;
      if (!film.instanceId.empty()) o[k++] = std::bit_cast<float>(film.instanceId[i]);  // bits, not values (packMixedRow)
      if (!film.materialId.empty()) o[k++] = std::bit_cast<float>(film.materialId[i]);
    }
  };
  writeImageFile(path, spec, convert);
}

const std::vector<std::string>& renderOutputExtensions() {
  static const std::vector<std::string> kExtensions = {".exr", ".tif", ".tiff", ".hdr", ".png", ".jpg", ".jpeg"};
  return kExtensions;
}

void writeRenderImage(const Film& film, const FilmSettings& settings, const std::string& path, const ExrMetadata& meta, const PixelWindow& crop) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".exr") return writeExr(film, settings.pixelType, path, meta, settings.compression, crop);
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") return writePreviewPng(film, path, crop, settings.view, settings.exposure);
  // Linear float formats: TIFF keeps alpha, Radiance HDR has only RGB.
  const bool alpha = ext != ".hdr" && !film.alpha.empty();
  const int nch = alpha ? 4 : 3;
  const PixelWindow w = crop.within(film.width, film.height);
  OIIO::ImageSpec spec = windowSpec(film, crop, nch, OIIO::TypeDesc::FLOAT, false);
  spec.alpha_channel = alpha ? 3 : -1;
  spec.attribute("Software", std::string("Glint ") + GLINT_VERSION);
  for (const auto& [k, v] : meta.strings) spec.attribute(k, v);
  auto convert = [&](int y, float* row) {
    for (int x = 0; x < w.width(); ++x) {
      const size_t i = film.index(w.x0 + x, w.y0 + y);
      for (int c = 0; c < 3; ++c) row[x * nch + c] = std::isfinite(film.color[i][c]) ? film.color[i][c] : 0.0f;
      if (alpha) row[x * nch + 3] = film.alpha[i];
    }
  };
  writeImageFile(path, spec, convert);
}

void writePreviewPng(const Film& film, const std::string& path, const PixelWindow& crop, DisplayView view, float exposureStops) {
  const PixelWindow w = crop.within(film.width, film.height);
  OIIO::ImageSpec spec = windowSpec(film, crop, 3, OIIO::TypeDesc::UINT8, false);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.attribute("glint:view", view == DisplayView::Filmic ? "filmic (ACES 1.0 SDR-video)" : "standard (sRGB)");
  spec.attribute("glint:exposure", exposureStops);
  const ViewTransform transform(view, exposureStops);
  auto convert = [&](int y, float* row) {
    for (int x = 0; x < w.width(); ++x)
      for (int c = 0; c < 3; ++c) row[x * 3 + c] = film.color[film.index(w.x0 + x, w.y0 + y)][c];
    transform.apply(row, size_t(w.width()));
  };
  writeImageFile(path, spec, convert);
}

}  // namespace glint
