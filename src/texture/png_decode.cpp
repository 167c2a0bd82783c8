// PNG textures with libpng, as OpenImageIO 2.4's reader decodes them (texture/direct_decode.h).
#include <emmintrin.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstring>
#include <math.h>  // ::powf, as OpenImageIO calls it
#include <strings.h>

#include "core/checked_math.h"
#include "texture/direct_decode.h"
#include "texture/image_checks.h"
#include "texture/png_rows.h"

namespace glint {

namespace {

struct PngSource {
  const unsigned char* data;
  size_t size, offset;
};

void readFromMemory(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->size - src->offset) png_error(png, "read past the end of the data");
  std::memcpy(out, src->data + src->offset, n);
  src->offset += n;
}

void fail(png_structp png, png_const_charp) { png_longjmp(png, 1); }
void ignoreWarning(png_structp, png_const_charp) {}  // OpenImageIO ignores libpng's warnings too

// Frees libpng's state on every way out of the decoder, the longjmp of an error included.
struct PngReader {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, fail, ignoreWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  ~PngReader() { png_destroy_read_struct(png ? &png : nullptr, info ? &info : nullptr, nullptr); }
};

// What the header and its ancillary chunks say, and whether the decode stays on the paths
// reproduced from OpenImageIO (png_pvt.h read_info).
struct PngPlan {
  bool covered = false, linear = false, plainRows = false;
  int width = 0, height = 0, channels = 0;
  float gamma = 1.0f;  // what alpha is associated under (OpenImageIO's oiio:Gamma, 1 without gAMA)
};

// What the text chunks say, in one walk: whether one is an attribute OpenImageIO turns into
// something that would change what the module decodes (its own oiio:ColorSpace and oiio:Gamma, the
// environment layouts it declares), and whether one is ImageMagick's "Raw profile type exif".
struct PngText {
  bool changesTheDecode = false, exif = false;
};

PngText readText(png_structp png, png_infop info) {
  PngText t;
  png_textp text = nullptr;
  const int texts = png_get_text(png, info, &text, nullptr);
  for (int i = 0; i < texts; ++i) {
    const char* key = text[i].key;
    t.changesTheDecode |= strncasecmp(key, "oiio:", 5) == 0 || strcasecmp(key, "glint:envmap") == 0 || strcasecmp(key, "textureformat") == 0;
    t.exif |= strcasecmp(key, "Raw profile type exif") == 0;
  }
  return t;
}

// Exif (an eXIf chunk, or the Exif text) whose ColorSpace tag makes OpenImageIO say sRGB: only a
// file that is otherwise linear can change, so only then does it matter.
bool hasExif(png_structp png, png_infop info, const PngText& text) {
  png_uint_32 exifBytes = 0;
  png_bytep exif = nullptr;
  return png_get_eXIf_1(png, info, &exifBytes, &exif) != 0 || text.exif;
}

PngPlan planPng(png_structp png, png_infop info) {
  PngPlan p;
  if (png_get_bit_depth(png, info) > 8) return p;  // 16-bit: OpenImageIO's float conversion, not reproduced
  const PngText text = readText(png, info);
  if (text.changesTheDecode) return p;
  // 8 bits, no palette or tRNS to expand, not interlaced: libpng's rows are the file's, unfiltered
  // (texture/png_rows reads them faster).
  const int type = png_get_color_type(png, info);
  p.plainRows = png_get_bit_depth(png, info) == 8 && (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA ||
                                                      type == PNG_COLOR_TYPE_RGB || type == PNG_COLOR_TYPE_RGB_ALPHA) &&
                png_get_valid(png, info, PNG_INFO_tRNS) == 0 && png_get_interlace_type(png, info) == PNG_INTERLACE_NONE;
  png_set_expand(png);  // palette → RGB, 1/2/4-bit grey → 8-bit, tRNS → alpha: OpenImageIO's one transform
  (void)png_set_interlace_handling(png);
  png_read_update_info(png, info);
  p.width = int(png_get_image_width(png, info));
  p.height = int(png_get_image_height(png, info));
  p.channels = png_get_channels(png, info);
  if (p.width < 1 || p.height < 1 || p.width > kMaxTextureSide || p.height > kMaxTextureSide || p.channels < 1 || p.channels > 4 ||
      png_get_rowbytes(png, info) != size_t(p.width) * size_t(p.channels) ||
      uint64_t(p.width) * uint64_t(p.height) * uint64_t(p.channels) > kMaxTextureBytes)
    return p;
  // The colour space: an sRGB chunk says sRGB; else a gAMA chunk its gamma, rounded to hundredths
  // (1.0 is linear); else sRGB.
  int intent = 0;
  double gamma = 0.0;
  if (png_get_sRGB(png, info, &intent) == 0 && png_get_gAMA(png, info, &gamma) != 0 && gamma > 0.0) {
    p.gamma = std::round(100.0f * float(1.0 / gamma)) / 100.0f;  // gamma > 0: the division is finite
    p.linear = p.gamma == 1.0f;
  }
  p.covered = !(p.linear && hasExif(png, info, text));
  return p;
}

// OpenImageIO's png_associateAlpha for 8 bits: at gamma 1 each colour times alpha / 255 in
// integers; otherwise times powf(alpha / 255, gamma) in float, truncated (the library calls
// powf: objdump of libOpenImageIO.so.2.4's PNGInput::read_native_scanline).
// At gamma 1 in SSE2, 16 bytes at a time: each byte widened to 16 bits, times its pixel's alpha
// (the alpha itself times 255), divided by 255 as (v + 1 + (v >> 8)) >> 8, which equals v / 255
// for every product of two bytes (checked over all 65 536) and stays below 2^16. The same
// integers as the scalar loop, which takes the tail. Why: the scalar loop's byte stores were
// about 6 % of a glTF asset's render (docs/PERFORMANCE.md).
template <size_t n>
void associateAlphaInIntegers(std::vector<uint8_t>& texels) {
  static_assert(n == 2 || n == 4);
  uint8_t* t = texels.data();
  const size_t bytes = texels.size() - texels.size() % 16;
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi16(1);
  // Words holding alpha: 3 and 7 (RGBA), or every odd one (grey and alpha).
  const __m128i alphaWords = n == 4 ? _mm_set_epi16(-1, 0, 0, 0, -1, 0, 0, 0) : _mm_set_epi16(-1, 0, -1, 0, -1, 0, -1, 0);
  const __m128i by255 = _mm_and_si128(alphaWords, _mm_set1_epi16(255));
  auto scale = [&](__m128i v) {
    __m128i a = n == 4 ? _mm_shufflehi_epi16(_mm_shufflelo_epi16(v, 0xFF), 0xFF)
                       : _mm_shufflehi_epi16(_mm_shufflelo_epi16(v, _MM_SHUFFLE(3, 3, 1, 1)), _MM_SHUFFLE(3, 3, 1, 1));
    a = _mm_or_si128(_mm_andnot_si128(alphaWords, a), by255);
    const __m128i p = _mm_mullo_epi16(v, a);
    return _mm_srli_epi16(_mm_add_epi16(_mm_add_epi16(p, one), _mm_srli_epi16(p, 8)), 8);
  };
  for (size_t i = 0; i < bytes; i += 16) {
    const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(t + i), _mm_packus_epi16(scale(_mm_unpacklo_epi8(px, zero)), scale(_mm_unpackhi_epi8(px, zero))));
  }
  for (size_t i = bytes; i < texels.size(); i += n)
    for (size_t c = 0; c + 1 < n; ++c) t[i + c] = uint8_t((unsigned(t[i + c]) * t[i + n - 1]) / 255u);
}

void associateAlpha(std::vector<uint8_t>& texels, int channels, float gamma) {
  const size_t a = size_t(channels) - 1, n = size_t(channels);
  if (gamma == 1.0f) return channels == 2 ? associateAlphaInIntegers<2>(texels) : associateAlphaInIntegers<4>(texels);
  const float invMax = float(1.0 / 255.0);
  for (size_t i = 0; i < texels.size(); i += n) {
    // alpha/255 in [0, 1] and gamma > 0 (a rounded 1/gAMA, at least 0.01 unless 0): k in [0, 1].
    const float k = ::powf(float(texels[i + a]) * invMax, gamma);
    for (size_t c = 0; c < a; ++c) texels[i + c] = uint8_t(float(texels[i + c]) * k);
  }
}

// The libpng calls that may fail, each in a frame of its own that libpng's longjmp returns to:
// nothing in these frames has a destructor, or changes after setjmp and is read after it.
bool readHeader(png_structp png, png_infop info, PngSource* src, PngPlan* plan) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, src, readFromMemory);
  png_read_info(png, info);
  *plan = planPng(png, info);
  return true;
}

bool readImage(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  return true;
}

}  // namespace

std::optional<PendingDecode> beginPngDecode(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                           bool asColor, const SourceLocation& where, const LoadContext& context) {
  if (!isPng(bytes)) return std::nullopt;
  // libpng's state lives as long as the decode that finishes it (and so do the bytes: the caller's).
  struct State {
    PngReader r;
    PngSource src;
    PngPlan p;
  };
  auto st = std::make_shared<State>();
  st->src = PngSource{bytes.data(), bytes.size(), 0};
  // A libpng failure gives nothing: the module decodes the file again and says what is wrong.
  if (!st->r.png || !st->r.info || !readHeader(st->r.png, st->r.info, &st->src, &st->p) || !st->p.covered) return std::nullopt;
  const PngPlan& p = st->p;
  const uint64_t held = textureBytesWithMips(p.width, p.height, p.channels, TexelFormat::U8);
  context.charge(held, textureChargeLabel(label, p.width, p.height, p.channels), where);  // before the pixels are allocated
  const ColorSpace colorSpace = eightBitColorSpace(space, asColor, p.linear);
  return PendingDecode{held, [st, label, colorSpace]() -> std::shared_ptr<const TextureImage> {
                         const PngPlan& p = st->p;
                         std::vector<uint8_t> texels(size_t(p.width) * size_t(p.height) * size_t(p.channels));
                         if (!(p.plainRows && readPlainPngRows(st->src.data, st->src.size, p.width, p.height, p.channels, texels.data()))) {
                           // libpng's rows: any other file, or one that is not clean, from the zeros libpng always started from.
                           std::fill(texels.begin(), texels.end(), uint8_t(0));
                           std::vector<png_bytep> rows(size_t(p.height));
                           for (size_t y = 0; y < rows.size(); ++y) rows[y] = texels.data() + y * size_t(p.width) * size_t(p.channels);
                           if (!readImage(st->r.png, rows.data())) return nullptr;
                         }
                         if (p.channels == 2 || p.channels == 4) associateAlpha(texels, p.channels, p.gamma);
                         return std::make_shared<TextureImage>(label, p.width, p.height, p.channels, TexelFormat::U8, colorSpace, std::move(texels));
                       }};
}

}  // namespace glint
