#include "film/png_writer.h"

#include <isa-l/igzip_lib.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "core/diagnostics.h"
#include "core/large_buffer.h"
#include "core/lanes.h"
#include "core/output_file.h"
#include "core/png_paeth.h"
#include "film/igzip_level1.h"

namespace glint {

namespace {

// Rows per independently deflated strip, and strips compressed at once before their bytes are
// written as one IDAT chunk (memory stays a few strips, whatever the image's size).
constexpr int kStripRows = 64;
constexpr int kStripsPerBatch = 8;

void put32(std::vector<unsigned char>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(v >> s));
}

void writeChunk(OutputFile& file, const char type[5], const unsigned char* data, size_t size) {
  std::vector<unsigned char> head;
  put32(head, static_cast<uint32_t>(size));
  head.insert(head.end(), type, type + 4);
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(type), 4);
  if (size) crc = crc32_z(crc, data, size);  // crc32 of a null buffer restarts at 0
  std::vector<unsigned char> tail;
  put32(tail, static_cast<uint32_t>(crc));
  file.write(head.data(), head.size());
  if (size) file.write(data, size);
  file.write(tail.data(), tail.size());
}

// Row `cur` (its predecessor `prev`, zeros above the first row) under filter f into t: a, b, c
// are the bytes to the left, above and above-left, 0 outside the row, so the first pixel's three
// bytes are their own loop and the rest read cur[i − 3] without a test. Each loop vectorises.
GLINT_LANE_CLONES void applyFilter(int f, const unsigned char* __restrict cur, const unsigned char* __restrict prev, size_t n,
                                   unsigned char* __restrict t) {
  const size_t head = std::min<size_t>(3, n);
  switch (f) {
    case 0: std::memcpy(t, cur, n); break;
    case 1:
      for (size_t i = 0; i < head; ++i) t[i] = cur[i];
      for (size_t i = 3; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - cur[i - 3]);
      break;
    case 2: for (size_t i = 0; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - prev[i]); break;
    case 3:
      for (size_t i = 0; i < head; ++i) t[i] = static_cast<unsigned char>(cur[i] - (prev[i] >> 1));
      for (size_t i = 3; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - ((cur[i - 3] + prev[i]) >> 1));
      break;
    default:
      for (size_t i = 0; i < head; ++i) t[i] = static_cast<unsigned char>(cur[i] - paeth(0, prev[i], 0));
      for (size_t i = 3; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - paeth(cur[i - 3], prev[i], prev[i - 3]));
  }
}

// A filtered byte t read as signed, in magnitude: min(t, −t) as bytes (128 stays 128).
inline uint16_t magnitude(unsigned char t) {
  const unsigned char negated = static_cast<unsigned char>(0 - t);
  return t < negated ? t : negated;
}

}  // namespace

// The five sums in one pass that writes no filtered byte. Why: trying the filters one by one
// wrote and re-read the row five times and copied each better one, 2.6 × the time of this pass
// (docs/PERFORMANCE.md). Blocks of 256 bytes sum in 16 bits (at most 256 · 128 = 32768), twice
// as many lanes as 32-bit sums.
GLINT_LANE_CLONES void pngFilterSums(const unsigned char* __restrict cur, const unsigned char* __restrict prev, size_t n,
                                     uint32_t (&sums)[5]) {
  const size_t head = std::min<size_t>(3, n);
  uint32_t s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (size_t i = 0; i < head; ++i) {  // a = c = 0: the bytes left of the row
    const unsigned char x = cur[i], b = prev[i];
    s0 += magnitude(x);
    s1 += magnitude(x);
    s2 += magnitude(static_cast<unsigned char>(x - b));
    s3 += magnitude(static_cast<unsigned char>(x - (b >> 1)));
    s4 += magnitude(static_cast<unsigned char>(x - paeth(0, b, 0)));
  }
  for (size_t i0 = head; i0 < n; i0 += 256) {
    const size_t i1 = std::min(n, i0 + 256);
    uint16_t t0 = 0, t1 = 0, t2 = 0, t3 = 0, t4 = 0;
    for (size_t i = i0; i < i1; ++i) {
      const unsigned char x = cur[i], b = prev[i], a = cur[i - 3], c = prev[i - 3];
      t0 = uint16_t(t0 + magnitude(x));
      t1 = uint16_t(t1 + magnitude(static_cast<unsigned char>(x - a)));
      t2 = uint16_t(t2 + magnitude(static_cast<unsigned char>(x - b)));
      t3 = uint16_t(t3 + magnitude(static_cast<unsigned char>(x - ((a + b) >> 1))));
      t4 = uint16_t(t4 + magnitude(static_cast<unsigned char>(x - paeth(a, b, c))));
    }
    s0 += t0, s1 += t1, s2 += t2, s3 += t3, s4 += t4;
  }
  sums[0] = s0, sums[1] = s1, sums[2] = s2, sums[3] = s3, sums[4] = s4;
}

void filterPngRow(const unsigned char* cur, const unsigned char* prev, size_t n, unsigned char* out) {
  uint32_t sums[5];
  pngFilterSums(cur, prev, n, sums);
  int best = 0;
  for (int f = 1; f < 5; ++f)
    if (sums[f] < sums[best]) best = f;
  out[0] = static_cast<unsigned char>(best);
  applyFilter(best, cur, prev, n, out + 1);
}

namespace {

// Buffers are FrameVectors (not zero-filled): a strip's deflate room is 1.125 × its rows, of which
// igzip writes a fraction, and zeroing it first touched 6.6 MB of pages per preview.
struct Strip {
  FrameVector<unsigned char> deflated;
  uLong adler = 1;
  size_t rawBytes = 0;
};

// What one thread reuses from strip to strip: the rows being filtered, the filtered strip and
// the deflate state.
struct StripEncoder {
  std::vector<unsigned char> prev, cur;
  FrameVector<unsigned char> filtered;  // every byte written by the filters
  IgzipLevel1 igzip;
};

// Rows y0..y1 filtered, then deflated as a raw stream by Intel ISA-L's igzip, level 1, into
// s.deflated: sync-flushed (byte-aligned, ready to be followed by the next strip's stream) unless
// it is the image's last. igzip level 1 rather than zlib: on the 4K previews zlib's level 3 was
// about 40 % of the PNG's CPU (docs/PERFORMANCE.md, "The preview's codes from a table").
void encodeStrip(int width, int y0, int y1, bool last, const std::function<void(int, unsigned char*)>& row, StripEncoder& e, Strip& s) {
  const size_t n = size_t(width) * 3;
  e.prev.assign(n, 0);
  e.cur.resize(n);
  e.filtered.resize((n + 1) * size_t(y1 - y0));
  if (y0 > 0) row(y0 - 1, e.prev.data());
  for (int y = y0; y < y1; ++y) {
    row(y, e.cur.data());
    filterPngRow(e.cur.data(), e.prev.data(), n, &e.filtered[(n + 1) * size_t(y - y0)]);
    std::swap(e.prev, e.cur);
  }
  s.rawBytes = e.filtered.size();
  s.adler = isal_adler32(1, e.filtered.data(), e.filtered.size());  // ISA-L's, vectorised: zlib's was 3 × slower here
  // Room for stored blocks and more (a strip is at most 64 rows of 3 · 2^20 + 1 bytes: igzip's 32-bit counts hold it).
  s.deflated.resize(s.rawBytes + s.rawBytes / 8 + 4096);
  const size_t size = e.igzip.rawStream(e.filtered.data(), s.rawBytes, last, s.deflated.data(), s.deflated.size());
  if (size == 0) throw RenderError("igzip's deflate of the PNG failed");
  s.deflated.resize(size);
}

void writeHeader(OutputFile& file, int width, int height, const std::vector<std::pair<std::string, std::string>>& text) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  file.write(kSignature, 8);
  std::vector<unsigned char> ihdr;
  put32(ihdr, uint32_t(width));
  put32(ihdr, uint32_t(height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filters, no interlace
  writeChunk(file, "IHDR", ihdr.data(), ihdr.size());
  // What libpng writes for sRGB: gamma 1/2.2 (45455 / 100000), the sRGB chunk (intent 3, as
  // OpenImageIO's writer set it), and the sRGB primaries and D65 white point.
  std::vector<unsigned char> gama, chrm;
  put32(gama, 45455);
  writeChunk(file, "gAMA", gama.data(), gama.size());
  const unsigned char intent = 3;
  writeChunk(file, "sRGB", &intent, 1);
  for (uint32_t v : {31270u, 32900u, 64000u, 33000u, 30000u, 60000u, 15000u, 6000u}) put32(chrm, v);
  writeChunk(file, "cHRM", chrm.data(), chrm.size());
  for (const auto& [k, v] : text) {
    std::vector<unsigned char> t(k.begin(), k.end());
    t.push_back(0);
    t.insert(t.end(), v.begin(), v.end());
    writeChunk(file, "tEXt", t.data(), t.size());
  }
}

}  // namespace

void writePngRgb8(const std::string& path, int width, int height, const std::vector<std::pair<std::string, std::string>>& text,
                  const std::function<void(int y, unsigned char* rgb)>& row) {
  // The 32-bit sums and igzip's 32-bit counts hold rows far wider than a film's 16384 pixels.
  if (width < 1 || height < 1 || width > (1 << 20)) throw RenderError(path + ": a PNG of " + std::to_string(width) + " × " + std::to_string(height) + " pixels is not written");
  writeFileAtomically(path, [&](OutputFile& file) {
    writeHeader(file, width, height, text);
    const int strips = (height + kStripRows - 1) / kStripRows;
    uLong adler = 1;
    std::vector<Strip> batch(size_t(std::min(strips, kStripsPerBatch)));
    tbb::enumerable_thread_specific<StripEncoder> encoders;
    for (int k0 = 0; k0 < strips; k0 += kStripsPerBatch) {
      const int k1 = std::min(strips, k0 + kStripsPerBatch);
      tbb::parallel_for(k0, k1, [&](int k) {
        encodeStrip(width, k * kStripRows, std::min(height, (k + 1) * kStripRows), k == strips - 1, row, encoders.local(),
                    batch[size_t(k - k0)]);
      });
      // One IDAT per batch: the zlib header (deflate, 32 KB window, the fastest level) before the
      // first strip, the combined Adler-32 after the last.
      std::vector<unsigned char> idat;
      if (k0 == 0) idat.insert(idat.end(), {0x78, 0x01});
      for (int k = k0; k < k1; ++k) {
        const Strip& s = batch[size_t(k - k0)];
        idat.insert(idat.end(), s.deflated.begin(), s.deflated.end());
        adler = adler32_combine(adler, s.adler, z_off_t(s.rawBytes));
      }
      if (k1 == strips) put32(idat, uint32_t(adler));
      writeChunk(file, "IDAT", idat.data(), idat.size());
    }
    writeChunk(file, "IEND", nullptr, 0);
  });
}

}  // namespace glint
