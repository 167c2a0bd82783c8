#include "film/exr_writer.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>

#include "core/file_extension.h"
#include "core/diagnostics.h"
#include "core/lanes.h"
#include "core/image_module.h"
#include "core/output_file.h"
#include "film/exr_chunk_writer.h"
#include "film/half_samples.h"
#include "film/png_writer.h"
#include "film/view_transform.h"

namespace glint {

namespace {

// Rows converted and handed to OpenEXR per call: OpenEXR compresses a call's 16-row zip blocks
// (32 for piz and dwaa) on its worker threads, so a strip is many blocks; a multiple of 32 so no
// block straddles two strips. A film is never copied whole (a 16384² float film is 3 GiB).
constexpr int kStripRows = 256;

Imf::PixelType exrType(SampleType t) {
  return t == SampleType::Half ? Imf::HALF : t == SampleType::Uint32 ? Imf::UINT : Imf::FLOAT;
}

Imf::Compression exrCompression(ExrCompression c) {
  switch (c) {
    case ExrCompression::Piz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::Dwaa: return Imf::DWAA_COMPRESSION;
    case ExrCompression::None: return Imf::NO_COMPRESSION;
    case ExrCompression::Zip: break;
  }
  return Imf::ZIP_COMPRESSION;
}

// OpenEXR writes through this stream into the exclusively created temporary; a failed write is
// recorded by the OutputFile and thrown here, so OpenEXR stops at once.
class TemporaryStream final : public Imf::OStream {
 public:
  explicit TemporaryStream(OutputFile& file) : Imf::OStream(file.target().c_str()), file_(file) {}
  void write(const char c[], int n) override {
    if (file_.writeAt(c, size_t(n), int64_t(pos_)) != size_t(n)) throw RenderError("cannot write " + file_.target() + ": " + file_.error());
    pos_ += uint64_t(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }

 private:
  OutputFile& file_;
  uint64_t pos_ = 0;
};

Imf::Header exrHeader(const ImageFileSpec& spec) {
  const int fullW = spec.fullWidth > 0 ? spec.fullWidth : spec.width, fullH = spec.fullWidth > 0 ? spec.fullHeight : spec.height;
  const Imath::Box2i display({0, 0}, {fullW - 1, fullH - 1});
  const Imath::Box2i data({spec.x, spec.y}, {spec.x + spec.width - 1, spec.y + spec.height - 1});
  Imf::Header h(display, data, 1.0f, Imath::V2f(0, 0), 1.0f, Imf::INCREASING_Y, exrCompression(spec.compression));
  for (size_t c = 0; c < spec.channels.size(); ++c) h.channels().insert(spec.channels[c], Imf::Channel(exrType(spec.types[c])));
  h.setType(Imf::SCANLINEIMAGE);
  h.insert("Software", Imf::StringAttribute(std::string("Glint ") + GLINT_VERSION));
  Imf::addCapDate(h, exrCaptureDate());
  if (spec.envmap == "latlong") Imf::addEnvmap(h, Imf::ENVMAP_LATLONG);
  if (spec.envmap == "cube") Imf::addEnvmap(h, Imf::ENVMAP_CUBE);
  for (const auto& [k, v] : spec.meta.strings) h.insert(k, Imf::StringAttribute(v));
  for (const auto& [k, v] : spec.meta.floats) h.insert(k, Imf::FloatAttribute(v));
  return h;
}

// One strip's rows, packed as interleaved pixels of each channel's own type.
struct PackedStrip {
  std::vector<size_t> offset;  // of each channel in a pixel
  size_t pixelBytes = 0;
  std::vector<unsigned char> bytes;
};

void packRow(const ImageFileSpec& spec, const PackedStrip& layout, const float* row, unsigned char* out) {
  const size_t nch = spec.channels.size();
  for (int x = 0; x < spec.width; ++x, out += layout.pixelBytes)
    for (size_t c = 0; c < nch; ++c) {
      const float v = row[size_t(x) * nch + c];
      if (spec.types[c] == SampleType::Half) {
        const uint16_t bits = Imath::half(v).bits();  // round to nearest even, as OpenEXR and OpenImageIO
        std::memcpy(out + layout.offset[c], &bits, 2);
      } else {  // float, or uint32 whose bits the float carries
        std::memcpy(out + layout.offset[c], &v, 4);
      }
    }
}

void writeExrPixels(Imf::OutputFile& out, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert) {
  const size_t nch = spec.channels.size();
  PackedStrip strip;
  for (SampleType t : spec.types) {
    strip.offset.push_back(strip.pixelBytes);
    strip.pixelBytes += sampleBytes(t);
  }
  const int stripRows = std::min(kStripRows, spec.height);
  const size_t rowBytes = strip.pixelBytes * size_t(spec.width);
  strip.bytes.resize(rowBytes * size_t(stripRows));
  std::vector<float> rows(size_t(spec.width) * nch * size_t(stripRows));
  for (int y0 = 0; y0 < spec.height; y0 += kStripRows) {
    const int y1 = std::min(spec.height, y0 + kStripRows);
    tbb::parallel_for(y0, y1, [&](int y) {
      float* row = &rows[size_t(y - y0) * size_t(spec.width) * nch];
      convert(y, row);
      packRow(spec, strip, row, &strip.bytes[size_t(y - y0) * rowBytes]);
    });
    Imf::FrameBuffer fb;
    for (size_t c = 0; c < nch; ++c)
      fb.insert(spec.channels[c], Imf::Slice::Make(exrType(spec.types[c]), strip.bytes.data() + strip.offset[c], Imath::V2i(spec.x, spec.y + y0),
                                                    spec.width, y1 - y0, strip.pixelBytes, rowBytes));
    out.setFrameBuffer(fb);
    out.writePixels(y1 - y0);
  }
}

}  // namespace

void writeExrFile(const std::string& path, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert,
                  const LineChannelsFn& lineChannels) {
  if (spec.compression == ExrCompression::Zip || spec.compression == ExrCompression::None)
    return writeFileAtomically(path, [&](OutputFile& file) { writeExrChunks(file, spec, convert, lineChannels); });
  // PIZ and DWAA: OpenEXR's own compressors, on its threads.
  writeFileAtomically(path, [&](OutputFile& file) {
    try {
      // OpenEXR's compression threads: as many as the render may use (its pool is process-wide).
      const int threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
      if (Imf::globalThreadCount() != threads) Imf::setGlobalThreadCount(threads);
      TemporaryStream stream(file);
      Imf::OutputFile out(stream, exrHeader(spec), threads);
      writeExrPixels(out, spec, convert);
    } catch (const RenderError&) {
      throw;
    } catch (const std::exception& e) {
      const std::string why = file.error().empty() ? e.what() : file.error();
      throw RenderError("cannot write " + path + ": " + why);
    }
  });
}

void writeImageFile(const std::string& path, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert) {
  callImageModule<WriteImageFileFn>("glint_imageio_write_image", path, spec, convert);
}

namespace {

// OpenEXR reads the light-map cache from the bytes already read (core/input_file).
class MemoryStream final : public Imf::IStream {
 public:
  explicit MemoryStream(const std::vector<unsigned char>& bytes) : Imf::IStream("cache.exr"), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || pos_ + uint64_t(n) > bytes_.size()) throw std::runtime_error("truncated");
    std::memcpy(c, bytes_.data() + pos_, size_t(n));
    pos_ += uint64_t(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }
  void clear() override {}

 private:
  const std::vector<unsigned char>& bytes_;
  uint64_t pos_ = 0;
};

}  // namespace

bool readFloatExr(const std::vector<unsigned char>& bytes, int width, int height, const std::vector<std::string>& channels,
                  const std::string& key, const std::string& value, std::vector<float>& pixels) {
  try {
    MemoryStream stream(bytes);
    Imf::InputFile in(stream, 1);
    const Imf::Header& h = in.header();
    const Imath::Box2i dw = h.dataWindow();
    if (dw.min.x != 0 || dw.min.y != 0 || dw.max.x != width - 1 || dw.max.y != height - 1) return false;
    const auto* tag = h.findTypedAttribute<Imf::StringAttribute>(key);
    if (!tag || tag->value() != value) return false;
    const size_t nch = channels.size();
    pixels.assign(size_t(width) * size_t(height) * nch, 0.0f);
    Imf::FrameBuffer fb;
    for (size_t c = 0; c < nch; ++c) {
      const Imf::Channel* ch = h.channels().findChannel(channels[c]);
      if (!ch || ch->type != Imf::FLOAT) return false;
      fb.insert(channels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c), sizeof(float) * nch, sizeof(float) * nch * size_t(width)));
    }
    in.setFrameBuffer(fb);
    in.readPixels(0, height - 1);
    return true;
  } catch (const std::exception&) {
    return false;  // a damaged or foreign file
  }
}

namespace {
// A spec for the window's pixels: for EXR a data window inside the full frame's display window.
ImageFileSpec windowSpec(const Film& film, const PixelWindow& w, bool dataWindow) {
  ImageFileSpec spec;
  spec.width = w.width();
  spec.height = w.height();
  if (dataWindow) {
    spec.x = w.x0;
    spec.y = w.y0;
    spec.fullWidth = film.width;
    spec.fullHeight = film.height;
  }
  return spec;
}

// The film's vectors are read as plain floats: glm's vectors are their components, unpadded.
static_assert(sizeof(Rgb) == 3 * sizeof(float) && sizeof(Vec3) == 3 * sizeof(float) && sizeof(Vec2) == 2 * sizeof(float));

// One of the film's planes as the EXR rows read it: `components` samples per pixel from `floats`,
// the half bits `halves` (a half film's colour and coverage) or the uint32 `ids`, placed from
// channel `first` of each pixel's samples in the row, stored as `type`.
struct PlaneSource {
  const float* floats = nullptr;
  const uint16_t* halves = nullptr;
  const uint32_t* ids = nullptr;
  int components = 1, first = 0;
  SampleType type = SampleType::Float;
  float limit = 0;  // the largest magnitude the channel's type holds
};

// Component `k` of plane `p` for `width` pixels from pixel `first`, as floats stored at out[0],
// out[stride], …: stride 1 for the zip and uncompressed chunks, which read a line channel by
// channel; the channel count for the interleaved rows OpenEXR's own writer (PIZ, DWAA) reads.
// Pointers hoisted, no branch per sample: per pixel through the film's vectors, this was the
// largest cost of a 4K write.
void fillChannel(const PlaneSource& p, int k, size_t first, size_t width, float* out, size_t stride = 1) {
  const size_t n = size_t(p.components);
  if (p.ids) {
    for (size_t x = 0; x < width; ++x) std::memcpy(out + x * stride, p.ids + first + x, 4);  // bits, not values
    return;
  }
  if (p.halves) {  // already storable: decoded exactly
    const uint16_t* in = p.halves + first * n + size_t(k);
    for (size_t x = 0; x < width; ++x) out[x * stride] = halfToFloat(in[x * n]);
    return;
  }
  const float* in = p.floats + first * n + size_t(k);
  for (size_t x = 0; x < width; ++x) out[x * stride] = storableSample(in[x * n], p.limit);
}

// The three components of an interleaved plane (RGB, normals, albedo) for `width` pixels from
// pixel `first`, each into its own row, in one pass over the plane: per component, stride-3 loads
// were the largest cost of a 4K write (14 % of a fresh 4K render's samples, stop 44). A lane loop:
// GCC de-interleaves with vector permutes.
GLINT_LANE_CLONES void storableComponents3(const float* __restrict in, size_t width, float limit, float* __restrict c0, float* __restrict c1,
                                           float* __restrict c2) {
  for (size_t x = 0; x < width; ++x) {
    c0[x] = storableSample(in[3 * x], limit);
    c1[x] = storableSample(in[3 * x + 1], limit);
    c2[x] = storableSample(in[3 * x + 2], limit);
  }
}

// The same for a half film's colour: its bits, de-interleaved.
GLINT_LANE_CLONES void halfComponents3(const uint16_t* __restrict in, size_t width, uint16_t* __restrict c0, uint16_t* __restrict c1,
                                       uint16_t* __restrict c2) {
  for (size_t x = 0; x < width; ++x) {
    c0[x] = in[3 * x];
    c1[x] = in[3 * x + 1];
    c2[x] = in[3 * x + 2];
  }
}

// Row y of the window, every plane's samples, channel c into out[c] as the file stores it
// (LineChannelsFn): a half channel's as half bits. `scratch` holds `width` floats.
void fillLineChannels(const std::vector<PlaneSource>& planes, size_t first, size_t width, float* const* out, float* scratch) {
  auto bits = [](float* row) { return reinterpret_cast<uint16_t*>(row); };
  for (const PlaneSource& p : planes) {
    if (p.halves && p.type == SampleType::Half) {  // a half film's colour or coverage: copied
      if (p.components == 3) halfComponents3(p.halves + 3 * first, width, bits(out[p.first]), bits(out[p.first + 1]), bits(out[p.first + 2]));
      else std::memcpy(out[p.first], p.halves + first, 2 * width);
      continue;
    }
    if (p.floats && p.components == 3) storableComponents3(p.floats + 3 * first, width, p.limit, out[p.first], out[p.first + 1], out[p.first + 2]);
    else
      for (int k = 0; k < p.components; ++k) fillChannel(p, k, first, width, out[p.first + k]);
    if (p.type != SampleType::Half) continue;
    for (int k = 0; k < p.components; ++k) {  // storable floats → half bits, through the scratch row
      floatsToHalf(out[p.first + k], bits(scratch), width);
      std::memcpy(out[p.first + k], scratch, 2 * width);
    }
  }
}

// Row y of the window, pixel by pixel, every plane's samples in channel order.
void fillRow(const std::vector<PlaneSource>& planes, size_t nch, size_t first, size_t width, float* row) {
  for (const PlaneSource& p : planes)
    for (int k = 0; k < p.components; ++k) fillChannel(p, k, first, width, row + p.first + k, nch);
}

}  // namespace

void writeExr(const Film& film, PixelType type, const std::string& path, const ExrMetadata& meta, ExrCompression compression, const PixelWindow& crop,
              int zipLevel) {
  // Each channel in the film's pixel type, except positions and UVs, always float (half's 11 bits
  // would place a point 1 unit from the origin to 1/2048 of a unit, one at 1000 to 0.5), and the
  // ids, uint32 after every float channel.
  const SampleType pixel = type == PixelType::Half ? SampleType::Half : SampleType::Float;
  const PixelWindow w = crop.within(film.width, film.height);
  ImageFileSpec spec = windowSpec(film, w, true);
  std::vector<PlaneSource> planes;
  auto add = [&](std::initializer_list<std::string> channels, SampleType t, const void* data, bool halves = false) {
    PlaneSource p;
    if (t == SampleType::Uint32) p.ids = static_cast<const uint32_t*>(data);
    else if (halves) p.halves = static_cast<const uint16_t*>(data);
    else p.floats = static_cast<const float*>(data);
    p.components = int(channels.size());
    p.first = int(spec.channels.size());
    p.type = t;
    p.limit = t == SampleType::Half ? kHalfMax : std::numeric_limits<float>::max();
    planes.push_back(p);
    for (const std::string& c : channels) {
      spec.channels.push_back(c);
      spec.types.push_back(t);
    }
  };
  const bool halfFilm = film.precision() == FilmPrecision::Half;
  if (halfFilm) add({"R", "G", "B"}, pixel, film.colorHalf.data(), true);
  else add({"R", "G", "B"}, pixel, film.color.data());
  if (!film.alphaHalf.empty()) add({"A"}, pixel, film.alphaHalf.data(), true);
  else if (!film.alpha.empty()) add({"A"}, pixel, film.alpha.data());
  const int zChannel = static_cast<int>(spec.channels.size());
  if (!film.depth.empty()) add({"Z"}, pixel, film.depth.data());
  if (!film.normal.empty()) add({"N.X", "N.Y", "N.Z"}, pixel, film.normal.data());
  if (!film.position.empty()) add({"P.X", "P.Y", "P.Z"}, SampleType::Float, film.position.data());
  if (!film.uv.empty()) add({"UV.U", "UV.V"}, SampleType::Float, film.uv.data());
  if (!film.albedo.empty()) add({"albedo.R", "albedo.G", "albedo.B"}, pixel, film.albedo.data());
  for (size_t l = 0; l < film.visibility.size(); ++l)
    if (!film.visibility[l].empty()) add({"V." + film.visibilityNames[l]}, pixel, film.visibility[l].data());
  if (!film.instanceId.empty()) add({"id.instance"}, SampleType::Uint32, film.instanceId.data());
  if (!film.materialId.empty()) add({"id.material"}, SampleType::Uint32, film.materialId.data());
  spec.alphaChannel = film.hasAlpha() ? 3 : -1;
  spec.zChannel = film.depth.empty() ? -1 : zChannel;
  spec.compression = compression;
  spec.zipLevel = zipLevel;
  spec.meta = meta;
  const size_t nch = spec.channels.size();
  auto convert = [&](int y, float* row) { fillRow(planes, nch, film.index(w.x0, w.y0 + y), size_t(w.width()), row); };
  auto lineChannels = [&](int y, float* const* out, float* scratch) { fillLineChannels(planes, film.index(w.x0, w.y0 + y), size_t(w.width()), out, scratch); };
  writeExrFile(path, spec, convert, lineChannels);
}

const std::vector<std::string>& renderOutputExtensions() {
  static const std::vector<std::string> kExtensions = {".exr", ".tif", ".tiff", ".hdr", ".png", ".jpg", ".jpeg"};
  return kExtensions;
}

FilmPrecision filmPrecisionFor(const std::string& path, const FilmSettings& settings) {
  return lowerExtension(path) == ".exr" && settings.pixelType == PixelType::Half ? FilmPrecision::Half : FilmPrecision::Float;
}

void writeRenderImage(const Film& film, const FilmSettings& settings, const std::string& path, const ExrMetadata& meta, const PixelWindow& crop) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") return writeExr(film, settings.pixelType, path, meta, settings.compression, crop, settings.zipLevel);
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") return writePreviewPng(film, path, crop, settings.view, settings.exposure);
  // Linear float formats: TIFF keeps alpha, Radiance HDR has only RGB.
  const bool alpha = ext != ".hdr" && film.hasAlpha();
  const int nch = alpha ? 4 : 3;
  const PixelWindow w = crop.within(film.width, film.height);
  ImageFileSpec spec = windowSpec(film, w, false);
  spec.channels = alpha ? std::vector<std::string>{"R", "G", "B", "A"} : std::vector<std::string>{"R", "G", "B"};
  spec.types.assign(size_t(nch), SampleType::Float);
  spec.alphaChannel = alpha ? 3 : -1;
  spec.meta.strings = meta.strings;
  spec.meta.strings.insert(spec.meta.strings.begin(), {"Software", std::string("Glint ") + GLINT_VERSION});
  auto convert = [&](int y, float* row) {
    for (int x = 0; x < w.width(); ++x) {
      const size_t i = film.index(w.x0 + x, w.y0 + y);
      const Rgb rgb = film.colorAt(i);
      for (int c = 0; c < 3; ++c) row[x * nch + c] = std::isfinite(rgb[c]) ? rgb[c] : 0.0f;
      if (alpha) row[x * nch + 3] = film.alphaAt(i);
    }
  };
  writeImageFile(path, spec, convert);
}

void writePreviewPng(const Film& film, const std::string& path, const PixelWindow& crop, DisplayView view, float exposureStops) {
  const PixelWindow w = crop.within(film.width, film.height);
  ImageFileSpec spec = windowSpec(film, w, false);
  spec.channels = {"R", "G", "B"};
  spec.types.assign(3, SampleType::Uint8);
  const std::vector<std::pair<std::string, std::string>> text = {
      {"oiio:ColorSpace", "sRGB"}, {"glint:view", view == DisplayView::Filmic ? "filmic (ACES 1.0 SDR-video)" : "standard (sRGB)"}};
  spec.meta.strings = text;
  spec.meta.floats = {{"glint:exposure", exposureStops}};
  const ViewTransform transform(view, exposureStops);
  auto convert = [&](int y, float* row) {
    film.colorFloats(film.index(w.x0, w.y0 + y), size_t(w.width()), row);
    transform.apply(row, size_t(w.width()));
  };
  if (lowerExtension(path) != ".png") return writeImageFile(path, spec, convert);  // JPEG: OpenImageIO's, in the image module
  // The 8-bit codes are OpenImageIO's rounding of the view's values, so the PNG holds the bytes
  // OpenImageIO's writer wrote.
  tbb::enumerable_thread_specific<std::vector<float>> scratch, decoded;  // one per thread, not one per row
  writePngRgb8(path, w.width(), w.height(), text, [&](int y, unsigned char* rgb) {
    const size_t first = film.index(w.x0, w.y0 + y), n = size_t(w.width());
    const float* row = film.precision() == FilmPrecision::Float ? &film.color[first][0] : nullptr;
    if (!row) {  // a half film's row, decoded
      std::vector<float>& d = decoded.local();
      d.resize(3 * n);
      film.colorFloats(first, n, d.data());
      row = d.data();
    }
    transform.applyToBytes(row, n, scratch.local(), rgb);
  });
}

}  // namespace glint