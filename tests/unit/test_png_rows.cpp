// texture/png_rows, the plain-PNG rows read with ISA-L: on clean files, libpng's own rows, every
// byte, for each channel count, every filter type, sizes from 1 × 1 and image data split over
// many IDAT chunks; on files that are not clean, false (the caller then decodes with libpng).
#include <gtest/gtest.h>
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstring>
#include <optional>
#include <random>
#include <vector>

#include "texture/png_rows.h"

using namespace glint;

namespace {

void put32(std::vector<unsigned char>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(v >> s));
}

void chunk(std::vector<unsigned char>& file, const char* type, const std::vector<unsigned char>& data) {
  put32(file, uint32_t(data.size()));
  const size_t start = file.size();
  file.insert(file.end(), type, type + 4);
  file.insert(file.end(), data.begin(), data.end());
  put32(file, uint32_t(crc32(0, file.data() + start, uInt(file.size() - start))));
}

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

// An 8-bit PNG of `image` (channels 1–4: grey, grey+alpha, RGB, RGBA), each row filtered with
// filters[y] (written out here from the PNG specification), the zlib stream split into IDAT
// chunks of `idatBytes`. `filterByte` replaces row 1's filter byte when set.
std::vector<unsigned char> pngOf(const std::vector<uint8_t>& image, int w, int h, int channels, const std::vector<int>& filters, size_t idatBytes) {
  std::vector<unsigned char> raw;
  const size_t n = size_t(w) * size_t(channels);
  for (int y = 0; y < h; ++y) {
    raw.push_back(uint8_t(filters[size_t(y)]));
    for (size_t i = 0; i < n; ++i) {
      const int x = image[size_t(y) * n + i], a = i >= size_t(channels) ? image[size_t(y) * n + i - size_t(channels)] : 0;
      const int b = y > 0 ? image[size_t(y - 1) * n + i] : 0;
      const int c = y > 0 && i >= size_t(channels) ? image[size_t(y - 1) * n + i - size_t(channels)] : 0;
      const int predicted[5] = {0, a, b, (a + b) / 2, paeth(a, b, c)};
      raw.push_back(uint8_t(x - predicted[filters[size_t(y)] % 5]));
    }
  }
  uLongf zSize = compressBound(uLong(raw.size()));
  std::vector<unsigned char> z(zSize);
  EXPECT_EQ(compress2(z.data(), &zSize, raw.data(), uLong(raw.size()), 6), Z_OK);
  z.resize(zSize);
  std::vector<unsigned char> file = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'}, ihdr;
  put32(ihdr, uint32_t(w));
  put32(ihdr, uint32_t(h));
  const uint8_t type[5] = {0, 0, 4, 2, 6};
  ihdr.insert(ihdr.end(), {8, type[channels], 0, 0, 0});
  chunk(file, "IHDR", ihdr);
  for (size_t at = 0; at < z.size(); at += idatBytes)
    chunk(file, "IDAT", std::vector<unsigned char>(z.begin() + long(at), z.begin() + long(std::min(z.size(), at + idatBytes))));
  chunk(file, "IEND", {});
  return file;
}

struct Source {
  const std::vector<unsigned char>* file;
  size_t at = 0;
};

void readFromSource(png_structp p, png_bytep o, png_size_t n) {
  auto* s = static_cast<Source*>(png_get_io_ptr(p));
  if (n > s->file->size() - s->at) png_error(p, "past the end");
  std::memcpy(o, s->file->data() + s->at, n);
  s->at += n;
}

// The libpng calls in a frame of their own, which libpng's longjmp returns to: nothing here has a
// destructor or changes after setjmp.
bool readWithLibpng(png_structp png, png_infop info, Source* src, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, src, readFromSource);
  png_read_info(png, info);
  png_read_image(png, rows);
  return true;
}

// libpng's rows of `file`, as texture/png_decode asks for them; nothing if libpng fails.
std::optional<std::vector<uint8_t>> libpngRows(const std::vector<unsigned char>& file, int w, int h, int channels) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, [](png_structp p, png_const_charp) { png_longjmp(p, 1); },
                                           [](png_structp, png_const_charp) {});
  png_infop info = png_create_info_struct(png);
  Source src{&file};
  std::vector<uint8_t> out(size_t(w) * size_t(h) * size_t(channels));
  std::vector<png_bytep> rows(static_cast<size_t>(h));
  for (size_t y = 0; y < rows.size(); ++y) rows[y] = out.data() + y * size_t(w) * size_t(channels);
  const bool ok = readWithLibpng(png, info, &src, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) return std::nullopt;
  return out;
}

// Positions of the first IDAT chunk's length and data.
size_t firstIdat(const std::vector<unsigned char>& f) {
  for (size_t at = 8; at + 8 <= f.size();) {
    const uint32_t n = uint32_t(f[at]) << 24 | uint32_t(f[at + 1]) << 16 | uint32_t(f[at + 2]) << 8 | f[at + 3];
    if (std::memcmp(&f[at + 4], "IDAT", 4) == 0) return at;
    at += 12 + n;
  }
  return 0;
}

void fixCrc(std::vector<unsigned char>& f, size_t at) {
  const uint32_t n = uint32_t(f[at]) << 24 | uint32_t(f[at + 1]) << 16 | uint32_t(f[at + 2]) << 8 | f[at + 3];
  const uint32_t crc = uint32_t(crc32(0, &f[at + 4], uInt(n + 4)));
  for (int k = 0; k < 4; ++k) f[at + 8 + n + size_t(k)] = uint8_t(crc >> (24 - 8 * k));
}

}  // namespace

TEST(PngRows, PlainFilesGiveLibpngsRows) {
  std::mt19937 rng(3);
  int files = 0;
  for (int channels = 1; channels <= 4; ++channels)
    for (auto [w, h] : {std::pair{1, 1}, {2, 3}, {17, 9}, {300, 40}, {1000, 700}}) {
      std::vector<uint8_t> image(size_t(w) * size_t(h) * size_t(channels));
      for (size_t i = 0; i < image.size(); ++i) image[i] = uint8_t(i % 3 == 0 ? rng() : (i / 7) * 13 + rng() % 4);
      std::vector<int> filters(static_cast<size_t>(h));
      for (int& f : filters) f = int(rng() % 5);
      for (size_t idat : {size_t(1) << 20, size_t(97)}) {
        const std::vector<unsigned char> file = pngOf(image, w, h, channels, filters, idat);
        const auto want = libpngRows(file, w, h, channels);
        ASSERT_TRUE(want) << channels << " channels, " << w << "×" << h;
        ASSERT_TRUE(*want == image);  // the test's own encoder is right
        std::vector<uint8_t> ours(image.size(), 0xAB);
        ASSERT_TRUE(readPlainPngRows(file.data(), file.size(), w, h, channels, ours.data())) << channels << " channels, " << w << "×" << h;
        EXPECT_TRUE(ours == *want) << channels << " channels, " << w << "×" << h << ", IDATs of " << idat;
        ++files;
      }
    }
  EXPECT_EQ(files, 40);
}

// Each defect makes the fast path give up, whatever libpng then makes of the file.
TEST(PngRows, FilesThatAreNotCleanAreLeftToLibpng) {
  std::mt19937 rng(4);
  const int w = 64, h = 48, channels = 3;
  std::vector<uint8_t> image(size_t(w) * h * channels);
  for (uint8_t& v : image) v = uint8_t(rng());
  const std::vector<int> filters(h, 4);
  const std::vector<unsigned char> good = pngOf(image, w, h, channels, filters, 1000);
  std::vector<uint8_t> out(image.size());
  ASSERT_TRUE(readPlainPngRows(good.data(), good.size(), w, h, channels, out.data()));
  const size_t idat = firstIdat(good);
  auto refused = [&](const std::vector<unsigned char>& f, const char* what) {
    EXPECT_FALSE(readPlainPngRows(f.data(), f.size(), w, h, channels, out.data())) << what;
  };
  {
    auto f = good;
    const uint32_t n = uint32_t(f[idat]) << 24 | uint32_t(f[idat + 1]) << 16 | uint32_t(f[idat + 2]) << 8 | f[idat + 3];
    f[idat + 8 + n] ^= 1;  // the stored CRC alone is wrong: the data are sound
    refused(f, "IDAT CRC alone");
  }
  {
    auto f = good;
    f[idat + 8 + 10] ^= 0x40;  // a flipped bit: the CRC fails
    refused(f, "IDAT CRC");
    fixCrc(f, idat);  // a CRC that matches: the stream or its Adler-32 fails
    refused(f, "corrupt stream");
  }
  refused(std::vector<unsigned char>(good.begin(), good.begin() + long(good.size()) - 700), "truncated");
  refused(std::vector<unsigned char>(good.begin(), good.begin() + long(idat)), "no IDAT");
  {
    auto f = good;
    f[idat + 9] ^= 0x01;  // FLG: the header's check bits no longer hold, all else as it was
    fixCrc(f, idat);
    refused(f, "zlib header");
  }
  {
    auto f = good;
    f[idat + 8] = 0x88;  // CINFO 8, a 64 KB window, which zlib refuses; the check bits made to hold
    f[idat + 9] = uint8_t((f[idat + 9] & 0xE0) + (31 - (0x88 * 256 + (f[idat + 9] & 0xE0)) % 31) % 31);
    ASSERT_EQ((f[idat + 8] * 256 + f[idat + 9]) % 31, 0);
    fixCrc(f, idat);
    refused(f, "zlib window");
  }
  EXPECT_FALSE(readPlainPngRows(good.data(), good.size(), w, h + 1, channels, out.data())) << "stream ends before the image";
  EXPECT_FALSE(readPlainPngRows(good.data(), good.size(), w, h - 1, channels, out.data())) << "stream goes on past the image";
  {
    std::vector<int> bad = filters;
    bad[5] = 5;  // no such filter
    refused(pngOf(image, w, h, channels, bad, 1000), "filter type 5");
  }
  {
    // IDATs apart: a tEXt chunk between them.
    const auto split = pngOf(image, w, h, channels, filters, 2000);
    const size_t first = firstIdat(split);
    const uint32_t n = uint32_t(split[first]) << 24 | uint32_t(split[first + 1]) << 16 | uint32_t(split[first + 2]) << 8 | split[first + 3];
    std::vector<unsigned char> f(split.begin(), split.begin() + long(first + 12 + n));
    chunk(f, "tEXt", {'a', 0, 'b'});
    f.insert(f.end(), split.begin() + long(first + 12 + n), split.end());
    refused(f, "IDATs apart");
  }
  {
    // Bytes after the zlib stream, inside the last IDAT (its CRC right).
    auto f = pngOf(image, w, h, channels, filters, 1u << 20);
    const size_t at = firstIdat(f);
    uint32_t n = uint32_t(f[at]) << 24 | uint32_t(f[at + 1]) << 16 | uint32_t(f[at + 2]) << 8 | f[at + 3];
    f.insert(f.begin() + long(at + 8 + n), {1, 2, 3});
    n += 3;
    for (int k = 0; k < 4; ++k) f[at + size_t(k)] = uint8_t(n >> (24 - 8 * k));
    fixCrc(f, at);
    refused(f, "bytes after the stream");
  }
}
