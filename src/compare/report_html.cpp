#include "compare/report_html.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "compare/image_files.h"

namespace glint {
namespace {
std::string escape(const std::string& s) {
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
std::string img(const std::string& dir, const std::string& file, const std::string& alt) {
  return fmt::format("<img class=\"shot\" alt=\"{}\" src=\"data:image/png;base64,{}\">", escape(alt),
                     base64File((std::filesystem::path(dir) / file).string()));
}
}  // namespace

std::string errorTimePlotSvg(const SweepResult& r) {
  const double W = 640, H = 360, left = 70, right = 20, top = 20, bottom = 50;
  double tMax = 0, eMax = 0;
  for (const auto& v : r.variants) { tMax = std::max(tMax, v.seconds); eMax = std::max(eMax, v.errors.flip); }
  tMax = tMax > 0 ? tMax * 1.1 : 1.0;
  eMax = eMax > 0 ? eMax * 1.1 : 1.0;
  auto X = [&](double t) { return left + t / tMax * (W - left - right); };
  auto Y = [&](double e) { return H - bottom - e / eMax * (H - top - bottom); };
  std::string s = fmt::format("<svg id=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">", W, H, W, H);
  s += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#fff\"/>", W, H);
  s += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#333\"/><line x1=\"{0}\" y1=\"{3}\" x2=\"{0}\" y2=\"{1}\" stroke=\"#333\"/>",
                   left, H - bottom, W - right, top);
  for (int i = 0; i <= 4; ++i) {
    double t = tMax * i / 4, e = eMax * i / 4;
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"middle\">{:.1f}</text>", X(t), H - bottom + 16, t * 1e3);
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"end\">{:.3f}</text>", left - 6, Y(e) + 4, e);
  }
  s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"12\" text-anchor=\"middle\">render time (ms, median)</text>", (left + W - right) / 2, H - 10);
  s += fmt::format("<text x=\"14\" y=\"{:.1f}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1f})\">mean FLIP</text>", (top + H - bottom) / 2, (top + H - bottom) / 2);
  // The Pareto front as a staircase through the optimal variants, sorted by time.
  std::vector<const VariantResult*> front;
  for (const auto& v : r.variants)
    if (v.pareto) front.push_back(&v);
  std::sort(front.begin(), front.end(), [](auto* a, auto* b) { return a->seconds < b->seconds; });
  if (front.size() > 1) {
    std::string pts;
    for (size_t i = 0; i < front.size(); ++i) {
      if (i) pts += fmt::format("{:.1f},{:.1f} ", X(front[i]->seconds), Y(front[i - 1]->errors.flip));
      pts += fmt::format("{:.1f},{:.1f} ", X(front[i]->seconds), Y(front[i]->errors.flip));
    }
    s += "<polyline class=\"pareto-front\" fill=\"none\" stroke=\"#d62728\" stroke-dasharray=\"4 3\" points=\"" + pts + "\"/>";
  }
  for (size_t i = 0; i < r.variants.size(); ++i) {
    const auto& v = r.variants[i];
    s += fmt::format("<circle class=\"point{}\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{}\" fill=\"{}\"><title>{}: {:.2f} ms, FLIP {:.4f}</title></circle>",
                     v.pareto ? " pareto" : "", X(v.seconds), Y(v.errors.flip), v.pareto ? 6 : 4, v.pareto ? "#d62728" : "#1f77b4",
                     escape(v.label), v.seconds * 1e3, v.errors.flip);
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\">{}</text>", X(v.seconds) + 7, Y(v.errors.flip) - 5, i);
  }
  s += "</svg>";
  return s;
}

std::string reportHtml(const std::string& scenePath, const SweepResult& r, const std::string& dir) {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>glint compare: " + escape(scenePath) + "</title>\n";
  h += "<style>body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;font-size:13px}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}td.l,th.l{text-align:left}tr.pareto{background:#fde8e8}"
       ".shot{image-rendering:pixelated;max-width:320px;border:1px solid #ccc}figure{display:inline-block;margin:4px}"
       "figcaption{font-size:12px}</style></head><body>\n";
  h += "<h1>glint compare</h1>\n<p>Scene <code>" + escape(scenePath) + fmt::format("</code>. Reference (every technique ray traced): {:.2f} ms. ", r.referenceSeconds * 1e3);
  h += fmt::format("Times are medians of {} renders. HDR metrics (RMSE, relMSE with ε = {}, max) on linear radiance; PSNR, % above {}, "
                   "mean LDR-FLIP and SSIM on tone-mapped images (clamp, sRGB). Red rows and points are Pareto-optimal: "
                   "no other variant is both faster and lower in FLIP.</p>\n",
                   r.repeat, kRelMseEpsilon, r.threshold);
  h += "<h2>Error against time</h2>\n" + errorTimePlotSvg(r) + "\n";
  h += "<h2>Results</h2>\n<table id=\"results\"><tr><th>#</th><th class=\"l\">variant</th><th>time (ms)</th><th>RMSE</th><th>PSNR (dB)</th><th>relMSE</th>"
       "<th>max |Δ|</th><th>% &gt; thr</th><th>FLIP</th><th>SSIM</th></tr>\n";
  for (size_t i = 0; i < r.variants.size(); ++i) {
    const auto& v = r.variants[i];
    const auto& e = v.errors;
    h += fmt::format("<tr{}><td>{}</td><td class=\"l\">{}</td><td>{:.2f}</td><td>{:.4g}</td><td>{:.2f}</td><td>{:.4g}</td><td>{:.4g}</td><td>{:.3f}</td><td>{:.4f}</td><td>{:.4f}</td></tr>\n",
                     v.pareto ? " class=\"pareto\"" : "", i, escape(v.label), v.seconds * 1e3, e.rmse, e.psnr, e.relMse, e.maxAbs, e.percentAbove, e.flip, e.ssim);
  }
  h += "</table>\n<h2>Images</h2>\n<figure>" + img(dir, r.referencePreview, "reference") + "<figcaption>reference</figcaption></figure>\n";
  for (size_t i = 0; i < r.variants.size(); ++i) {
    const auto& v = r.variants[i];
    h += fmt::format("<div class=\"variant\"><h3>{}: {}</h3>", i, escape(v.label));
    h += "<figure>" + img(dir, v.preview, "variant " + std::to_string(i)) + "<figcaption>variant</figcaption></figure>";
    h += "<figure>" + img(dir, v.heatmap, "FLIP heatmap " + std::to_string(i)) + fmt::format("<figcaption>FLIP (mean {:.4f})</figcaption></figure></div>\n", v.errors.flip);
  }
  // Self-check for browser tests: after load, record how many images decoded and whether the
  // plot has a size (read back with chromium --dump-dom).
  h += "<script>window.addEventListener('load',function(){var im=document.images,ok=0;for(var i=0;i<im.length;i++)"
       "if(im[i].complete&&im[i].naturalWidth>0)ok++;var p=document.getElementById('plot').getBoundingClientRect();"
       "document.body.dataset.imagesOk=ok;document.body.dataset.imagesTotal=im.length;"
       "document.body.dataset.plotOk=(p.width>100&&p.height>100&&document.querySelectorAll('#plot circle').length>0)?'1':'0';});</script>\n";
  h += "</body></html>\n";
  return h;
}

}  // namespace glint
