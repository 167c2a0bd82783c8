#include "texture/png_rows.h"

#include <emmintrin.h>
#include <isa-l/igzip_lib.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "core/png_paeth.h"

namespace glint {

namespace {

uint32_t be32(const unsigned char* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | uint32_t(p[3]); }

// The IDAT chunks' data, concatenated into `z`: they must follow one another, each with its CRC
// (libpng checks an IDAT's CRC too). False if there is none, or they do not.
bool gatherImageData(const unsigned char* file, size_t size, std::vector<unsigned char>& z) {
  bool seen = false;
  for (size_t at = 8; at + 12 <= size;) {
    const uint32_t n = be32(file + at);
    if (n > 0x7FFFFFFFu || n > size - at - 12) return false;  // PNG's limit, and the file's end
    const unsigned char* type = file + at + 4;
    if (std::memcmp(type, "IDAT", 4) != 0) {
      if (seen) return true;  // the first chunk after them
      at += 12 + size_t(n);
      continue;
    }
    if (uint32_t(crc32_z(crc32_z(0, type, 4), type + 4, n)) != be32(type + 4 + n)) return false;
    z.insert(z.end(), type + 4, type + 4 + n);
    seen = true;
    at += 12 + size_t(n);
  }
  return seen;  // a file that ends in its IDATs: the stream then shows whether they hold it all
}

// The zlib stream `z` inflated as rows of rowBytes + 1 bytes (a filter byte, then the row), a
// batch of at most 1 MB at a time (the whole image data is never held), each batch handed to
// take(batch, first row, rows). False unless the stream holds exactly `height` rows, its Adler-32
// right, nothing after it.
template <class Take>
bool inflateRows(const std::vector<unsigned char>& z, size_t rowBytes, int height, Take&& take) {
  if (z.size() < 6 || z.size() > UINT32_MAX || rowBytes + 1 > UINT32_MAX) return false;
  // zlib's own header checks (inflate.c): deflate, a window of at most 32 KB, no preset
  // dictionary, the check bits.
  const unsigned cmf = z[0], flg = z[1];
  if ((cmf & 15u) != 8 || (cmf >> 4) > 7 || (flg & 0x20u) != 0 || ((cmf << 8) | flg) % 31 != 0) return false;
  inflate_state state;
  isal_inflate_init(&state);
  state.crc_flag = ISAL_ZLIB;  // the header parsed, the Adler-32 verified
  state.next_in = const_cast<unsigned char*>(z.data());
  state.avail_in = uint32_t(z.size());
  const int batch = int(std::clamp<size_t>((size_t(1) << 20) / (rowBytes + 1), 1, size_t(height)));
  std::vector<unsigned char> buffer(size_t(batch) * (rowBytes + 1));
  for (int y = 0; y < height; y += batch) {
    const int rows = std::min(batch, height - y);
    state.next_out = buffer.data();
    state.avail_out = uint32_t(size_t(rows) * (rowBytes + 1));
    while (state.avail_out > 0) {
      const uint32_t out = state.avail_out, in = state.avail_in;
      if (isal_inflate(&state) != ISAL_DECOMP_OK) return false;
      if (state.block_state == ISAL_BLOCK_FINISH && state.avail_out > 0) return false;  // the stream ends before the image
      if (state.avail_out == out && state.avail_in == in) return false;                 // it is cut off: no progress
    }
    if (!take(buffer.data(), y, rows)) return false;
  }
  // The stream must end here: its trailer read and checked, not one byte more.
  unsigned char extra = 0;
  state.next_out = &extra;
  state.avail_out = 1;
  while (state.block_state != ISAL_BLOCK_FINISH) {
    const uint32_t in = state.avail_in;
    if (isal_inflate(&state) != ISAL_DECOMP_OK || state.avail_out == 0) return false;  // a byte past the image
    if (state.block_state != ISAL_BLOCK_FINISH && state.avail_in == in) return false;  // cut off before its end
  }
  return state.avail_in == 0;
}

// A Paeth row of 3 or 4 bytes per pixel, one pixel per step in 16-bit SSE2 lanes (libpng's
// filter_sse2_intrinsics.c does the same). Why: the filter is serial along the row through the
// left pixel, and the byte loop's chain per pixel was about twice as long as this one's, which
// does all channels of a pixel at once (a real asset's normal map is all Paeth rows:
// docs/PERFORMANCE.md). The same bytes as paeth(): with p = a + b − c, p − a = b − c,
// p − b = a − c and p − c = (b − c) + (a − c); the smallest distance picks a, then b, then c.
template <size_t bpp>
void paethRow(const unsigned char* in, const uint8_t* prev, uint8_t* cur, size_t n) {
  static_assert(bpp == 3 || bpp == 4);
  const __m128i zero = _mm_setzero_si128();
  // A pixel's bytes in 16-bit lanes. Whole words (sizes fixed, so the copies are single moves):
  // but for the last pixel, a 3-byte pixel's word ends inside its row; its fourth lane is never
  // stored, and no lane reads another.
  auto load = [&]<size_t bytes>(const uint8_t* p) {
    uint32_t v = 0;
    std::memcpy(&v, p, bytes);
    return _mm_unpacklo_epi8(_mm_cvtsi32_si128(int(v)), zero);
  };
  auto abs16 = [](__m128i v) { return _mm_max_epi16(v, _mm_sub_epi16(_mm_setzero_si128(), v)); };
  __m128i a = zero, c = zero;  // left of the first pixel: zeros, as above-left
  auto pixel = [&]<size_t bytes>(size_t i) {
    const __m128i b = load.template operator()<bytes>(prev + i);
    const __m128i pa = _mm_sub_epi16(b, c), pb = _mm_sub_epi16(a, c);
    const __m128i pc = abs16(_mm_add_epi16(pa, pb));
    const __m128i da = abs16(pa), db = abs16(pb);
    const __m128i least = _mm_min_epi16(_mm_min_epi16(da, db), pc);
    const __m128i isA = _mm_cmpeq_epi16(da, least), isB = _mm_cmpeq_epi16(db, least);
    const __m128i bOrC = _mm_or_si128(_mm_and_si128(isB, b), _mm_andnot_si128(isB, c));
    const __m128i nearest = _mm_or_si128(_mm_and_si128(isA, a), _mm_andnot_si128(isA, bOrC));
    // The byte sum mod 256 in each 16-bit lane's low byte (both high bytes are 0), and back to 16 bits.
    a = _mm_and_si128(_mm_add_epi8(nearest, load.template operator()<bytes>(in + i)), _mm_set1_epi16(0xFF));
    const uint32_t out = uint32_t(_mm_cvtsi128_si32(_mm_packus_epi16(a, a)));
    std::memcpy(cur + i, &out, bytes);  // a 3-byte pixel's fourth byte: the next one's, written next
    c = b;
  };
  size_t i = 0;
  for (; i + 4 <= n; i += bpp) pixel.template operator()<4>(i);
  for (; i < n; i += bpp) pixel.template operator()<bpp>(i);
}

// Rows y0 … y0 + count − 1 of `filtered` (each a filter byte, then width · bpp bytes) unfiltered
// into `image`; zeros above the first row and left of each row's first pixel. bpp is a constant,
// so that the loops of the filters that read the left neighbour (serial along the row) and of Up
// (which vectorises) are specialised for it.
template <size_t bpp>
bool unfilter(const unsigned char* filtered, int width, int y0, int count, const std::vector<uint8_t>& zeros, uint8_t* image) {
  const size_t n = size_t(width) * bpp;
  for (int y = y0; y < y0 + count; ++y, filtered += n + 1) {
    const unsigned char* in = filtered + 1;
    uint8_t* __restrict cur = image + size_t(y) * n;
    const uint8_t* __restrict prev = y > 0 ? cur - n : zeros.data();
    switch (filtered[0]) {
      case 0: std::memcpy(cur, in, n); break;
      case 1:
        for (size_t i = 0; i < bpp; ++i) cur[i] = in[i];
        for (size_t i = bpp; i < n; ++i) cur[i] = uint8_t(in[i] + cur[i - bpp]);
        break;
      case 2: for (size_t i = 0; i < n; ++i) cur[i] = uint8_t(in[i] + prev[i]); break;
      case 3:
        for (size_t i = 0; i < bpp; ++i) cur[i] = uint8_t(in[i] + (prev[i] >> 1));
        for (size_t i = bpp; i < n; ++i) cur[i] = uint8_t(in[i] + ((cur[i - bpp] + prev[i]) >> 1));
        break;
      case 4:
        if constexpr (bpp >= 3) {
          paethRow<bpp>(in, prev, cur, n);
          break;
        }
        for (size_t i = 0; i < bpp; ++i) cur[i] = uint8_t(in[i] + prev[i]);  // Paeth(0, b, 0) = b
        for (size_t i = bpp; i < n; ++i) cur[i] = uint8_t(in[i] + paeth(cur[i - bpp], prev[i], prev[i - bpp]));
        break;
      default: return false;  // libpng: "bad adaptive filter value"
    }
  }
  return true;
}

}  // namespace

bool readPlainPngRows(const unsigned char* file, size_t size, int width, int height, int channels, uint8_t* rows) {
  if (width < 1 || height < 1 || channels < 1 || channels > 4) return false;
  std::vector<unsigned char> z;
  if (!gatherImageData(file, size, z)) return false;
  const size_t rowBytes = size_t(width) * size_t(channels);
  const std::vector<uint8_t> zeros(rowBytes, 0);
  return inflateRows(z, rowBytes, height, [&](const unsigned char* filtered, int y0, int count) {
    switch (channels) {
      case 1: return unfilter<1>(filtered, width, y0, count, zeros, rows);
      case 2: return unfilter<2>(filtered, width, y0, count, zeros, rows);
      case 3: return unfilter<3>(filtered, width, y0, count, zeros, rows);
      default: return unfilter<4>(filtered, width, y0, count, zeros, rows);
    }
  });
}

}  // namespace glint
