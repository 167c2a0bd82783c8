// The image module's writer: OpenImageIO's writers on Glint's exclusively created temporaries.
#include "imageio/image_writer.h"

#include <Imath/half.h>
#include <OpenImageIO/filesystem.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>
#include <mutex>

#include "core/diagnostics.h"
#include "film/exr_writer.h"

namespace glint {

namespace {

void packMixedRow(const OIIO::ImageSpec& spec, const float* row, unsigned char* out) {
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

}  // namespace

std::string writeFailure(OutputFile& file, OIIO::ImageOutput& out) {
  // OpenImageIO's message for a failed write is its own ("Write failed"); the proxy's errno says why.
  return file.error().empty() ? out.geterror() : file.error();
}

ImageWriter openImageWriter(OutputFile& file, const OIIO::ImageSpec& spec) {
  const std::string& path = file.target();
  ImageWriter w{std::make_unique<FileProxy>(file), OIIO::ImageOutput::create(path)};
  auto& out = w.out;
  if (!out) throw RenderError("cannot create an image writer for " + path + ": " + OIIO::geterror());
  const bool proxied = out->supports("ioproxy") && out->set_ioproxy(w.proxy.get());
  if (!out->open(proxied ? path : file.procPath(), spec)) throw RenderError("cannot open " + path + " for writing: " + writeFailure(file, *out));
  return w;
}

namespace {
void writeImage(OutputFile& file, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert) {
  const std::string& path = file.target();
  ImageWriter writer = openImageWriter(file, spec);
  auto& out = writer.out;
  auto why = [&] { return writeFailure(file, *out); };
  const size_t rowFloats = static_cast<size_t>(spec.width) * spec.nchannels;
  const int stripRows = std::min(kImageStripRows, spec.height);
  std::vector<float> strip(rowFloats * stripRows);
  // Files of another pixel type (half EXR, 8-bit PNG) get their rows converted here, in parallel,
  // by the routine OpenImageIO would call on one thread inside write_scanlines: the same bits.
  const bool mixed = !spec.channelformats.empty();
  const bool native = mixed || spec.format != OIIO::TypeDesc::FLOAT;
  const size_t rowBytes = mixed ? spec.scanline_bytes(true) : rowFloats * spec.format.size();
  std::vector<unsigned char> nativeStrip(native ? rowBytes * stripRows : 0);
  const OIIO::TypeDesc nativeType = mixed ? OIIO::TypeDesc::UNKNOWN : spec.format;  // UNKNOWN: each channel in its own format
  for (int y0 = 0; y0 < spec.height; y0 += kImageStripRows) {
    const int y1 = std::min(spec.height, y0 + kImageStripRows);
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

}  // namespace

void writeOiioImage(const std::string& path, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert) {
  writeFileAtomically(path, [&](OutputFile& file) { writeImage(file, spec, convert); });
}

namespace {
OIIO::TypeDesc oiioType(SampleType t) {
  return t == SampleType::Uint8 ? OIIO::TypeDesc::UINT8 : t == SampleType::Half ? OIIO::TypeDesc::HALF : t == SampleType::Uint32 ? OIIO::TypeDesc::UINT32 : OIIO::TypeDesc::FLOAT;
}
}  // namespace

extern "C" WriteImageFileFn glint_imageio_write_image;

void glint_imageio_write_image(const std::string& path, const ImageFileSpec& s, const std::function<void(int y, float* row)>& convert) {
  OIIO::ImageSpec spec(s.width, s.height, int(s.channels.size()), oiioType(s.types.empty() ? SampleType::Float : s.types[0]));
  spec.channelnames = s.channels;
  spec.alpha_channel = s.alphaChannel;
  spec.z_channel = s.zChannel;
  for (const auto& [k, v] : s.meta.strings) spec.attribute(k, v);
  for (const auto& [k, v] : s.meta.floats) spec.attribute(k, v);
  writeOiioImage(path, spec, convert);
}

}  // namespace glint
