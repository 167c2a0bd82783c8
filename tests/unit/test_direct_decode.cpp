// The direct PNG and JPEG decoders (texture/direct_decode.h) against the image module's
// OpenImageIO decode of the same bytes: the same size, channels, format, colour space and texel
// bits whenever the direct decoder takes a file, for every PNG and JPEG at hand and for PNGs and
// JPEGs made here in each colour type, bit depth, transparency, gamma chunk and subsampling; the
// same for the OpenEXR and Radiance decoders on every such file at hand and on ones made here.
#include <gtest/gtest.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <tuple>

#include "compare/image_files.h"
#include "core/image_module.h"
#include "core/memory.h"
#include "test_helpers.h"
#include "texture/direct_decode.h"
#include "texture/image_checks.h"
#include "texture/texture_decoder.h"

using namespace glint;
using namespace glint::test;
namespace fs = std::filesystem;

namespace {

struct Tally {
  int direct = 0, toModule = 0;
};

// "" when the two decodes agree in every respect and bit, else the first difference.
std::string difference(const TextureImage& a, const TextureImage& b) {
  if (a.width() != b.width() || a.height() != b.height()) return fmt::format("size {}×{} against {}×{}", a.width(), a.height(), b.width(), b.height());
  if (a.channels() != b.channels()) return fmt::format("{} channels against {}", a.channels(), b.channels());
  if (a.format() != b.format()) return "texel formats differ";
  if (a.colorSpace() != b.colorSpace()) return "colour spaces differ";
  const auto &x = a.level(0).bytes, &y = b.level(0).bytes;
  if (x.size() != y.size()) return "byte counts differ";
  const auto m = std::mismatch(x.begin(), x.end(), y.begin());
  if (m.first != x.end()) return fmt::format("byte {} is {} against {}", m.first - x.begin(), int(*m.first), int(*m.second));
  return "";
}

void check(const std::vector<unsigned char>& bytes, const std::string& what, Tally& tally) {
  // The loader refuses what fails its structure checks before any decoder sees it (a forged
  // 30000² PNG among the fuzz inputs would have both decoders zero-fill 2.7 GB to fail on it).
  if (!pngStructureProblem(bytes).empty() || !jpegStructureProblem(bytes).empty()) return;
  const bool jpeg = bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8;
  const std::vector<unsigned char> data = jpeg ? jpegWithoutMetadata(bytes) : bytes;
  const SourceLocation where{what, 0, 0, ""};
  // As a colour map under `Auto`: the one request whose colour space the file decides (the others
  // are the request's, by the same eightBitColorSpace in both decoders).
  const auto space = ColorSpaceRequest::Auto;
  std::shared_ptr<const TextureImage> mine = jpeg ? decodeJpegDirectly(data, what, space, true, where, {}) : decodePngDirectly(data, what, space, true, where, {});
  ++(mine ? tally.direct : tally.toModule);
  if (!mine) return;
  try {
    auto theirs = callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", data, jpeg ? ".jpg" : ".png", what, space, true, where,
                                                         LoadContext{});
    EXPECT_EQ(difference(*mine, *theirs), "") << what;
  } catch (const InputError& e) {
    ADD_FAILURE() << what << ": decoded directly, refused by the module: " << e.what();
  }
}

uint32_t crc(const std::string& type, const std::vector<unsigned char>& body) {
  uLong c = crc32(0, reinterpret_cast<const Bytef*>(type.data()), 4);
  // Not crc32(c, nullptr, 0) for an empty body (IEND's): zlib answers a null buffer with 0.
  return body.empty() ? uint32_t(c) : uint32_t(crc32(c, body.data(), uInt(body.size())));
}

void chunk(std::vector<unsigned char>& png, const std::string& type, const std::vector<unsigned char>& body) {
  auto be32 = [&](uint32_t v) { for (int s = 24; s >= 0; s -= 8) png.push_back(uint8_t(v >> s)); };
  be32(uint32_t(body.size()));
  png.insert(png.end(), type.begin(), type.end());
  png.insert(png.end(), body.begin(), body.end());
  be32(crc(type, body));
}

std::vector<unsigned char> be32(uint32_t v) { return {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)}; }

// A PNG of colour type `type` and `depth` bits, 23 × 7 pixels of varied values (every palette
// index valid); `gamma` a gAMA value (0: none), `srgb` an sRGB chunk, `trns` a tRNS chunk.
std::vector<unsigned char> makePng(int type, int depth, uint32_t gamma, bool srgb, bool trns) {
  const int w = 23, h = 7, samples = type == 0 || type == 3 ? 1 : type == 2 ? 3 : type == 4 ? 2 : 4;
  std::vector<unsigned char> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<unsigned char> ihdr = be32(w);
  for (unsigned char b : be32(h)) ihdr.push_back(b);
  ihdr.insert(ihdr.end(), {uint8_t(depth), uint8_t(type), 0, 0, 0});
  chunk(png, "IHDR", ihdr);
  if (gamma) chunk(png, "gAMA", be32(gamma));
  if (srgb) chunk(png, "sRGB", {0});
  if (type == 3) {
    std::vector<unsigned char> plte;
    for (int i = 0; i < (1 << depth); ++i) plte.insert(plte.end(), {uint8_t(i * 37), uint8_t(255 - i * 11), uint8_t(i * 101)});
    chunk(png, "PLTE", plte);
  }
  const unsigned grey = depth == 16 ? 0x1234u : (1u << depth) - 1u;  // the transparent grey: the brightest below 16 bits
  if (trns && type == 0) chunk(png, "tRNS", {uint8_t(grey >> 8), uint8_t(grey)});
  if (trns && type == 2) chunk(png, "tRNS", {0, 7, 0, 9, 0, 200});
  if (trns && type == 3) chunk(png, "tRNS", {0, 128, 255, 17});
  const size_t rowBytes = (size_t(w) * samples * depth + 7) / 8;
  std::vector<unsigned char> raw;
  uint32_t s = 12345u + uint32_t(type * 97 + depth);
  for (int y = 0; y < h; ++y) {  // the palette has 2^depth entries: every index is in it
    raw.push_back(0);  // filter: none
    for (size_t i = 0; i < rowBytes; ++i) {
      s = s * 1664525u + 1013904223u;
      raw.push_back(uint8_t(s >> 24));
    }
  }
  std::vector<unsigned char> z(compressBound(uLong(raw.size())));
  uLongf zn = uLongf(z.size());
  compress(z.data(), &zn, raw.data(), uLong(raw.size()));
  z.resize(zn);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", {});
  return png;
}

// A JPEG written by OpenImageIO from varied pixels: `channels` 1 or 3, a chroma subsampling,
// progressive or not.
std::vector<unsigned char> makeJpeg(int channels, const std::string& subsampling, bool progressive, const std::string& path) {
  const int w = 37, h = 29;
  std::vector<unsigned char> px(size_t(w) * h * channels);
  for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t((i * 7919u) ^ (i >> 3));
  OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
  spec.attribute("Compression", "jpeg:87");
  if (!subsampling.empty()) spec.attribute("jpeg:subsampling", subsampling);
  if (progressive) spec.attribute("jpeg:progressive", 1);
  auto out = OIIO::ImageOutput::create(path);
  EXPECT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close()) << OIIO::geterror();
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(Texture, DirectDecodesEqualTheImageModules) {
  Tally files, made;
  for (const fs::path& root : {fs::path(sourcePath("scenes")), fs::path(sourcePath("tests/data")), fs::path(sourcePath("../shared/data")),
                              fs::path("/usr/share/assimp/models")}) {
    if (!fs::exists(root)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (!e.is_regular_file() || (ext != ".png" && ext != ".jpg" && ext != ".jpeg") || e.file_size() > (8u << 20)) continue;
      std::ifstream in(e.path(), std::ios::binary);
      check(std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {}), e.path().string(), files);
    }
  }
  // Every colour type and bit depth PNG allows, with and without tRNS, under each gamma chunk
  // (none, 1.0 = linear, 1/2.2 with sRGB, 1/2.2 alone — alpha associated under gamma 2.2 —, 1/2).
  const std::vector<std::pair<int, std::vector<int>>> depths = {{0, {1, 2, 4, 8, 16}}, {2, {8, 16}}, {3, {1, 2, 4, 8}}, {4, {8, 16}}, {6, {8, 16}}};
  for (const auto& [type, ds] : depths)
    for (int depth : ds)
      for (bool trns : {false, true})
        for (const auto& [gamma, srgb] : std::vector<std::pair<uint32_t, bool>>{{0, false}, {100000, false}, {45455, true}, {45455, false}, {50000, false}})
          check(makePng(type, depth, gamma, srgb, trns), fmt::format("made PNG type {} depth {} tRNS {} gAMA {} sRGB {}", type, depth, trns, gamma, srgb), made);
  const fs::path dir = outputPath("direct-decode");
  fs::create_directories(dir);
  for (int channels : {1, 3})
    for (const std::string& sub : {std::string("4:4:4"), std::string("4:2:2"), std::string("4:2:0")})
      for (bool progressive : {false, true})
        check(makeJpeg(channels, sub, progressive, (dir / "made.jpg").string()),
              fmt::format("made JPEG {} channels {} progressive {}", channels, sub, progressive), made);
  std::cout << "decoded directly: " << files.direct << " files (" << files.toModule << " left to the module), " << made.direct << " made ("
            << made.toModule << " left to the module)\n";
  RecordProperty("direct", fmt::format("files {} ({} to the module), made {} ({} to the module)", files.direct, files.toModule, made.direct, made.toModule));
  EXPECT_GE(files.direct, 5);  // the repository's own textures alone
  EXPECT_GE(made.direct, 40);  // all but the 16-bit PNGs (at most 24 of the 76 made PNGs) and none of the 12 JPEGs left over
}

namespace {

// What the compare reader took directly and left to the module, over a whole test.
Tally& compareTally() {
  static Tally tally;
  return tally;
}

std::vector<unsigned char> fileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

// The compare tools' EXR reader against the module's, for the first three channels and for each
// channel by name: the same size and float bits, or both refusing.
void checkCompareRead(const std::vector<unsigned char>& bytes, const std::string& what, Tally& tally) {
  if (!isExr(bytes)) return;
  const fs::path path = outputPath("direct-decode-hdr/compared.exr");
  fs::create_directories(path.parent_path());
  { std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size())); }
  std::vector<std::string> names{""};
  try {
    Imf::InputFile in(path.c_str());
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) names.emplace_back(it.name());
  } catch (const std::exception&) {
  }
  for (const std::string& channel : names) {
    const auto mine = readExrRgbDirectly(bytes, channel, [](int, int) {});
    ++(mine ? tally.direct : tally.toModule);
    if (!mine) continue;
    try {
      const RgbImage theirs = callImageModule<decltype(readRgbImage)>("glint_imageio_read_rgb_image", path.string(), nullptr, ImageEncoding::Auto,
                                                                      nullptr, channel);
      EXPECT_EQ(mine->width, theirs.width) << what << " " << channel;
      EXPECT_EQ(mine->height, theirs.height) << what << " " << channel;
      EXPECT_TRUE(mine->values.size() == theirs.rgb.size() &&
                  std::memcmp(mine->values.data(), theirs.rgb.data(), theirs.rgb.size() * sizeof(float)) == 0)
          << what << ": channel \"" << channel << "\" read differently";
    } catch (const InputError& e) {
      ADD_FAILURE() << what << ": read directly, refused by the module: " << e.what();
    }
  }
}

// The OpenEXR and Radiance decoders against the module, under both requests whose results differ
// (`Auto` keeps half/float linear, `Srgb` decodes it once into float), the declared layout too.
void checkHdr(const std::vector<unsigned char>& bytes, const std::string& extension, const std::string& what, Tally& tally) {
  const SourceLocation where{what, 0, 0, ""};
  for (ColorSpaceRequest space : {ColorSpaceRequest::Auto, ColorSpaceRequest::Srgb}) {
    const bool exr = isExr(bytes);
    std::shared_ptr<const TextureImage> mine = exr ? decodeExrDirectly(bytes, what, space, true, where, {})
                                                   : decodeRadianceDirectly(bytes, what, space, true, where, {});
    if (space == ColorSpaceRequest::Auto) ++(mine ? tally.direct : tally.toModule);
    if (space == ColorSpaceRequest::Auto) checkCompareRead(bytes, what, compareTally());
    if (!mine) continue;
    try {
      auto theirs = callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, extension, what, space, true, where,
                                                           LoadContext{});
      EXPECT_EQ(difference(*mine, *theirs), "") << what << (space == ColorSpaceRequest::Srgb ? " (as sRGB)" : "");
      EXPECT_EQ(mine->declaredLayout(), theirs->declaredLayout()) << what;
      EXPECT_EQ(radianceStructureProblem(bytes), "") << what << ": read by the module, refused by the loader's check";
    } catch (const InputError& e) {
      ADD_FAILURE() << what << ": decoded directly, refused by the module: " << e.what();
    }
  }
}

// An EXR written by OpenImageIO: `names` its channels (each `formats[i]`, or half), 13 × 6 pixels
// with a data window at (3, -2), NaN, infinities and subnormals among varied values; `tiled`
// in 8 × 4 tiles; `attribute` one more header attribute ("name=value", or "envmap=cube").
std::vector<unsigned char> makeExr(const std::vector<std::string>& names, const std::vector<OIIO::TypeDesc>& formats, const std::string& compression,
                                   bool tiled, const std::string& attribute, const fs::path& path) {
  const int w = 13, h = 6, n = int(names.size());
  OIIO::ImageSpec spec(w, h, n, OIIO::TypeDesc::HALF);
  spec.x = 3;
  spec.y = -2;
  spec.full_x = 0;
  spec.full_y = 0;
  spec.full_width = 20;
  spec.full_height = 8;
  spec.channelnames = names;
  if (!formats.empty()) spec.channelformats = formats;
  spec.alpha_channel = -1;
  spec.attribute("compression", compression);
  if (tiled) { spec.tile_width = 8; spec.tile_height = 4; }
  if (const size_t eq = attribute.find('='); eq != std::string::npos) spec.attribute(attribute.substr(0, eq), attribute.substr(eq + 1));
  std::vector<float> px(size_t(w) * h * n);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                            1e-7f, -0.0f, 65504.0f, 1e6f};
  for (size_t i = 0; i < px.size(); ++i) px[i] = i % 17 == 5 ? specials[(i / 17) % 7] : float((i * 7919u) % 1000u) / 97.0f - 2.0f;
  auto out = OIIO::ImageOutput::create(path.string());
  EXPECT_TRUE(out && out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close()) << OIIO::geterror();
  return fileBytes(path);
}

std::string formatNames(const std::vector<OIIO::TypeDesc>& formats) {
  std::vector<std::string> names;
  for (const auto& f : formats) names.emplace_back(f.c_str());
  return names.empty() ? "half" : fmt::format("{}", fmt::join(names, ","));
}

// An RGB half EXR written with OpenEXR itself, 11 × 5 pixels: `edit` adds attributes to the
// header (of every part), `parts` parts (the second's pixels different), or one tiled part with
// every mip level (`mips`).
std::vector<unsigned char> writeExr(const std::function<void(Imf::Header&)>& edit, int parts, bool mips, const fs::path& path) {
  const int w = 11, h = 5;
  std::vector<half> px(size_t(w) * h * 3 * 2);
  for (size_t i = 0; i < px.size(); ++i) px[i] = half(float(i % 23) * 0.37f);
  const auto frame = [&](int part, int levelW) {
    Imf::FrameBuffer fb;
    const size_t xs = 3 * sizeof(half), ys = xs * size_t(levelW);
    for (int c = 0; c < 3; ++c)
      fb.insert(std::string(1, "RGB"[c]), Imf::Slice(Imf::HALF, reinterpret_cast<char*>(px.data() + size_t(part) * w * h * 3 + size_t(c)), xs, ys));
    return fb;
  };
  Imf::Header header(w, h);
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::HALF));
  edit(header);
  if (mips) {
    header.setTileDescription(Imf::TileDescription(4, 4, Imf::MIPMAP_LEVELS));
    Imf::TiledOutputFile out(path.c_str(), header);
    for (int l = 0; l < out.numLevels(); ++l) {
      out.setFrameBuffer(frame(0, w));  // every level from the same texels: only level 0 is read
      out.writeTiles(0, out.numXTiles(l) - 1, 0, out.numYTiles(l) - 1, l);
    }
  } else {
    std::vector<Imf::Header> headers(size_t(parts), header);
    for (int p = 0; p < parts; ++p) {
      headers[size_t(p)].setName(fmt::format("part{}", p));
      headers[size_t(p)].setType(Imf::SCANLINEIMAGE);
    }
    Imf::MultiPartOutputFile out(path.c_str(), headers.data(), parts);
    for (int p = 0; p < parts; ++p) {
      Imf::OutputPart part(out, p);
      part.setFrameBuffer(frame(p, w));
      part.writePixels(h);
    }
  }
  return fileBytes(path);
}

// A Radiance file by hand: `header` the lines between the program type and the blank line, `size`
// the size line; `width` × `height` texels run-length encoded per channel (`rle`) or flat, their
// bytes covering every exponent and mantissa.
std::vector<unsigned char> makeRadiance(const std::string& header, const std::string& size, int width, int height, bool rle) {
  const std::string head = "#?RADIANCE\n" + header + "\n" + size;
  std::vector<unsigned char> f(head.begin(), head.end());
  uint32_t s = 777u;
  for (int y = 0; y < height; ++y) {
    std::vector<unsigned char> px(size_t(width) * 4);
    for (size_t i = 0; i < px.size(); ++i) {
      s = s * 1664525u + 1013904223u;
      px[i] = i % 4 == 3 ? uint8_t((y * width + i / 4) * 3 % 256) : (i % 9 == 0 ? uint8_t(y) : uint8_t(s >> 24));
    }
    if (!rle) {
      if (px[0] == 2 && px[1] == 2) px[0] = 3;  // a flat row must not look encoded
      f.insert(f.end(), px.begin(), px.end());
      continue;
    }
    f.insert(f.end(), {2, 2, uint8_t(width >> 8), uint8_t(width & 0xFF)});
    for (int c = 0; c < 4; ++c)
      for (int x = 0; x < width;) {  // alternately a run of up to 5 and a literal of up to 7
        const int run = std::min(5, width - x);
        f.insert(f.end(), {uint8_t(128 + run), px[size_t(x) * 4 + size_t(c)]});
        x += run;
        const int lit = std::min(7, width - x);
        if (lit == 0) break;
        f.push_back(uint8_t(lit));
        for (int k = 0; k < lit; ++k) f.push_back(px[size_t(x + k) * 4 + size_t(c)]);
        x += lit;
      }
  }
  return f;
}

// A Radiance file in the fewest bytes the reader takes for its size (radianceStructureProblem's
// bound): each channel of each row runs of up to 127 equal bytes, or flat texels where the width
// must be read flat.
std::vector<unsigned char> leastRadiance(int width, int height) {
  const std::string head = fmt::format("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {} +X {}\n", height, width);
  std::vector<unsigned char> f(head.begin(), head.end());
  for (int y = 0; y < height; ++y) {
    if (width < 8) {
      for (int x = 0; x < width; ++x) f.insert(f.end(), {uint8_t(10 + y), uint8_t(20 + x), 30, 128});
      continue;
    }
    f.insert(f.end(), {2, 2, uint8_t(width >> 8), uint8_t(width & 0xFF)});
    for (int c = 0; c < 4; ++c)
      for (int x = 0; x < width; x += 127) f.insert(f.end(), {uint8_t(128 + std::min(127, width - x)), uint8_t(c == 3 ? 120 + x % 16 : 40 * c + y)});
  }
  return f;
}

}  // namespace

// A 1.8 KB Radiance file declaring 16000² (tests/data/fuzz) was given 3 GB, zero-filled, before its
// first row failed: 5.8 s to refuse it. The loader now refuses any file with fewer bytes than the
// reader takes for its size, and the bound is tight: the module reads a file of exactly that many
// bytes, and refuses it one byte shorter.
TEST(Texture, RadianceFilesTooShortForTheirSizeAreRefusedFirst) {
  const SourceLocation where{"least.hdr", 0, 0, ""};
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{5, 9}, {8, 3}, {127, 4}, {128, 4}, {300, 7}, {2000, 2}}) {
    SCOPED_TRACE(fmt::format("{}×{}", w, h));
    std::vector<unsigned char> bytes = leastRadiance(w, h);
    EXPECT_EQ(radianceStructureProblem(bytes), "");
    const auto mine = decodeRadianceDirectly(bytes, "least", ColorSpaceRequest::Auto, true, where, {});
    ASSERT_TRUE(mine);
    const auto theirs = callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, ".hdr", "least", ColorSpaceRequest::Auto,
                                                               true, where, LoadContext{});
    EXPECT_EQ(difference(*mine, *theirs), "");
    bytes.pop_back();
    EXPECT_NE(radianceStructureProblem(bytes).find(fmt::format("declares {}×{} pixels, but it holds only", w, h)), std::string::npos);
    EXPECT_FALSE(decodeRadianceDirectly(bytes, "least", ColorSpaceRequest::Auto, true, where, {}));
    EXPECT_THROW(callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, ".hdr", "least", ColorSpaceRequest::Auto,
                                                        true, where, LoadContext{}),
                 InputError);
  }
  const std::vector<unsigned char> forged = fileBytes(sourcePath("tests/data/fuzz/image-hdr-forged-16000x16000.hdr"));
  EXPECT_NE(radianceStructureProblem(forged).find("declares 16000×16000 pixels, but it holds only 1782 bytes of pixel data (at least 16192000"), std::string::npos)
      << radianceStructureProblem(forged);
  EXPECT_FALSE(decodeRadianceDirectly(forged, "forged", ColorSpaceRequest::Auto, true, where, {}));
  // The size as the reader's sscanf reads it, spelled in ways only the module decodes (blanks
  // doubled, after the second number, before a number): the module allocated 3 GB for the first.
  const std::string usual = "-Y 16000 +X 16000\n";
  const auto at = std::search(forged.begin(), forged.end(), usual.begin(), usual.end()) - forged.begin();
  for (const std::string unusual : {"-Y 16000  +X 16000\n", "-Y 16000 +X 16000 \n", "-Y  16000 +X\t16000\n", "+X 16000 +Y 16000\n"}) {
    std::vector<unsigned char> spelled(forged.begin(), forged.begin() + at);
    spelled.insert(spelled.end(), unusual.begin(), unusual.end());
    spelled.insert(spelled.end(), forged.begin() + at + std::ptrdiff_t(usual.size()), forged.end());
    EXPECT_NE(radianceStructureProblem(spelled).find("declares 16000×16000 pixels, but it holds only 1782 bytes"), std::string::npos) << unusual;
  }
  // A whole file with such a line passes the check, and the module reads it.
  std::vector<unsigned char> least = leastRadiance(300, 7);
  const std::string line = "-Y 7 +X 300\n", doubled = "-Y 7  +X 300\n";
  const auto where300 = std::search(least.begin(), least.end(), line.begin(), line.end());
  least.insert(least.erase(where300, where300 + std::ptrdiff_t(line.size())), doubled.begin(), doubled.end());
  EXPECT_EQ(radianceStructureProblem(least), "");
  EXPECT_FALSE(decodeRadianceDirectly(least, "doubled", ColorSpaceRequest::Auto, true, where, {}));  // an unusual line: the module's
  EXPECT_NO_THROW(callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", least, ".hdr", "doubled", ColorSpaceRequest::Auto, true,
                                                         where, LoadContext{}));
  least.pop_back();
  EXPECT_NE(radianceStructureProblem(least), "");
  EXPECT_THROW(callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", least, ".hdr", "doubled", ColorSpaceRequest::Auto, true,
                                                      where, LoadContext{}),
               InputError);
}

// A Radiance file long enough for its size whose data fail in the first row (a run of length 0):
// the decoder touches the memory of the rows it reads, not the 3 GB reserved for all 16000² texels
// (750 000 pages zero-filled before the first row failed). Page faults, a count the kernel keeps;
// not under ASan, whose allocator maps shadow memory for the reservation.
TEST(Texture, RadianceDecodeTouchesOnlyTheRowsItReads) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan's allocator touches shadow memory for what is reserved";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "ASan's allocator touches shadow memory for what is reserved";
#endif
#endif
  const int side = 16000;
  const std::string head = fmt::format("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {} +X {}\n", side, side);
  std::vector<unsigned char> bytes(head.begin(), head.end());
  bytes.insert(bytes.end(), {2, 2, uint8_t(side >> 8), uint8_t(side & 0xFF), 0, 0});  // a run of 0 texels: refused
  bytes.resize(bytes.size() + 16192000);  // the least pixel data for 16000², and more
  EXPECT_EQ(radianceStructureProblem(bytes), "");
  const SourceLocation where{"cut.hdr", 0, 0, ""};
  const uint64_t faults = pageFaults();
  EXPECT_FALSE(decodeRadianceDirectly(bytes, "cut", ColorSpaceRequest::Auto, true, where, {}));
  EXPECT_LT(pageFaults() - faults, 200u);
  // The same data with a good first row (16000 texels are 126 runs per channel) and the same bad
  // second: the decoder reads the first row, then fails.
  std::vector<unsigned char> row{2, 2, uint8_t(side >> 8), uint8_t(side & 0xFF)};
  for (int c = 0; c < 4; ++c)
    for (int x = 0; x < side; x += 127) row.insert(row.end(), {uint8_t(128 + std::min(127, side - x)), uint8_t(c == 3 ? 128 : 50)});
  row.insert(row.end(), {2, 2, uint8_t(side >> 8), uint8_t(side & 0xFF), 0, 0});  // the second row's run of 0
  std::copy(row.begin(), row.end(), bytes.begin() + std::ptrdiff_t(head.size()));
  EXPECT_EQ(radianceStructureProblem(bytes), "");
  const uint64_t before = pageFaults();
  EXPECT_FALSE(decodeRadianceDirectly(bytes, "cut", ColorSpaceRequest::Auto, true, where, {}));
  EXPECT_GT(pageFaults() - before, 40u);  // its first row, 16000 texels of 12 bytes: 47 pages of 4 KB
  EXPECT_LT(pageFaults() - before, 400u);
}

namespace {
// A file written by OpenImageIO's own writer: w × h varied 8-bit pixels of `channels`, with
// `attribute` ("name=value") set, read back as bytes.
std::vector<unsigned char> writtenByOiio(const fs::path& path, int w, int h, int channels, const std::string& attribute) {
  std::vector<unsigned char> px(size_t(w) * h * channels);
  for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t((i * 7919u) ^ (i >> 2));
  for (size_t i = 0; i < px.size() / 2; ++i) px[i] = 77;  // runs, for the run-length writers
  OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
  if (const size_t eq = attribute.find('='); eq != std::string::npos) spec.attribute(attribute.substr(0, eq), attribute.substr(eq + 1));
  auto out = OIIO::ImageOutput::create(path.string());
  EXPECT_TRUE(out && out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close()) << OIIO::geterror();
  return fileBytes(path);
}

bool moduleDecodes(const std::vector<unsigned char>& bytes, const std::string& extension) {
  try {
    callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, extension, "made", ColorSpaceRequest::Auto, true,
                                           SourceLocation{"made", 0, 0, ""}, LoadContext{});
    return true;
  } catch (const InputError&) {
    return false;
  }
}
}  // namespace

// A 154-byte BMP declaring 16000² took 0.9 GB and 1.7 s to be refused (OpenImageIO's readers
// allocate the image first); likewise TGA and binary PNM. The loader refuses such files when
// their data are fewer bytes than the size needs. Where the bound is exact (PNM, TGA), a file of
// exactly that many bytes is read by the module and one byte shorter refused by both; and no file
// OpenImageIO's writers made, cut anywhere, is refused by the check that the module would read.
TEST(Texture, UncompressedImagesTooShortForTheirSizeAreRefusedFirst) {
  auto bytesOf = [](const std::string& head, size_t raster) {
    std::vector<unsigned char> b(head.begin(), head.end());
    for (size_t i = 0; i < raster; ++i) b.push_back(uint8_t(i * 37 + 5));
    return b;
  };
  const std::vector<unsigned char> tgaHead = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 5, 0, 3, 0, 24, 0};
  std::vector<unsigned char> tgaRle = tgaHead;
  tgaRle[2] = 10;
  tgaRle.insert(tgaRle.end(), {0x80 | 14, 9, 99, 200});  // one run of 15 texels: the whole image
  const std::vector<std::tuple<std::string, std::vector<unsigned char>, std::string>> exact = {
      {"P6 8-bit", bytesOf("P6\n5 3\n255\n", 45), ".ppm"},
      {"P5 16-bit with a comment", bytesOf("P5\n# made here\n4 2\n1000\n", 16), ".pgm"},
      {"P4", bytesOf("P4 10 3\n", 6), ".pbm"},
      {"TGA true colour", [&] { auto b = tgaHead; for (int i = 0; i < 45; ++i) b.push_back(uint8_t(i * 5)); return b; }(), ".tga"},
      {"TGA run-length", tgaRle, ".tga"}};
  for (const auto& [what, least, ext] : exact) {
    SCOPED_TRACE(what);
    EXPECT_EQ(uncompressedImageProblem(least, ext), "");
    EXPECT_TRUE(moduleDecodes(least, ext));
    const std::vector<unsigned char> cut(least.begin(), least.end() - 1);
    EXPECT_NE(uncompressedImageProblem(cut, ext).find("pixels, but it holds only"), std::string::npos) << uncompressedImageProblem(cut, ext);
    EXPECT_FALSE(moduleDecodes(cut, ext));
  }
  const fs::path dir = outputPath("uncompressed-checks");
  fs::create_directories(dir);
  for (const auto& [name, channels, attribute] : std::vector<std::tuple<std::string, int, std::string>>{
           {"a.bmp", 3, ""}, {"b.bmp", 4, ""}, {"c.bmp", 1, ""}, {"d.tga", 3, ""}, {"e.tga", 4, "compression=rle"}, {"f.tga", 1, ""},
           {"g.ppm", 3, "pnm:binary=1"}, {"h.pgm", 1, "pnm:binary=1"}}) {
    SCOPED_TRACE(name);
    const std::vector<unsigned char> whole = writtenByOiio(dir / name, 37, 13, channels, attribute);
    const std::string ext = fs::path(name).extension().string();
    EXPECT_EQ(uncompressedImageProblem(whole, ext), "");
    ASSERT_TRUE(moduleDecodes(whole, ext));
    size_t refused = 0;
    for (size_t keep = whole.size() - 1; keep > 20; keep -= 1 + keep / 5) {
      const std::vector<unsigned char> cut(whole.begin(), whole.begin() + std::ptrdiff_t(keep));
      if (uncompressedImageProblem(cut, ext).empty()) continue;
      ++refused;
      EXPECT_FALSE(moduleDecodes(cut, ext)) << "cut to " << keep << " of " << whole.size() << " bytes: refused by the check, read by the module";
    }
    EXPECT_GT(refused, 0u);
  }
  // The forgeries: refused in a few bytes' reading.
  const std::vector<unsigned char> bmp = [] {
    std::vector<unsigned char> b = {'B', 'M', 154, 0, 0, 0, 0, 0, 0, 0, 54, 0, 0, 0, 40, 0, 0, 0, 0x80, 0x3E, 0, 0, 0x80, 0x3E, 0, 0, 1, 0, 24, 0};
    b.resize(154);
    return b;
  }();
  EXPECT_NE(uncompressedImageProblem(bmp, ".bmp").find("not a valid BMP image: its header declares 16000×16000 pixels"), std::string::npos);
  EXPECT_NE(uncompressedImageProblem(bytesOf("P6\n16000 16000\n255\n", 100), ".ppm").find("not a valid PNM image"), std::string::npos);
}

TEST(Texture, DirectHdrDecodesEqualTheImageModule) {
  Tally files, made;
  for (const fs::path& root : {fs::path(sourcePath("scenes")), fs::path(sourcePath("tests/data")), fs::path(sourcePath("reference_renders")),
                              fs::path(sourcePath("../shared/data"))}) {
    if (!fs::exists(root)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (!e.is_regular_file() || (ext != ".exr" && ext != ".hdr") || e.file_size() > (8u << 20)) continue;
      checkHdr(fileBytes(e.path()), ext, e.path().string(), files);
    }
  }
  const fs::path dir = outputPath("direct-decode-hdr");
  fs::create_directories(dir);
  const auto H = OIIO::TypeDesc::HALF, F = OIIO::TypeDesc::FLOAT;
  using Names = std::vector<std::string>;
  // Channel sets in OpenImageIO's order and out of it, more than four, X/Y/Z, unnamed and mixed.
  const std::vector<std::pair<Names, std::vector<OIIO::TypeDesc>>> sets = {
      {{"R", "G", "B"}, {}}, {{"R", "G", "B", "A"}, {}}, {{"Y"}, {}}, {{"Y", "A"}, {}}, {{"A", "B", "G", "R", "Z"}, {}},
      {{"Z", "X", "Y"}, {}}, {{"R", "G"}, {}}, {{"foo", "bar", "Alpha", "red"}, {}}, {{"r", "R", "g"}, {}},
      {{"R", "G", "B"}, {F, F, F}}, {{"R", "G", "B", "A"}, {H, F, H, H}}, {{"R", "G", "B", "A", "Z"}, {H, H, H, H, F}},
      {{"diffuse.R", "diffuse.G", "diffuse.B"}, {}}, {{"R", "G", "B"}, {H, OIIO::TypeDesc::UINT, H}}};
  for (const auto& [names, formats] : sets)
    for (const std::string& compression : {std::string("none"), std::string("zip"), std::string("piz")})
      checkHdr(makeExr(names, formats, compression, false, "", dir / "made.exr"), ".exr",
               fmt::format("made EXR {} ({}) {}", fmt::join(names, ","), formatNames(formats), compression), made);
  for (const char* compression : {"rle", "zips", "pxr24", "b44", "b44a", "dwaa", "dwab"})
    for (bool tiled : {false, true})
      checkHdr(makeExr({"R", "G", "B", "A"}, {F, H, F, H}, compression, tiled, "", dir / "made.exr"), ".exr",
               fmt::format("made EXR RGBA {} tiled {}", compression, tiled), made);
  checkHdr(makeExr({"R", "G", "B"}, {}, "zip", true, "oiio:ColorSpace=sRGB", dir / "made.exr"), ".exr", "made EXR saying sRGB", made);
  // The layout attributes as OpenEXR writes them (OpenImageIO's writer turns "textureformat" into
  // level modes): the envmap attribute (a value out of its range too), a "textureformat" string
  // over it, "glint:envmap" as each layout, as nonsense and as a number; several parts; mip levels.
  const std::vector<std::pair<std::string, std::function<void(Imf::Header&)>>> headers = {
      {"envmap latlong", [](Imf::Header& h) { h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_LATLONG)); }},
      {"envmap cube", [](Imf::Header& h) { h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_CUBE)); }},
      {"envmap 7", [](Imf::Header& h) { h.insert("envmap", Imf::EnvmapAttribute(Imf::Envmap(7))); }},
      {"textureformat over envmap", [](Imf::Header& h) {
         h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_LATLONG));
         h.insert("textureformat", Imf::StringAttribute("CubeFace Environment"));
       }},
      {"empty textureformat", [](Imf::Header& h) {
         h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_CUBE));
         h.insert("textureformat", Imf::StringAttribute(""));
       }},
      {"glint:envmap sphere", [](Imf::Header& h) { h.insert("glint:envmap", Imf::StringAttribute("sphere")); }},
      {"glint:envmap healpix over envmap", [](Imf::Header& h) {
         h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_CUBE));
         h.insert("glint:envmap", Imf::StringAttribute("healpix"));
       }},
      {"glint:envmap bogus", [](Imf::Header& h) {
         h.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_CUBE));
         h.insert("glint:envmap", Imf::StringAttribute("bogus"));
       }},
      {"glint:envmap a number", [](Imf::Header& h) { h.insert("glint:envmap", Imf::IntAttribute(3)); }},
  };
  for (const auto& [name, edit] : headers)
    for (int parts : {1, 2}) checkHdr(writeExr(edit, parts, false, dir / "made.exr"), ".exr", fmt::format("made EXR: {} in {} part(s)", name, parts), made);
  checkHdr(writeExr([](Imf::Header&) {}, 1, true, dir / "made.exr"), ".exr", "made EXR with mip levels", made);
  // Radiance: run-length encoded and flat rows, widths that must be flat (< 8), every axis order,
  // header lines the reader skips, a 128-byte line (read as two) before the blank one.
  const std::string format = "FORMAT=32-bit_rle_rgbe\n";
  for (const auto& [size, w, h] : std::vector<std::tuple<std::string, int, int>>{
           {"-Y 6 +X 37\n", 37, 6}, {"+Y 6 -X 37\n", 37, 6}, {"+X 6 -Y 37\n", 37, 6}, {"-X 6 +Y 37\n", 37, 6}, {"-Y 9 +X 5\n", 5, 9}, {"-Y 64 +X 64\n", 64, 64}})
    for (bool rle : {true, false})
      checkHdr(makeRadiance(format + "GAMMA=2.2\nEXPOSURE=0.5\n# made here\n", size, w, h, rle), ".hdr", fmt::format("made HDR {} rle {}", size, rle), made);
  checkHdr(makeRadiance(std::string(127, 'x') + "\n" + format, "-Y 3 +X 40\n", 40, 3, true), ".hdr", "made HDR after a 128-byte line", made);
  checkHdr(makeRadiance(format + std::string(128, 'x') + "\n", "-Y 3 +X 40\n", 40, 3, true), ".hdr", "made HDR whose long line ends the header", made);
  std::cout << "decoded directly: " << files.direct << " files (" << files.toModule << " left to the module), " << made.direct << " made ("
            << made.toModule << " left to the module)\n";
  RecordProperty("direct", fmt::format("files {} ({} to the module), made {} ({} to the module)", files.direct, files.toModule, made.direct, made.toModule));
  EXPECT_GE(files.direct, 10);  // the repository's references and environments alone
  std::cout << "compare reads taken directly: " << compareTally().direct << " (" << compareTally().toModule << " left to the module)\n";
  EXPECT_GE(compareTally().direct, 200);  // every channel of every file, most of them directly
  EXPECT_GE(made.direct, 85);  // all but the UINT set (3 of 90), a 5-wide RLE file (read flat) and the header that ends early
}

// A large EXR is read in bands of rows on Glint's threads (texture/exr_decode.cpp): the texels are
// the module's and the same under one thread and two, scanline and tiled, each compression's chunk
// height; a file cut short in its last band goes to the module (which refuses it) rather than
// coming back with rows missing.
TEST(Texture, LargeExrReadsInBandsEqualTheModule) {
  const fs::path dir = outputPath("direct-decode-large");
  fs::create_directories(dir);
  const int w = 1500, h = 801;  // 1.2 M pixels in 4 bands, the last one row
  std::vector<float> px(size_t(w) * h * 4);
  for (size_t i = 0; i < px.size(); ++i) px[i] = float((i * 2654435761u) % 4096u) / 256.0f;
  for (const auto& [compression, tiled] : std::vector<std::pair<std::string, bool>>{{"zip", false}, {"piz", false}, {"dwab", false}, {"zip", true}}) {
    SCOPED_TRACE(compression + (tiled ? " tiled" : ""));
    const fs::path path = dir / "large.exr";
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::HALF);
    spec.attribute("compression", compression);
    if (tiled) { spec.tile_width = 64; spec.tile_height = 100; }  // 100: bands cut through tiles
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out && out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
    const std::vector<unsigned char> bytes = fileBytes(path);
    const SourceLocation where{path.string(), 0, 0, ""};
    std::shared_ptr<const TextureImage> one, two;
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
      one = decodeExrDirectly(bytes, "large", ColorSpaceRequest::Auto, true, where, {});
    }
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
      two = decodeExrDirectly(bytes, "large", ColorSpaceRequest::Auto, true, where, {});
    }
    ASSERT_TRUE(one && two);
    EXPECT_EQ(difference(*one, *two), "");
    auto theirs = callImageModule<TextureDecodeMemoryFn>("glint_imageio_texture_decode_memory", bytes, ".exr", "large", ColorSpaceRequest::Auto, true,
                                                         where, LoadContext{});
    EXPECT_EQ(difference(*two, *theirs), "");
    const std::vector<unsigned char> cut(bytes.begin(), bytes.end() - std::ptrdiff_t(bytes.size() / 50));
    EXPECT_EQ(decodeExrDirectly(cut, "cut", ColorSpaceRequest::Auto, true, where, {}), nullptr);
  }
}

// A glTF's images decoded at once (decodeTextureImages) give what decoding each alone gives: the
// same texels, the same errors, the same budget left — under one thread and two, with room for all
// of them and with a budget that runs out halfway (the same images refused with the same words).
// The list mixes what the direct decoders take, what they leave to the module (a 16-bit PNG), what
// the checks refuse (a PNG cut short) and what libpng fails on inside its data (an IDAT of noise
// behind a right CRC: the direct decode fails, the module then says why).
TEST(Texture, ImagesDecodedAtOnceEqualOneAtATime) {
  const fs::path dir = outputPath("direct-decode-batch");
  fs::create_directories(dir);
  std::vector<std::vector<unsigned char>> files = {makePng(6, 8, 0, false, false), makeJpeg(3, "4:2:0", false, (dir / "batch.jpg").string()),
                                                   makePng(2, 16, 0, false, false), makePng(3, 4, 45455, false, true), makePng(4, 8, 45455, false, false)};
  std::vector<unsigned char> cut = files[0];
  cut.resize(cut.size() - 20);
  files.push_back(cut);
  std::vector<unsigned char> noise{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<unsigned char> ihdr = be32(23);
  for (unsigned char b : be32(7)) ihdr.push_back(b);
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});
  chunk(noise, "IHDR", ihdr);
  chunk(noise, "IDAT", std::vector<unsigned char>(200, 0x5A));
  chunk(noise, "IEND", {});
  files.push_back(noise);
  files.push_back(makePng(0, 8, 100000, false, false));
  std::vector<TextureDecodeRequest> requests;
  for (size_t i = 0; i < files.size(); ++i)
    requests.push_back({&files[i], isJpeg(files[i]) ? ".jpg" : ".png", fmt::format("image {}", i), i % 2 == 0});
  const SourceLocation where{"<batch>", 0, 0, ""};
  for (uint64_t limit : {uint64_t(1) << 30, uint64_t(4000)}) {  // 4000 bytes: room for the first few only
    MemoryBudget alone(limit);
    std::vector<TextureDecodeResult> expected;
    for (const TextureDecodeRequest& r : requests) {
      TextureDecodeResult e;
      try {
        e.image = decodeTextureImage(*r.bytes, r.extension, r.label, ColorSpaceRequest::Auto, r.asColor, where, LoadContext{nullptr, &alone, nullptr});
      } catch (const InputError& err) {
        e.error = err.what();
      }
      expected.push_back(e);
    }
    for (int threads : {1, 2}) {
      SCOPED_TRACE(fmt::format("budget {} bytes, {} threads", limit, threads));
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));
      MemoryBudget together(limit);
      const auto got = decodeTextureImages(requests, ColorSpaceRequest::Auto, where, LoadContext{nullptr, &together, nullptr});
      ASSERT_EQ(got.size(), expected.size());
      int images = 0, errors = 0;
      for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].error, expected[i].error) << requests[i].label;
        ASSERT_EQ(bool(got[i].image), bool(expected[i].image)) << requests[i].label;
        if (got[i].image) {
          EXPECT_EQ(difference(*got[i].image, *expected[i].image), "") << requests[i].label;
        }
        ++(got[i].image ? images : errors);
      }
      EXPECT_EQ(together.used(), alone.used());
      EXPECT_GE(images, limit > 4000 ? 6 : 1);
      EXPECT_GE(errors, 2);
    }
  }
}
