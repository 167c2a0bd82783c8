// The direct PNG and JPEG decoders (texture/direct_decode.h) against the image module's
// OpenImageIO decode of the same bytes: the same size, channels, format, colour space and texel
// bits whenever the direct decoder takes a file, for every PNG and JPEG at hand and for PNGs and
// JPEGs made here in each colour type, bit depth, transparency, gamma chunk and subsampling.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/image_module.h"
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
  return uint32_t(crc32(c, body.data(), uInt(body.size())));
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
