#include "film/exr_chunk_writer.h"

#include <OpenEXR/openexr.h>
#include <libdeflate.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <ctime>
#include <memory>
#include <numeric>
#include <optional>

#include "core/diagnostics.h"
#include "core/lanes.h"
#include "core/large_buffer.h"
#include "film/half_samples.h"
#include "film/igzip_level1.h"

namespace glint {

namespace {

// zip levels (scene.h): 1 is ISA-L's igzip level 1, the others libdeflate's. On the 4K sphere's
// half RGBA (66 MB of predicted chunks, one thread, Zen 3): igzip 1 22–26 ms for 1.871 MB,
// libdeflate 2 190–213 ms for 1.425 MB, zlib 4 (OpenEXR's default) 521 ms for 1.444 MB; on the
// 4K showcase, 35 ms for 3.47 MB against 210 ms for 2.83 MB (docs/PERFORMANCE.md).
// Chunks encoded in parallel before they are written in order: 16 zip chunks = 256 rows.
constexpr int kChunksPerBatch = 16;

exr_pixel_type_t coreType(SampleType t) { return t == SampleType::Half ? EXR_PIXEL_HALF : t == SampleType::Uint32 ? EXR_PIXEL_UINT : EXR_PIXEL_FLOAT; }

// The OpenEXRCore context, and what its callbacks reach through its user data: the file its writes
// go to, and the last error it reported.
struct Context {
  OutputFile& file;
  exr_context_t ctx = nullptr;
  std::string lastError;
  explicit Context(OutputFile& f) : file(f) {}
  Context(const Context&) = delete;
  ~Context() {
    if (ctx) exr_finish(&ctx);
  }
};

void check(exr_result_t rv, const Context& c, const std::string& what) {
  if (rv == EXR_ERR_SUCCESS) return;
  // A failed write's errno (a full disk, a file-size limit) says more than OpenEXR's "Error writing to stream".
  const std::string io = c.file.error();
  throw RenderError(what + ": " + (!io.empty() ? io : !c.lastError.empty() ? c.lastError : std::string(exr_get_default_error_message(rv))));
}

int64_t writeToFile(exr_const_context_t, void* user, const void* buffer, uint64_t size, uint64_t offset, exr_stream_error_func_ptr_t) {
  OutputFile& file = static_cast<Context*>(user)->file;
  return int64_t(file.writeAt(buffer, size_t(size), int64_t(offset)));  // short on failure: the file records why
}

void recordError(exr_const_context_t ctx, exr_result_t, const char* message) {
  void* user = nullptr;
  if (exr_get_user_data(ctx, &user) == EXR_ERR_SUCCESS && user) static_cast<Context*>(user)->lastError = message;
}

// The header: windows, channels in name order (OpenEXR's), and the attributes Glint writes.
void writeHeader(Context& c, const ImageFileSpec& spec, const std::vector<size_t>& order) {
  exr_context_t ctx = c.ctx;
  int part = 0;
  check(exr_add_part(ctx, nullptr, EXR_STORAGE_SCANLINE, &part), c, "cannot start the EXR part");
  const int fullW = spec.fullWidth > 0 ? spec.fullWidth : spec.width, fullH = spec.fullWidth > 0 ? spec.fullHeight : spec.height;
  exr_attr_box2i_t display{}, data{};
  display.min.x = 0;
  display.min.y = 0;
  display.max.x = fullW - 1;
  display.max.y = fullH - 1;
  data.min.x = spec.x;
  data.min.y = spec.y;
  data.max.x = spec.x + spec.width - 1;
  data.max.y = spec.y + spec.height - 1;
  exr_attr_v2f_t center{};
  center.x = center.y = 0.0f;
  const exr_compression_t comp = spec.compression == ExrCompression::None ? EXR_COMPRESSION_NONE : EXR_COMPRESSION_ZIP;
  check(exr_initialize_required_attr(ctx, part, &display, &data, 1.0f, &center, 1.0f, EXR_LINEORDER_INCREASING_Y, comp), c, "cannot set the EXR header");
  for (size_t k : order)
    if (exr_add_channel(ctx, part, spec.channels[k].c_str(), coreType(spec.types[k]), EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1) != EXR_ERR_SUCCESS)
      throw RenderError("cannot add the EXR channel " + spec.channels[k] + ": " + c.lastError);
  check(exr_attr_set_string(ctx, part, "Software", (std::string("Glint ") + GLINT_VERSION).c_str()), c, "cannot set Software");
  check(exr_attr_set_string(ctx, part, "capDate", exrCaptureDate().c_str()), c, "cannot set capDate");
  if (spec.envmap == "latlong") check(exr_attr_set_envmap(ctx, part, "envmap", EXR_ENVMAP_LATLONG), c, "cannot set envmap");
  if (spec.envmap == "cube") check(exr_attr_set_envmap(ctx, part, "envmap", EXR_ENVMAP_CUBE), c, "cannot set envmap");
  for (const auto& [k, v] : spec.meta.strings) check(exr_attr_set_string(ctx, part, k.c_str(), v.c_str()), c, "cannot set " + k);
  for (const auto& [k, v] : spec.meta.floats) check(exr_attr_set_float(ctx, part, k.c_str(), v), c, "cannot set " + k);
  check(exr_write_header(ctx), c, "cannot write the EXR header");
}

// A zlib stream encoder at a zip level: igzip's stateless level 1 (its hash tables in `levelBuffer`)
// or a libdeflate compressor.
class ZlibEncoder {
 public:
  explicit ZlibEncoder(int level) : deflate_(level > 1 ? libdeflate_alloc_compressor(level) : nullptr, libdeflate_free_compressor) {
    if (level < 1 || level > 9) throw RenderError("zip level " + std::to_string(level) + " is not one of 1–9");
    if (level > 1 && !deflate_) throw std::bad_alloc();
    if (level == 1) igzip_.emplace();
  }
  // The stream's size, or 0 if it does not fit in `capacity` bytes.
  size_t compress(const unsigned char* in, size_t n, unsigned char* out, size_t capacity) {
    if (deflate_) return libdeflate_zlib_compress(deflate_.get(), in, n, out, capacity);
    return igzip_->zlibStream(in, n, out, capacity);
  }

 private:
  std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)> deflate_;
  std::optional<IgzipLevel1> igzip_;
};

// What one thread needs to encode chunks: a row of floats, the packed chunk, the predictor's
// scratch, and a compressor (none for an uncompressed file). FrameVectors, not zero-filled: each
// is written before it is read.
struct Encoder {
  FrameVector<float> row, channels;  // an interleaved line; a line's channels, one after the other
  std::vector<float*> channelRows;   // where each channel's samples start in `channels`
  FrameVector<unsigned char> packed, scratch, delta;
  std::optional<ZlibEncoder> deflate;
};

}  // namespace

std::string exrCaptureDate() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[32];
  std::strftime(text, sizeof text, "%Y:%m:%d %H:%M:%S", &local);
  return text;
}

namespace {

// Rows y0..y1 of the window packed as OpenEXR stores a chunk: line by line, each channel's samples
// in name order, little-endian, in the channel's type. Each line's channels come from
// `lineChannels` if given (already in the file's types), else out of `convert`'s interleaved row.
void packChunk(const ImageFileSpec& spec, const std::vector<size_t>& order, const std::function<void(int y, float* row)>& convert,
               const LineChannelsFn& lineChannels, int y0, int y1, Encoder& e) {
  const size_t nch = spec.channels.size(), w = size_t(spec.width);
  unsigned char* out = e.packed.data();
  for (size_t c = 0; c < nch; ++c) e.channelRows[c] = e.channels.data() + c * w;
  for (int y = y0; y < y1; ++y) {
    if (lineChannels) {
      lineChannels(y, e.channelRows.data(), e.row.data());
      for (size_t c : order) {
        const size_t bytes = sampleBytes(spec.types[c]) * w;
        std::memcpy(out, e.channelRows[c], bytes);
        out += bytes;
      }
      continue;
    }
    convert(y, e.row.data());
    for (size_t c = 0; c < nch; ++c)
      for (size_t x = 0; x < w; ++x) e.channelRows[c][x] = e.row[x * nch + c];
    for (size_t c : order) {
      if (spec.types[c] == SampleType::Half) {
        // Little-endian, as the file stores it; `out` stays 2-byte aligned (every line's size is even).
        floatsToHalf(e.channelRows[c], reinterpret_cast<uint16_t*>(out), w);
        out += 2 * w;
      } else {  // float, or uint32 whose bits the float carries
        std::memcpy(out, e.channelRows[c], 4 * w);
        out += 4 * w;
      }
    }
  }
}

// A chunk as it is written: its bytes (allocated once, at the compressor's bound) and its length.
// A FrameVector, not zero-filled: the compressor writes a fraction of the bound, and zeroing the
// rest first touched 7.9 MB of pages per 4K image (sixteen chunks of 0.5 MB).
struct EncodedChunk {
  FrameVector<unsigned char> bytes;
  size_t size = 0;
};

// OpenEXR's zip predictor: the bytes split into even and odd halves, then each byte stored as the
// difference from the one before (+128). Lane loops (AVX2 and AVX-512 clones: byte shuffles).
GLINT_LANE_CLONES void zipPredictor(const unsigned char* __restrict raw, size_t bytes, unsigned char* __restrict split, unsigned char* __restrict delta) {
  const size_t half = (bytes + 1) / 2;
  for (size_t i = 0; i < bytes / 2; ++i) {
    split[i] = raw[2 * i];
    split[half + i] = raw[2 * i + 1];
  }
  if (bytes & 1) split[half - 1] = raw[bytes - 1];
  delta[0] = split[0];
  for (size_t i = 1; i < bytes; ++i) delta[i] = static_cast<unsigned char>(int(split[i]) - int(split[i - 1]) + 128);
}

// OpenEXR's zip: the predictor above, then a zlib stream. A chunk that does not shrink is stored
// as it is (the reader tells them apart by size).
void zipChunk(size_t bytes, Encoder& e, EncodedChunk& out) {
  const unsigned char* raw = e.packed.data();
  unsigned char* delta = e.delta.data();
  zipPredictor(raw, bytes, e.scratch.data(), delta);
  const size_t n = e.deflate->compress(delta, bytes, out.bytes.data(), out.bytes.size());
  if (n == 0 || n >= bytes) {
    std::memcpy(out.bytes.data(), raw, bytes);
    out.size = bytes;
  } else {
    out.size = n;
  }
}

}  // namespace

void writeExrChunks(OutputFile& file, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert, const LineChannelsFn& lineChannels) {
  std::vector<size_t> order(spec.channels.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return spec.channels[a] < spec.channels[b]; });  // strcmp order
  Context c(file);
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  init.user_data = &c;
  init.write_fn = writeToFile;
  init.error_handler_fn = recordError;
  check(exr_start_write(&c.ctx, file.target().c_str(), EXR_WRITE_FILE_DIRECTLY, &init), c, "cannot start writing " + file.target());
  writeHeader(c, spec, order);
  const bool zip = spec.compression != ExrCompression::None;
  const int lines = zip ? 16 : 1;
  size_t lineBytes = 0;
  for (SampleType t : spec.types) lineBytes += sampleBytes(t) * size_t(spec.width);
  tbb::enumerable_thread_specific<Encoder> encoders([&] {
    Encoder e;
    if (zip) e.deflate.emplace(spec.zipLevel);
    e.row.resize(size_t(spec.width) * (lineChannels ? 1 : spec.channels.size()));  // lineChannels' scratch, or convert's row
    e.channels.resize(size_t(spec.width) * spec.channels.size());
    e.channelRows.resize(spec.channels.size());  // pointed into `channels` by each packChunk
    e.packed.resize(lineBytes * size_t(lines));
    e.scratch.resize(lineBytes * size_t(lines));
    e.delta.resize(lineBytes * size_t(lines));
    return e;
  });
  const int chunks = (spec.height + lines - 1) / lines;
  // Room for the largest chunk's raw bytes: a stream that does not fit in them is not kept anyway.
  const size_t chunkBytes = lineBytes * size_t(lines);
  std::vector<EncodedChunk> encoded(size_t(std::min(chunks, kChunksPerBatch)));
  for (EncodedChunk& e : encoded) e.bytes.resize(chunkBytes);
  for (int k0 = 0; k0 < chunks; k0 += kChunksPerBatch) {
    const int k1 = std::min(chunks, k0 + kChunksPerBatch);
    tbb::parallel_for(k0, k1, [&](int k) {
      Encoder& e = encoders.local();
      const int y0 = k * lines, y1 = std::min(spec.height, y0 + lines);
      packChunk(spec, order, convert, lineChannels, y0, y1, e);
      const size_t bytes = lineBytes * size_t(y1 - y0);
      EncodedChunk& out = encoded[size_t(k - k0)];
      if (zip) {
        zipChunk(bytes, e, out);
      } else {
        std::memcpy(out.bytes.data(), e.packed.data(), bytes);
        out.size = bytes;
      }
    });
    for (int k = k0; k < k1; ++k) {
      const EncodedChunk& out = encoded[size_t(k - k0)];
      check(exr_write_scanline_chunk(c.ctx, 0, spec.y + k * lines, out.bytes.data(), out.size), c, "cannot write " + file.target());
    }
  }
  const exr_result_t rv = exr_finish(&c.ctx);
  c.ctx = nullptr;
  check(rv, c, "cannot finish writing " + file.target());
}

}  // namespace glint
