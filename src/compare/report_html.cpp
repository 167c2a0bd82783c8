#include "compare/report_html.h"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "compare/image_files.h"

namespace glint {
namespace {
// The page template, embedded at build time (src/compare/report_page.html).
constexpr const char* kReportPage =
#include "report_page.inc"
    ;

nlohmann::ordered_json errorsJson(const ImageErrors& e) {
  return {{"rmse", e.rmse}, {"psnr_db", e.psnr}, {"relmse", e.relMse}, {"max_abs", e.maxAbs}, {"mean_abs", e.meanAbs},
          {"percent_above", e.percentAbove}, {"flip", e.flip}, {"flip_p99", e.flipP99}, {"ssim", e.ssim}};
}

nlohmann::ordered_json variantJson(const VariantResult& v, const std::string& dir, const std::string& channel) {
  nlohmann::ordered_json phases = nlohmann::ordered_json::object();
  for (const auto& [n, s] : v.phases) phases[n] = s;
  const std::string exr = (std::filesystem::path(dir) / v.exr).string();
  return {{"label", v.label}, {"seconds", v.seconds}, {"timing", timingJson(v.timing)}, {"phases", phases},
          {"errors", errorsJson(v.errors)}, {"pareto", v.pareto}, {"within_noise", v.withinNoise},
          {"node", v.node}, {"calibration_seconds", v.calibrationSeconds}, {"seconds_normalized", v.comparableSeconds()},
          {"worst", {{"x", v.worst.x}, {"y", v.worst.y}, {"size", v.worst.size}, {"flip", v.worst.meanError}}},
          {"hdr", rgbePayload(readRgbImage(exr, nullptr, ImageEncoding::Auto, nullptr, channel))}, {"heatmap", base64File((std::filesystem::path(dir) / v.heatmap).string())}};
}

// JSON inside <script>: "</script" would end the element early and "<!--" changes how the HTML
// parser reads it, so every "<" (only ever inside a JSON string) is written \u003c, which
// JSON.parse reads back as "<".
std::string scriptSafe(const std::string& json) {
  std::string o;
  o.reserve(json.size());
  for (char c : json) {
    if (c == '<') o += "\\u003c";
    else o += c;
  }
  return o;
}

std::string htmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

void replaceOnce(std::string& page, const std::string& key, const std::string& value) {
  const size_t at = page.find(key);
  if (at == std::string::npos) throw std::logic_error("report template has no " + key);
  page.replace(at, key.size(), value);
}
}  // namespace

std::vector<unsigned char> rgbeBytes(const RgbImage& image) {
  std::vector<unsigned char> out(size_t(image.width) * image.height * 4, 0);
  for (size_t i = 0; i * 3 + 2 < image.rgb.size() && i * 4 < out.size(); ++i) {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      const float v = image.rgb[3 * i + k];
      c[k] = std::isfinite(v) && v > 0 ? std::min(v, 1.7e38f) : 0.0f;  // NaN, ±Inf and negatives: 0; beyond 2^127: clamped
    }
    const float m = std::max({c[0], c[1], c[2]});
    int e = 0;
    const float mant = std::frexp(m, &e);  // m = mant·2^e, mant in [0.5, 1)
    if (m <= 0 || e < -127) continue;      // below 2^-127 (and 0): the zero pixel
    e = std::min(e, 127);
    const float scale = mant * 256.0f / m;  // m > 0: finite
    for (int k = 0; k < 3; ++k) out[4 * i + k] = static_cast<unsigned char>(std::min(255.0f, c[k] * scale));
    out[4 * i + 3] = static_cast<unsigned char>(e + 128);
  }
  return out;
}

std::string rgbePayload(const RgbImage& image) {
  const std::vector<unsigned char> raw = rgbeBytes(image);
  uLongf size = compressBound(uLong(raw.size()));
  std::vector<unsigned char> packed(size);
  if (compress2(packed.data(), &size, raw.data(), uLong(raw.size()), 6) != Z_OK) throw std::runtime_error("zlib could not compress an image");
  return base64Bytes(packed.data(), size);
}

std::string reportHtml(const std::string& scenePath, const SweepResult& r, const std::string& dir) {
  const RgbImage reference = readRgbImage((std::filesystem::path(dir) / r.referenceExr).string(), nullptr, ImageEncoding::Auto, nullptr, r.channel);
  nlohmann::ordered_json d;
  d["scene"] = scenePath;
  d["width"] = reference.width;
  d["height"] = reference.height;
  d["repeat"] = r.repeat;
  d["threshold"] = r.threshold;
  d["channel"] = r.channel.empty() ? "RGB" : r.channel;
  d["threads"] = r.threads;
  d["machine"] = {{"cpu", r.machine.cpu}, {"hardware_threads", r.machine.hardwareThreads}};
  d["relmse_epsilon"] = kRelMseEpsilon;
  if (!r.nodes.empty()) {
    d["nodes"] = nlohmann::ordered_json::array();
    for (const TaskNode& n : r.nodes)
      d["nodes"].push_back({{"task", n.task}, {"node", n.node}, {"cpu", n.cpu}, {"threads", n.threads}, {"calibration_seconds", n.calibrationSeconds}});
  }
  d["heatmap_stops"] = nlohmann::ordered_json::array();
  for (const auto& s : kHeatmapStops) d["heatmap_stops"].push_back({s[0], s[1], s[2]});
  d["reference"] = {{"seconds", r.referenceSeconds}, {"timing", timingJson(r.referenceTiming)}, {"hdr", rgbePayload(reference)}};
  if (r.referenceNoiseMeasured) d["reference"]["independent_reference"] = {{"samples", r.referenceAreaSamples}, {"errors", errorsJson(r.referenceNoise)}};
  d["bvh_builds"] = nlohmann::ordered_json::array();
  for (const SharedBuild& b : r.bvhBuilds) d["bvh_builds"].push_back({{"built_by", b.builtBy}, {"seconds", b.seconds}});
  d["variants"] = nlohmann::ordered_json::array();
  for (const auto& v : r.variants) d["variants"].push_back(variantJson(v, dir, r.channel));
  std::string page = kReportPage;
  replaceOnce(page, "@@TITLE@@", htmlEscape(scenePath));
  replaceOnce(page, "@@DATA@@", scriptSafe(d.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace)));
  return page;
}

}  // namespace glint
