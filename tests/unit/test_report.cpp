// report.html's data: the RGBE payload decodes back to the image within RGBE's precision, and
// each variant's worst region is where its error map is largest.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "compare/image_files.h"
#include "compare/report_html.h"
#include "film/exr_writer.h"
#include "test_helpers.h"
#include "compare/worst_region.h"

namespace glint {
namespace {
using test::outputPath;

std::vector<unsigned char> fromBase64(const std::string& s) {
  std::vector<unsigned char> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    int v = c >= 'A' && c <= 'Z' ? c - 'A' : c >= 'a' && c <= 'z' ? c - 'a' + 26 : c >= '0' && c <= '9' ? c - '0' + 52 : c == '+' ? 62 : c == '/' ? 63 : -1;
    if (v < 0) continue;  // '=' padding
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

// The page's decoding (report_page.html decodeHdr), in C++.
float decodeChannel(unsigned char mantissa, unsigned char exponent) {
  return exponent == 0 || mantissa == 0 ? 0.0f : (mantissa + 0.5f) * std::ldexp(1.0f, int(exponent) - 136);
}

TEST(Report, RgbePayloadRoundTripsWithinOnePercent) {
  RgbImage img{64, 4, {}};
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) img.rgb.push_back(std::ldexp(1.0f + 0.37f * c + 0.01f * x, x - 32 + 8 * y));  // 2^-32 … 2^55
  const std::vector<unsigned char> packed = fromBase64(rgbePayload(img));
  std::vector<unsigned char> raw(size_t(img.width) * img.height * 4);
  uLongf size = uLongf(raw.size());
  ASSERT_EQ(uncompress(raw.data(), &size, packed.data(), uLong(packed.size())), Z_OK);
  ASSERT_EQ(size, raw.size());
  EXPECT_EQ(raw, rgbeBytes(img));
  for (size_t i = 0; i < size_t(img.width) * img.height; ++i) {
    const float m = std::max({img.rgb[3 * i], img.rgb[3 * i + 1], img.rgb[3 * i + 2]});
    for (int c = 0; c < 3; ++c) {
      const float got = decodeChannel(raw[4 * i + c], raw[4 * i + 3]), want = img.rgb[3 * i + c];
      // Relative to the pixel's largest channel, the shared exponent's precision: 2^-8.
      EXPECT_NEAR(got, want, m / 256.0f) << "pixel " << i << " channel " << c;
    }
  }
}

TEST(Report, RgbeMapsNonFiniteNegativeAndTinyToZeroAndClampsHuge) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  RgbImage img{5, 1, {nan, 1, 1, -2, -3, -4, 1e-39f, 0, 0, inf, 0, 0, 3e38f, 1, 0}};
  const std::vector<unsigned char> b = rgbeBytes(img);
  EXPECT_NEAR(decodeChannel(b[1], b[3]), 1.0f, 1.0f / 128);  // NaN channel 0, the others kept
  EXPECT_EQ(decodeChannel(b[0], b[3]), 0.0f);
  for (int k = 4; k < 12; ++k) EXPECT_EQ(b[k], 0) << k;  // negative, and below 2^-127
  EXPECT_EQ(decodeChannel(b[12], b[15]), 0.0f);            // +Inf: not a number to show
  EXPECT_TRUE(std::isfinite(decodeChannel(b[16], b[19])));
  EXPECT_GT(decodeChannel(b[16], b[19]), 1e38f);
}

TEST(Report, WorstRegionFindsTheLargestWindowMean) {
  const int w = 40, h = 30;
  std::vector<float> map(size_t(w) * h, 0.01f);
  for (int y = 17; y < 25; ++y)
    for (int x = 29; x < 37; ++x) map[size_t(y) * w + x] = 0.9f;  // an 8×8 blob
  map[0] = 1.0f;                                                  // one bright pixel elsewhere
  const ErrorRegion r = worstRegion(map, w, h, 8);
  EXPECT_EQ(r.x, 29);
  EXPECT_EQ(r.y, 17);
  EXPECT_EQ(r.size, 8);
  EXPECT_NEAR(r.meanError, 0.9, 1e-6);
  // Ties keep the first window in row-major order; a NaN counts as the largest error.
  std::vector<float> flat(size_t(w) * h, 0.5f);
  EXPECT_EQ(worstRegion(flat, w, h, 8).x, 0);
  EXPECT_EQ(worstRegion(flat, w, h, 8).y, 0);
  flat[size_t(20) * w + 30] = std::numeric_limits<float>::quiet_NaN();
  const ErrorRegion n = worstRegion(flat, w, h, 8);
  EXPECT_TRUE(n.x <= 30 && 30 < n.x + 8 && n.y <= 20 && 20 < n.y + 8) << n.x << "," << n.y;
  EXPECT_EQ(worstRegionSize(320, 240), 48);
  EXPECT_EQ(worstRegionSize(5, 3), 3);  // never larger than the image
  EXPECT_EQ(worstRegion({}, 0, 0, 8).size, 0);
}

}  // namespace
}  // namespace glint

namespace glint {
// A hostile label (a scene path or variant name holding "</script>", "<!--" or invalid UTF-8)
// cannot end the page's data early: the data parses back to the same text, and no "<" survives
// inside it.
TEST(Report, HostileLabelsStayInsideTheData) {
  const std::string dir = test::outputPath("report-hostile");
  std::filesystem::create_directories(dir);
  Film film;
  film.width = 8;
  film.height = 8;
  film.color.resize(64, Rgb(0.5f));
  writeExr(film, PixelType::Float, dir + "/reference.exr", {});
  writeExr(film, PixelType::Float, dir + "/variant-00.exr", {});
  writeHeatmapPng(std::vector<float>(64, 0.0f), 8, 8, dir + "/variant-00-flip.png");
  SweepResult r;
  r.referenceExr = "reference.exr";
  VariantResult v;
  v.label = "</script><script>alert(1)</script><!-- \xff";
  v.exr = "variant-00.exr";
  v.heatmap = "variant-00-flip.png";
  v.timing.samples = {0.001};
  r.variants.push_back(v);
  const std::string page = reportHtml("scene</script>.json", r, dir);
  const std::string open = "<script type=\"application/json\" id=\"glint-data\">";
  const size_t from = page.find(open) + open.size(), to = page.find("</script>", from);
  const std::string data = page.substr(from, to - from);
  EXPECT_EQ(data.find('<'), std::string::npos);
  const auto j = nlohmann::json::parse(data);
  // The invalid byte becomes U+FFFD (JSON must be UTF-8); the rest is the label as given.
  EXPECT_EQ(j["variants"][0]["label"].get<std::string>(), "</script><script>alert(1)</script><!-- \xEF\xBF\xBD");
  EXPECT_EQ(j["scene"], "scene</script>.json");
  EXPECT_NE(page.find("<title>glint compare: scene&lt;/script&gt;.json</title>"), std::string::npos);
}

}  // namespace glint
