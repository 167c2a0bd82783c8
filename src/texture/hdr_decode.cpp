// Radiance RGBE (.hdr) textures, as OpenImageIO 2.4's reader (hdrinput.cpp) decodes them
// (texture/direct_decode.h): three float channels, linear, each texel mantissa × 2^(e − 136) as
// OpenImageIO's table has it (no half-step offset: [0, 1] stays in [0, 1]), rows in file order whatever the size line's
// orientation says, the first number of that line the height.
//
// The header is read as the reader reads it — lines of at most 127 bytes plus one, up to 100 of
// them before the blank line, FORMAT=32-bit_rle_rgbe required — but only a size line written the
// usual way ("-Y 512 +X 1024", any of the eight axis orders) is taken; any other, and every file
// the reader would fail on (truncated or bad run-length data), is left to the module, which says
// what is wrong. Before either, the loader refuses a file whose data are too few bytes for the size
// its header declares (radianceStructureProblem), which both would otherwise allocate in full.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "texture/direct_decode.h"
#include "texture/image_checks.h"

namespace glint {

namespace {

struct Cursor {
  const std::vector<unsigned char>& bytes;
  size_t pos = 0;
  size_t left() const { return bytes.size() - pos; }
  // The reader's fgets: up to 128 bytes, cut after the first newline among them.
  std::string_view line() {
    const size_t n = std::min<size_t>(128, left());
    std::string_view v(reinterpret_cast<const char*>(bytes.data()) + pos, n);
    const size_t nl = v.find('\n');
    if (nl != std::string_view::npos) v = v.substr(0, nl + 1);
    pos += v.size();
    return v;
  }
};

// "<sign><axis> <digits> <sign><axis> <digits>\n" with one Y and one X axis: the height (the first
// number) and width, or nothing.
std::optional<std::pair<int, int>> usualSizeLine(std::string_view s) {
  const auto axis = [&](size_t at) { return s.size() > at + 1 && (s[at] == '-' || s[at] == '+') ? s[at + 1] : '\0'; };
  const auto number = [&](size_t& at) -> std::optional<int> {
    int64_t v = 0;
    const size_t from = at;
    while (at < s.size() && at - from < 9 && s[at] >= '0' && s[at] <= '9') v = v * 10 + (s[at++] - '0');
    if (at == from || (at < s.size() && s[at] >= '0' && s[at] <= '9')) return std::nullopt;
    return int(v);
  };
  const char first = axis(0);
  if ((first != 'Y' && first != 'X') || s.size() < 3 || s[2] != ' ') return std::nullopt;
  size_t at = 3;
  const auto a = number(at);
  if (!a || at + 3 > s.size() || s[at] != ' ') return std::nullopt;
  const char second = axis(at + 1);
  if (second != (first == 'Y' ? 'X' : 'Y') || at + 3 >= s.size() || s[at + 3] != ' ') return std::nullopt;
  at += 4;
  const auto b = number(at);
  if (!b || at + 1 != s.size() || s[at] != '\n') return std::nullopt;
  return std::make_pair(*a, *b);
}

// The header up to the pixels: its size line, or nothing where the reader would fail first.
std::optional<std::string_view> readSizeLine(Cursor& in) {
  if (in.line().empty()) return std::nullopt;  // the program type ("#?RADIANCE"), not checked
  std::string_view line = in.line();
  if (line.empty()) return std::nullopt;
  bool format = false;
  for (int n = 0; n < 100; ++n) {  // the reader's safety limit
    if (line[0] == '\n') break;
    format |= line == "FORMAT=32-bit_rle_rgbe\n";  // GAMMA and EXPOSURE say nothing about float texels
    line = in.line();
    if (line.empty()) return std::nullopt;
  }
  if (!format || line != "\n") return std::nullopt;
  return in.line();
}

// The header up to the pixels: the size, or nothing where the reader would fail or the size line
// is unusual.
std::optional<std::pair<int, int>> readHeader(Cursor& in) {
  const auto line = readSizeLine(in);
  return line ? usualSizeLine(*line) : std::nullopt;
}

// The size the reader itself takes from a size line, usual or not: its sscanf of the eight axis
// orders (any run of blanks where the pattern has one, anything after the second number), the
// first number the height. The same glibc sscanf, so the same numbers for any bytes.
std::optional<std::pair<int, int>> readerSize(std::string_view line) {
  const std::string text(line);  // NUL-terminated for sscanf
  for (const char* order : {"-Y %d +X %d", "-Y %d -X %d", "+Y %d -X %d", "+Y %d +X %d", "+X %d -Y %d", "+X %d +Y %d", "-X %d +Y %d", "-X %d -Y %d"}) {
    int first = 0, second = 0;
    if (std::sscanf(text.c_str(), order, &first, &second) == 2) return std::make_pair(first, second);
  }
  return std::nullopt;
}

// OpenImageIO's scale for exponent e: its table of 2^(e − 136) is written as 8-digit decimals,
// and some of those are a float next to the power of two, not the power itself (e = 40 is one),
// so the table is made the same way: each power printed to 8 significant digits and read back as
// a float, as the compiler read the table's literals. Every power is a finite float (2^-136 a
// subnormal, 2^119 the largest).
const std::array<float, 256>& exponentScales() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int e = 0; e < 256; ++e) {
      char text[32];
      std::snprintf(text, sizeof text, "%.8g", std::ldexp(1.0, e - 136));
      t[size_t(e)] = std::strtof(text, nullptr);
    }
    return t;
  }();
  return table;
}

// Mantissa × scale (exact: an 8-bit integer times a float near a power of two); e = 0 is black.
void toFloat(const unsigned char rgbe[4], float* out) {
  const float f = exponentScales()[rgbe[3]];
  for (int c = 0; c < 3; ++c) out[c] = rgbe[3] ? float(rgbe[c]) * f : 0.0f;
}

bool readFlat(Cursor& in, float* out, size_t texels) {
  if (texels > in.left() / 4) return false;
  for (size_t i = 0; i < texels; ++i, in.pos += 4) toFloat(&in.bytes[in.pos], out + 3 * i);
  return true;
}

// One row (RGBE_ReadPixels_RLE for one scanline): new-style run-length encoding per channel when
// the row starts 2 2 w, else flat texels.
bool readRow(Cursor& in, float* out, size_t width, std::vector<unsigned char>& row) {
  if (width < 8 || width > 0x7fff) return readFlat(in, out, width);
  if (in.left() < 4) return false;
  const unsigned char* head = &in.bytes[in.pos];
  if (head[0] != 2 || head[1] != 2 || (head[2] & 0x80)) {
    toFloat(head, out);
    in.pos += 4;
    return readFlat(in, out + 3, width - 1);
  }
  if ((size_t(head[2]) << 8 | head[3]) != width) return false;
  in.pos += 4;
  row.resize(4 * width);
  for (size_t c = 0; c < 4; ++c)
    for (size_t x = c * width, end = (c + 1) * width; x < end;) {
      if (in.left() < 2) return false;
      const unsigned char code = in.bytes[in.pos], value = in.bytes[in.pos + 1];
      in.pos += 2;
      const size_t count = code > 128 ? size_t(code - 128) : size_t(code);
      if (count == 0 || count > end - x) return false;
      if (code > 128) {
        std::fill_n(row.begin() + std::ptrdiff_t(x), count, value);
      } else {
        row[x] = value;
        if (count - 1 > in.left()) return false;
        std::copy_n(in.bytes.begin() + std::ptrdiff_t(in.pos), count - 1, row.begin() + std::ptrdiff_t(x + 1));
        in.pos += count - 1;
      }
      x += count;
    }
  for (size_t x = 0; x < width; ++x) {
    const unsigned char rgbe[4] = {row[x], row[x + width], row[x + 2 * width], row[x + 3 * width]};
    toFloat(rgbe, out + 3 * x);
  }
  return true;
}

// The fewest bytes the reader takes for a row of `width` texels: 4 a texel where it reads the row
// flat (widths below 8 or above 0x7fff, or a row not starting 2 2), else the row's 4-byte head and,
// for each of the 4 channels, 2 bytes for every run of up to 127 texels (a literal of n texels
// takes n + 1 bytes: never fewer).
uint64_t leastRowBytes(uint64_t width) {
  const uint64_t flat = 4 * width;
  if (width < 8 || width > 0x7fff) return flat;
  return std::min(flat, 4 + 4 * 2 * ((width + 126) / 127));
}

// The fewest bytes of pixel data for the size: at most 2^31 − 1 rows (sscanf's int) of at most
// 4 · (2^31 − 1) bytes, a product under 2^64.
uint64_t leastPixelBytes(int height, int width) { return uint64_t(height) * leastRowBytes(uint64_t(width)); }

}  // namespace

std::string radianceStructureProblem(const std::vector<unsigned char>& bytes) {
  if (!isRadiance(bytes)) return {};
  Cursor in{bytes};
  const auto line = readSizeLine(in);
  const auto size = line ? readerSize(*line) : std::nullopt;
  if (!size || size->first < 1 || size->second < 1) return {};  // a header or size the reader fails on itself: the module says what is wrong
  const auto [height, width] = *size;
  const std::string problem = tooFewBytes(uint64_t(width), uint64_t(height), "pixel data", in.left(), leastPixelBytes(height, width));
  return problem.empty() ? problem : "not a valid Radiance image: " + problem;
}

std::shared_ptr<const TextureImage> decodeRadianceDirectly(const std::vector<unsigned char>& bytes, const std::string& label,
                                                           ColorSpaceRequest space, bool asColor, const SourceLocation& where,
                                                           const LoadContext& context) {
  (void)asColor;  // float data are linear under `Auto`: only 8-bit is encoded
  if (!isRadiance(bytes)) return nullptr;
  Cursor in{bytes};
  const auto size = readHeader(in);
  if (!size) return nullptr;
  const auto [height, width] = *size;
  const uint64_t raw = uint64_t(width) * uint64_t(height) * 3 * sizeof(float);
  if (width < 1 || height < 1 || width > kMaxTextureSide || height > kMaxTextureSide || raw > kMaxTextureBytes) return nullptr;
  if (in.left() < leastPixelBytes(height, width)) return nullptr;  // too short for its size: nothing allocated for it
  const bool toLinear = space == ColorSpaceRequest::Srgb;  // encoded float data: decoded once into a float copy
  const uint64_t held = textureBytesWithMips(width, height, 3, TexelFormat::Float);
  const std::string what = textureChargeLabel(label, width, height, 3);
  context.checkTransient(held + (toLinear ? raw : 0), what, where);  // before the pixels are allocated
  // The texels grow row by row into memory reserved (not touched) for all of them: a file whose
  // data fail part way touches only the rows before, where zero-filling the whole image first
  // took 3 GB and 5 s for a 16000² file failing in its first row.
  std::vector<uint8_t> texels;
  texels.reserve(raw);
  const size_t rowBytes = size_t(width) * 3 * sizeof(float);
  std::vector<unsigned char> row;
  for (int y = 0; y < height; ++y) {
    texels.resize(texels.size() + rowBytes);
    if (!readRow(in, reinterpret_cast<float*>(texels.data() + size_t(y) * rowBytes), size_t(width), row)) return nullptr;
  }
  context.charge(held, what, where);
  if (toLinear) return linearFloatCopy(label, width, height, 3, TexelFormat::Float, std::move(texels));
  return std::make_shared<TextureImage>(label, width, height, 3, TexelFormat::Float, ColorSpace::Linear, std::move(texels));
}

}  // namespace glint
