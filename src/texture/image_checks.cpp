#include "texture/image_checks.h"

#include <cctype>

#include <zlib.h>

#include "core/checked_math.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <sstream>

namespace glint {

bool isJpeg(const std::vector<unsigned char>& b) { return b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8; }

bool isPng(const std::vector<unsigned char>& b) {
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return b.size() >= 8 && std::equal(signature, signature + 8, b.begin());
}

bool isExr(const unsigned char* b, size_t n) { return n >= 4 && b[0] == 0x76 && b[1] == 0x2F && b[2] == 0x31 && b[3] == 0x01; }
bool isExr(const std::vector<unsigned char>& b) { return isExr(b.data(), b.size()); }

bool isRadiance(const std::vector<unsigned char>& b) {
  const auto starts = [&](const char* s) { return b.size() >= std::strlen(s) && std::equal(s, s + std::strlen(s), b.begin()); };
  return starts("#?RADIANCE") || starts("#?RGBE");
}

namespace {

// A JPEG segment's length field as libjpeg reads it. Under 2 (less than the field itself): an
// APPn, COM or DNL segment is taken as empty and the parse goes on right after the field
// (save_marker, skip_variable and get_interesting_appn all tolerate it), so 2 is returned; for
// any other segment it is an error that ends the parse, and the length is returned as it is.
size_t segmentLength(uint8_t marker, uint8_t high, uint8_t low) {
  const size_t length = (size_t(high) << 8) | low;
  const bool tolerated = (marker >= 0xE0 && marker <= 0xEF) || marker == 0xFE || marker == 0xDC;
  return length < 2 && tolerated ? 2 : length;
}

}  // namespace

std::string jpegStructureProblem(const std::vector<unsigned char>& b) {
  const size_t n = b.size();
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return {};  // not a JPEG: the decoder decides
  uint64_t width = 0, height = 0, scanBytes = 0;
  bool huffman = true;
  size_t i = 2;
  for (;;) {
    while (i < n && b[i] != 0xFF) ++i;  // stray bytes between segments are tolerated, as libjpeg does
    while (i < n && b[i] == 0xFF) ++i;  // fill bytes
    if (i >= n) return "the data ends before the end-of-image marker (a truncated file)";
    const uint8_t marker = b[i++];
    if (marker == 0xD9) break;                                           // end of image
    if (marker == 0x00 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // a stuffed FF00, markers without a length
    if (i + 2 > n) return "the data ends inside a segment header (a truncated file)";
    const size_t length = segmentLength(marker, b[i], b[i + 1]);
    if (length < 2) return {};  // corrupt: the decoder reports it
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC && i + 7 <= n) {  // a frame header
      height = (uint64_t(b[i + 3]) << 8) | b[i + 4];
      width = (uint64_t(b[i + 5]) << 8) | b[i + 6];
      huffman = marker < 0xC9;  // SOF9–SOF15 are arithmetic-coded
    }
    i += length;
    if (i > n) return "the data ends inside a segment (a truncated file)";
    if (marker == 0xDA) {  // a scan: entropy-coded data runs to the next marker that is not a restart or a stuffed 0xFF00
      const size_t start = i;
      while (i + 1 < n && !(b[i] == 0xFF && b[i + 1] != 0x00 && !(b[i + 1] >= 0xD0 && b[i + 1] <= 0xD7))) ++i;
      if (i + 1 >= n) return "the data ends inside a scan, before the end-of-image marker (a truncated file)";
      scanBytes += i - start;
    }
  }
  // Huffman coding spends at least one bit on every 8×8 block's DC coefficient, so a frame of
  // W×H pixels needs at least ⌈W/8⌉·⌈H/8⌉ / 8 bytes of scan data. Far less (a quarter of that
  // bound) is a forged or cut header: libjpeg would "decode" it as gigabytes of grey.
  const uint64_t blocks = ((width + 7) / 8) * ((height + 7) / 8);
  if (huffman && blocks > 0 && scanBytes * 32 < blocks) return tooFewBytes(width, height, "image data", scanBytes, blocks / 8);
  return {};
}

std::vector<unsigned char> jpegWithoutMetadata(const std::vector<unsigned char>& b) {
  const size_t n = b.size();
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return b;
  std::vector<unsigned char> out(b.begin(), b.begin() + 2);
  out.reserve(n);
  // The segments as libjpeg's next_marker finds them up to the first scan, so that no segment it
  // would hand OpenImageIO is passed over: bytes other than 0xFF skipped, any run of 0xFF fill
  // bytes before a marker code, a stuffed 0xFF00 skipped, TEM and RSTn read as markers without a
  // length. (Stopping at fill bytes once let a fuzzed APP13 behind them through.)
  size_t i = 2;
  while (i + 1 < n) {
    const uint8_t marker = b[i + 1];
    const bool noLength = marker == 0x00 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7);
    if (b[i] != 0xFF || marker == 0xFF || noLength) {  // a stray or fill byte, FF00, TEM, RSTn: kept, libjpeg reads past them
      out.push_back(b[i++]);
      if (b[i - 1] == 0xFF && noLength) out.push_back(b[i++]);
      continue;
    }
    if (marker == 0xDA || marker == 0xD9 || marker == 0xD8 || i + 4 > n) break;  // the scan or an end: it and the rest verbatim
    const size_t length = segmentLength(marker, b[i + 2], b[i + 3]);
    const bool metadata = marker == 0xE1 || marker == 0xEC || marker == 0xED;
    // Under 2 is an error to libjpeg that ends its parse: nothing after it is read. (Stopping at
    // an APP0 of length 0, which libjpeg reads on from, once let a fuzzed APP13 behind it through
    // to OpenImageIO's IPTC parser.)
    if (length < 2 || i + 2 + length > n) break;
    if (!metadata) out.insert(out.end(), b.begin() + std::ptrdiff_t(i), b.begin() + std::ptrdiff_t(i + 2 + length));
    i += 2 + length;
  }
  out.insert(out.end(), b.begin() + std::ptrdiff_t(std::min(i, n)), b.end());
  return out;
}

std::string tooFewBytes(uint64_t width, uint64_t height, const char* data, uint64_t have, uint64_t need) {
  if (have >= need) return {};
  return fmt::format("its header declares {}×{} pixels, but it holds only {} bytes of {} (at least {} are needed): a truncated or forged file", width,
                     height, have, data, need);
}

namespace {

uint32_t le16(const std::vector<unsigned char>& b, size_t i) { return uint32_t(b[i]) | uint32_t(b[i + 1]) << 8; }
uint32_t le32(const std::vector<unsigned char>& b, size_t i) { return le16(b, i) | le16(b, i + 2) << 16; }

std::string shortOf(const char* format, uint64_t width, uint64_t height, uint64_t have, uint64_t need) {
  const std::string problem = tooFewBytes(width, height, "pixel data", have, need);
  return problem.empty() ? problem : fmt::format("not a valid {} image: {}", format, problem);
}

// Binary PNM: the magic, width, height and (not P4) maxval as decimals between blanks and
// '#' comments, one blank, then the raster. Anything unusual: "" (the reader decides).
std::string pnmProblem(const std::vector<unsigned char>& b) {
  if (b.size() < 3 || b[0] != 'P' || (b[1] != '4' && b[1] != '5' && b[1] != '6')) return {};
  const int type = b[1] - '0';
  size_t i = 2;
  uint64_t v[3] = {0, 0, 0};
  for (int k = 0; k < (type == 4 ? 2 : 3); ++k) {
    for (;;) {  // blanks and comments before a number
      while (i < b.size() && std::isspace(b[i])) ++i;
      if (i >= b.size() || b[i] != '#') break;
      while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
    }
    const size_t from = i;
    while (i < b.size() && i - from < 9 && std::isdigit(b[i])) v[k] = v[k] * 10 + uint64_t(b[i++] - '0');
    if (i == from || i >= b.size() || !std::isspace(b[i])) return {};
  }
  ++i;  // the one blank before the raster
  const uint64_t width = v[0], height = v[1], maxval = type == 4 ? 1 : v[2];
  if (width == 0 || height == 0 || maxval == 0 || maxval > 65535) return {};
  const uint64_t sampleBits = type == 4 ? 1 : maxval < 256 ? 8 : 16;
  const uint64_t rowBytes = (width * (type == 6 ? 3 : 1) * sampleBits + 7) / 8;
  return shortOf("PNM", width, height, b.size() - std::min(i, b.size()), height * rowBytes);
}

// BMP with uncompressed rows, under the Windows (≥ 40-byte) or OS/2 (12-byte) header: rows of
// width · bits padded to 4 bytes, the last row's padding not counted (a lower bound whichever way
// the reader takes it), counted against the whole file (wherever its pixel data start).
std::string bmpProblem(const std::vector<unsigned char>& b) {
  if (b.size() < 26 || b[0] != 'B' || b[1] != 'M') return {};
  const uint32_t header = le32(b, 14);
  int64_t width, height;
  uint32_t bits, compression = 0;
  if (header == 12) {
    width = le16(b, 18), height = le16(b, 20), bits = le16(b, 24);
  } else if (header >= 40 && b.size() >= 34) {
    width = int32_t(le32(b, 18)), height = int32_t(le32(b, 22)), bits = le16(b, 28), compression = le32(b, 30);
  } else {
    return {};
  }
  if (compression != 0 && compression != 3 && compression != 6) return {};  // BI_RGB, BI_BITFIELDS, BI_ALPHABITFIELDS
  height = height < 0 ? -height : height;  // negative: rows top-down
  if (width <= 0 || height <= 0 || (bits != 1 && bits != 2 && bits != 4 && bits != 8 && bits != 16 && bits != 24 && bits != 32)) return {};
  // |height| ≤ 2^31 rows of at most 4 · (2^31 − 1) bytes: the bound stays under 2^64.
  const uint64_t row = (uint64_t(width) * bits + 7) / 8, padded = (uint64_t(width) * bits + 31) / 32 * 4;
  return shortOf("BMP", uint64_t(width), uint64_t(height), b.size(), (uint64_t(height) - 1) * padded + row);
}

// TGA (no signature: by name): colour-mapped, true-colour or grey, raw or run-length.
std::string tgaProblem(const std::vector<unsigned char>& b) {
  if (b.size() < 18) return {};
  const uint32_t mapType = b[1], type = b[2], width = le16(b, 12), height = le16(b, 14), depth = b[16];
  const bool rle = type >= 9;
  if (mapType > 1 || (type != 1 && type != 2 && type != 3 && type != 9 && type != 10 && type != 11)) return {};
  if (width == 0 || height == 0 || (depth != 8 && depth != 15 && depth != 16 && depth != 24 && depth != 32)) return {};
  const uint64_t texel = (depth + 7) / 8, texels = uint64_t(width) * height;
  const uint64_t need = rle ? (texels + 127) / 128 * (1 + texel) : texels * texel;
  return shortOf("TGA", width, height, b.size() - std::min<size_t>(b.size(), 18 + size_t(b[0])), need);
}

}  // namespace

std::string uncompressedImageProblem(const std::vector<unsigned char>& bytes, const std::string& extension) {
  if (std::string p = pnmProblem(bytes); !p.empty()) return p;
  if (std::string p = bmpProblem(bytes); !p.empty()) return p;
  return extension == ".tga" ? tgaProblem(bytes) : std::string();
}

std::string exrStructureProblem(const unsigned char* b, size_t n, uint64_t fileSize) {
  if (!isExr(b, n)) return {};
  const std::string past = n < fileSize ? fmt::format("the headers run past their first {} bytes", n) : std::string();
  if (n < 8) return past.empty() ? "the file ends inside its version field (a truncated file)" : past;
  const uint32_t version = uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24;
  const bool multipart = version & 0x1000;
  const size_t longest = (version & 0x400) ? 255 : 31;  // the "long names" flag
  // The length of the zero-terminated name at `at` (at most `longest` characters), or npos.
  const auto name = [&](size_t at) {
    for (size_t k = 0; k <= longest && at + k < n; ++k)
      if (b[at + k] == 0) return k;
    return std::string::npos;
  };
  size_t i = 8;
  for (int part = 0;; ++part) {
    for (int attribute = 0;; ++attribute) {
      if (i >= n) return past.empty() ? fmt::format("the file ends inside header {} (a truncated file)", part) : past;
      if (b[i] == 0) {  // the header's end
        ++i;
        break;
      }
      const size_t nameLength = name(i);
      if (nameLength == std::string::npos)
        return past.empty() || i + longest < n ? fmt::format("attribute {} of header {} has no name of at most {} characters", attribute, part, longest) : past;
      const std::string attributeName(reinterpret_cast<const char*>(b + i), nameLength);
      i += nameLength + 1;
      const size_t typeLength = name(i);
      if (typeLength == std::string::npos || typeLength == 0)
        return past.empty() || i + longest < n ? fmt::format("attribute \"{}\" has no type name of at most {} characters", attributeName, longest) : past;
      i += typeLength + 1;
      if (i + 4 > n) return past.empty() ? fmt::format("the file ends inside attribute \"{}\"'s size", attributeName) : past;
      const int32_t size = int32_t(uint32_t(b[i]) | uint32_t(b[i + 1]) << 8 | uint32_t(b[i + 2]) << 16 | uint32_t(b[i + 3]) << 24);
      i += 4;
      if (size < 0 || uint64_t(size) > fileSize - i)
        return fmt::format("attribute \"{}\" declares {} bytes, but {} remain in the file", attributeName, size, fileSize - i);
      if (uint64_t(size) > n - i) return past;
      i += size_t(size);
    }
    if (!multipart) return {};
    if (i >= n) return past.empty() ? fmt::format("the file ends after header {} (a truncated file)", part) : past;
    if (b[i] == 0) return {};  // the empty header that ends a multi-part file's headers
  }
}

std::string exrStructureProblem(const std::vector<unsigned char>& bytes) { return exrStructureProblem(bytes.data(), bytes.size(), bytes.size()); }

std::string pngStructureProblem(const std::vector<unsigned char>& b) {
  if (!isPng(b)) return {};
  size_t i = 8;
  uint64_t width = 0, height = 0, bitsPerPixel = 0, idatBytes = 0;
  for (int chunk = 0;; ++chunk) {
    if (i + 12 > b.size()) return fmt::format("the file ends inside chunk {} (a truncated file)", chunk);
    const uint64_t length = uint64_t(b[i]) << 24 | uint64_t(b[i + 1]) << 16 | uint64_t(b[i + 2]) << 8 | uint64_t(b[i + 3]);
    const std::string type(reinterpret_cast<const char*>(&b[i + 4]), 4);
    if (length > 0x7FFFFFFFu) return fmt::format("chunk {} ({}) declares {} bytes, more than PNG allows", chunk, type, length);
    if (i + 12 + length > b.size()) return fmt::format("the file ends inside chunk {} ({}): a truncated file", chunk, type);
    const uint32_t stored = uint32_t(b[i + 8 + length]) << 24 | uint32_t(b[i + 9 + length]) << 16 | uint32_t(b[i + 10 + length]) << 8 |
                            uint32_t(b[i + 11 + length]);
    const uint32_t crc = uint32_t(crc32(crc32(0, nullptr, 0), &b[i + 4], uInt(length + 4)));
    if (crc != stored) return fmt::format("chunk {} ({}) is damaged (its CRC does not match)", chunk, type);
    if (type == "IHDR" && length >= 13) {
      const unsigned char* h = &b[i + 8];
      width = uint64_t(h[0]) << 24 | uint64_t(h[1]) << 16 | uint64_t(h[2]) << 8 | h[3];
      height = uint64_t(h[4]) << 24 | uint64_t(h[5]) << 16 | uint64_t(h[6]) << 8 | h[7];
      const uint64_t samples = h[9] == 2 ? 3 : h[9] == 4 ? 2 : h[9] == 6 ? 4 : 1;  // RGB, grey + alpha, RGBA; grey or palette
      bitsPerPixel = samples * h[8];
    }
    if (type == "IDAT") idatBytes += length;
    if (type == "IEND") break;
    i += 12 + length;
  }
  // Deflate compresses at most about 1032:1, so the image data cannot expand to more than that
  // (each row is its pixels plus a filter byte). More is a forged header: a decompression bomb.
  const uint64_t raw = saturatingMul(height, 1 + (width * bitsPerPixel + 7) / 8);  // width < 2^32, bits ≤ 64: the row fits
  if (width > 0 && height > 0 && idatBytes * 1032 + 4096 < raw)
    return fmt::format("its header declares {}×{} pixels ({} bytes), more than its {} bytes of compressed data can hold (deflate expands at "
                       "most 1032:1): a truncated or forged file", width, height, raw, idatBytes);
  return {};
}

std::string condenseImageError(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
    if (line.empty() || line == "PNG library error") continue;
    lines.push_back(line);
  }
  std::string out;
  for (size_t i = 0; i < lines.size(); ++i) {
    const bool repeated = std::any_of(lines.begin(), lines.end(), [&](const std::string& other) {
      return &other != &lines[i] && other.size() > lines[i].size() && other.find(lines[i]) != std::string::npos;
    }) || std::find(lines.begin(), lines.begin() + ptrdiff_t(i), lines[i]) != lines.begin() + ptrdiff_t(i);
    if (repeated) continue;
    out += (out.empty() ? "" : "; ") + lines[i];
  }
  return out.empty() ? text : out;
}

}  // namespace glint
