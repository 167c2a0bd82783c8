#include "film/png_writer.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "core/diagnostics.h"
#include "core/output_file.h"

namespace glint {

namespace {

// Rows per independently deflated strip, and strips compressed at once before their bytes are
// written as one IDAT chunk (memory stays a few strips, whatever the image's size).
constexpr int kStripRows = 64;
constexpr int kStripsPerBatch = 8;
// zlib's level 3: see docs/PERFORMANCE.md ("The preview PNG") for the sizes and times measured.
constexpr int kLevel = 3;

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

unsigned char paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return static_cast<unsigned char>(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// Row `cur` (its predecessor `prev`, zeros above the first row) filtered into out[0] = filter
// type, out[1…]: the filter of the five whose bytes, read as signed, sum smallest in magnitude.
// Each filter is its own loop (the first three vectorize); a, b, c are the bytes to the left,
// above and above-left, 0 outside the row.
void filterRow(const unsigned char* cur, const unsigned char* prev, size_t n, unsigned char* out, unsigned char* trial) {
  auto left = [&](const unsigned char* r, size_t i) { return i >= 3 ? r[i - 3] : 0; };
  auto apply = [&](int f, unsigned char* t) {
    switch (f) {
      case 0: std::memcpy(t, cur, n); break;
      case 1: for (size_t i = 0; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - left(cur, i)); break;
      case 2: for (size_t i = 0; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - prev[i]); break;
      case 3: for (size_t i = 0; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - ((left(cur, i) + prev[i]) >> 1)); break;
      default: for (size_t i = 0; i < n; ++i) t[i] = static_cast<unsigned char>(cur[i] - paeth(left(cur, i), prev[i], left(prev, i)));
    }
  };
  uint64_t best = UINT64_MAX;
  for (int f = 0; f < 5; ++f) {
    apply(f, trial);
    uint64_t sum = 0;
    for (size_t i = 0; i < n; ++i) sum += static_cast<uint64_t>(std::abs(static_cast<int>(static_cast<signed char>(trial[i]))));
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

// Rows y0..y1 filtered and deflated as a raw stream: sync-flushed (byte-aligned, ready to be
// followed by the next strip's stream) unless it is the image's last strip.
void encodeStrip(int width, int y0, int y1, bool last, const std::function<void(int, unsigned char*)>& row, Strip& s) {
  const size_t n = size_t(width) * 3;
  std::vector<unsigned char> prev(n, 0), cur(n), trial(n), filtered((n + 1) * size_t(y1 - y0));
  if (y0 > 0) row(y0 - 1, prev.data());
  for (int y = y0; y < y1; ++y) {
    row(y, cur.data());
    filterRow(cur.data(), prev.data(), n, &filtered[(n + 1) * size_t(y - y0)], trial.data());
    std::swap(prev, cur);
  }
  s.rawBytes = filtered.size();
  s.adler = adler32_z(1L, filtered.data(), filtered.size());
  z_stream z{};
  if (deflateInit2(&z, kLevel, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw RenderError("cannot start zlib's deflate");
  s.deflated.resize(deflateBound(&z, uLong(filtered.size())) + 16);
  z.next_in = filtered.data();
  z.avail_in = uInt(filtered.size());
  z.next_out = s.deflated.data();
  z.avail_out = uInt(s.deflated.size());
  const int rv = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  s.deflated.resize(s.deflated.size() - z.avail_out);
  deflateEnd(&z);
  if (rv != (last ? Z_STREAM_END : Z_OK)) throw RenderError("zlib's deflate failed");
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
  writeFileAtomically(path, [&](OutputFile& file) {
    writeHeader(file, width, height, text);
    const int strips = (height + kStripRows - 1) / kStripRows;
    uLong adler = 1;
    std::vector<Strip> batch(size_t(std::min(strips, kStripsPerBatch)));
    for (int k0 = 0; k0 < strips; k0 += kStripsPerBatch) {
      const int k1 = std::min(strips, k0 + kStripsPerBatch);
      tbb::parallel_for(k0, k1, [&](int k) {
        encodeStrip(width, k * kStripRows, std::min(height, (k + 1) * kStripRows), k == strips - 1, row, batch[size_t(k - k0)]);
      });
      // One IDAT per batch: the zlib header (deflate, 32 KB window, level 2–5) before the first
      // strip, the combined Adler-32 after the last.
      std::vector<unsigned char> idat;
      if (k0 == 0) idat.insert(idat.end(), {0x78, 0x5E});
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
