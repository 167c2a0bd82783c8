#include "film/png_writer.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "core/diagnostics.h"
#include "core/lanes.h"
#include "core/output_file.h"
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

// PNG's Paeth predictor of the byte with a to its left, b above and c above-left, with `&` and
// selects instead of branches so that the loop over a row vectorises.
inline int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return (pa <= pb) & (pa <= pc) ? a : pb <= pc ? b : c;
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

// libpng's heuristic: the sum of a filtered row's bytes read as signed, in magnitude. In 32 bits,
// which vectorise where 64-bit sums did not: a row is at most 3 · 2^20 bytes of at most 128.
GLINT_LANE_CLONES uint32_t signedSum(const unsigned char* __restrict t, size_t n) {
  uint32_t sum = 0;
  for (size_t i = 0; i < n; ++i) sum += static_cast<uint32_t>(std::abs(static_cast<int>(static_cast<signed char>(t[i]))));
  return sum;
}

// Row `cur` filtered into out[0] = filter type, out[1…]: the filter of the five whose bytes sum
// smallest (signedSum), the first of equals.
void filterRow(const unsigned char* cur, const unsigned char* prev, size_t n, unsigned char* out, unsigned char* trial) {
  uint32_t best = UINT32_MAX;
  for (int f = 0; f < 5; ++f) {
    applyFilter(f, cur, prev, n, trial);
    const uint32_t sum = signedSum(trial, n);
    if (sum < best) {
      best = sum;
      out[0] = static_cast<unsigned char>(f);
      std::memcpy(out + 1, trial, n);
    }
  }
}

struct Strip {
  std::vector<unsigned char> deflated;
  uLong adler = 1;
  size_t rawBytes = 0;
};

// What one thread reuses from strip to strip: the rows being filtered, the filtered strip and
// the deflate state.
struct StripEncoder {
  std::vector<unsigned char> prev, cur, trial, filtered;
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
  e.trial.resize(n);
  e.filtered.resize((n + 1) * size_t(y1 - y0));
  if (y0 > 0) row(y0 - 1, e.prev.data());
  for (int y = y0; y < y1; ++y) {
    row(y, e.cur.data());
    filterRow(e.cur.data(), e.prev.data(), n, &e.filtered[(n + 1) * size_t(y - y0)], e.trial.data());
    std::swap(e.prev, e.cur);
  }
  s.rawBytes = e.filtered.size();
  s.adler = adler32_z(1L, e.filtered.data(), e.filtered.size());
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
