#include "film/view_transform.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <span>

#include "colorio/view_processor.h"
#include "core/code_module.h"
#include "core/diagnostics.h"
#include "core/lanes.h"
#include "core/step_code.h"

namespace glint {

namespace {
constexpr CodeModule kColorModule{"colour module", "libglint_colorio.so",
#ifdef GLINT_COLORIO_BUILD_PATH
                                  GLINT_COLORIO_BUILD_PATH,
#else
                                  nullptr,
#endif
                                  "it applies OpenColorIO's view transforms"};

// The brightest exposed value a view is given, 2^60: both views are saturated long before it
// (Standard clips at 1; ACES 1.0 SDR-video reaches 255 from about 2^12). Why a bound: past it
// the views broke, and the brightest pixels came out black. An exposed value over FLT_MAX is
// +Inf, whose Standard value the final isfinite test turned into 0, and OpenColorIO's ACES
// returned NaN (then 0) for saturated colours from about 2^68 and for grey near FLT_MAX. Probed:
// 2.4 M random colours whose largest channel is 2^8…2^127 all keep a 255 channel in both views.
constexpr float kBrightest = 0x1p60f;

// OpenImageIO's float → 8-bit rounding (fmath.h scaled_conversion: ×255, ±0.5, clamped,
// truncated; NaN → 0), so an 8-bit output holds the bytes OpenImageIO's writers wrote.
unsigned char scaledToByte(float v) {
  float s = v * 255.0f;
  s += s < 0.0f ? -0.5f : 0.5f;
  return static_cast<unsigned char>(s >= 0.0f ? (s <= 255.0f ? s : 255.0f) : 0.0f);
}

// A view's value as it is shown: OpenColorIO's output clipped to [0, 1], non-finite values as 0.
float displayed(float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; }

// The Standard view's 8-bit codes from a table of its steps (core/step_code). Why: OpenColorIO
// evaluates the sRGB curve with one powf per channel, 25 M of them for a 4K preview, most of its
// cost. The optimised processor is one curve, the same for R, G and B (the inverse
// ExponentWithLinear; the group's matrices cancel), and its code is non-decreasing in the exposed
// value v. The 255 steps are found once by bisection over the bits, through OpenColorIO itself,
// and the table covers every v up to kBrightest. (Two words per bucket, the step's bits and the
// codes below and from it, took two gathers, and a 4K preview's codes took 2.6 × as long:
// docs/PERFORMANCE.md.)

// The codes of n exposed channel values: apply()'s sanitising (non-finite → 0, then x·scale
// between +0 (never −0) and kBrightest), then the table. A lane loop (AVX2 and AVX-512 gathers);
// the same integer and IEEE operations in every clone.
GLINT_LANE_CLONES void codeLanes(const float* __restrict rgb, size_t n, float scale, const StepCode& steps, unsigned char* __restrict out) {
  const uint32_t* __restrict bucket = steps.bucket.data();
  const uint32_t shift = steps.shift;
  for (size_t i = 0; i < n; ++i) {
    const bool finite = finiteLane(rgb[i]);
    const float p = rgb[i] * scale;
    const float v = pick(finite & (0.0f < p), pick(kBrightest < p, kBrightest, p), 0.0f);
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    out[i] = static_cast<unsigned char>(stepCode(bucket, shift, bits));
  }
}

float fromBits(uint32_t b) {
  float v;
  std::memcpy(&v, &b, 4);
  return v;
}

template <typename F>
F* colorModule(const char* name) {
  return codeModuleFunctionAs<F>(kColorModule, name);
}

// A view's OpenColorIO processor (colorio/view_processor.h), released with it, and the module's
// function that applies it (looked up once, not per call).
struct Processor {
  std::shared_ptr<const colorio::Processor> cpu;
  colorio::ApplyFn* apply = nullptr;
  void operator()(float* rgb, size_t pixels) const { apply(cpu.get(), rgb, pixels); }
};

// The processor of a view of Glint's config, built in the colour module. Parsing the config is
// most of a preview's fixed cost (2 of its 3.5 ms), so only what needs OpenColorIO's values builds
// one: the Filmic view, the float outputs, and the bisection that bakes the Standard view's steps.
Processor makeProcessor(DisplayView view) {
  std::string error;
  colorio::Processor* p = colorModule<colorio::MakeProcessorFn>(colorio::kMakeProcessor)(view == DisplayView::Filmic ? "Filmic" : "Standard", &error);
  if (!p) throw RenderError("OpenColorIO: the preview's view transform failed: " + error);
  return {std::shared_ptr<const colorio::Processor>(p, colorModule<colorio::ReleaseFn>(colorio::kRelease)), colorModule<colorio::ApplyFn>(colorio::kApply)};
}

// The Standard view's steps as baked by scripts/bake-view-steps from standardViewStepsFromOpenColorIO.
constexpr std::array<uint32_t, 255> kBakedStandardSteps = {
#include "film/standard_view_steps.inc"
};
}  // namespace

std::span<const uint32_t, 255> bakedStandardViewSteps() { return kBakedStandardSteps; }
const char* openColorIoVersion() { return colorModule<colorio::VersionFn>(colorio::kVersion)(); }
bool colorModuleLoaded() { return codeModuleLoaded(kColorModule); }

// Each code's step by bisection over the bits of grey exposed values, all 255 at once (31 batches
// through OpenColorIO): the least bits whose code (apply()'s value, rounded) is ≥ c.
std::array<uint32_t, 255> standardViewStepsFromOpenColorIO() {
  const Processor cpu = makeProcessor(DisplayView::Standard);
  std::array<uint32_t, 256> lo{}, hi{};
  hi.fill(0x7F800000u);  // +Inf's bits: past every finite value
  std::vector<float> grey(3 * 256);
  for (bool open = true; open;) {
    open = false;
    for (int c = 1; c < 256; ++c) grey[3 * c] = grey[3 * c + 1] = grey[3 * c + 2] = fromBits(lo[c] + (hi[c] - lo[c]) / 2);
    cpu(grey.data(), grey.size() / 3);
    for (int c = 1; c < 256; ++c) {
      if (lo[c] >= hi[c]) continue;
      const uint32_t mid = lo[c] + (hi[c] - lo[c]) / 2;
      if (scaledToByte(displayed(grey[3 * c])) >= c) hi[c] = mid;
      else lo[c] = mid + 1;
      open = open || lo[c] < hi[c];
    }
  }
  std::array<uint32_t, 255> steps{};
  std::copy(lo.begin() + 1, lo.end(), steps.begin());
  return steps;
}

struct ViewTransform::Impl {
  DisplayView view = DisplayView::Standard;
  float scale = 1.0f;
  std::unique_ptr<StepCode> steps;  // the Standard view only, when its steps fit the table
  // Built by the first call that needs OpenColorIO's values, from whichever thread.
  mutable std::once_flag once;
  mutable Processor cpu;
  const Processor& processor() const {
    std::call_once(once, [this] { cpu = makeProcessor(view); });
    return cpu;
  }
};

ViewTransform::ViewTransform(DisplayView view, float exposureStops) : impl_(std::make_unique<Impl>()) {
  impl_->view = view;
  // 2^stops; the parser bounds stops to ±30, so the scale is finite and non-zero.
  impl_->scale = std::exp2(exposureStops);
  if (view != DisplayView::Standard) {
    impl_->processor();  // now, so that a failing config is reported before any output is written
    return;
  }
  impl_->steps = std::make_unique<StepCode>();
  if (!impl_->steps->build(kBakedStandardSteps, std::bit_cast<uint32_t>(kBrightest))) impl_->steps.reset();  // OpenColorIO's own path, exact but slower
}

ViewTransform::~ViewTransform() = default;

void ViewTransform::apply(float* rgb, size_t pixels) const {
  const float scale = impl_->scale;
  // max then min, not std::clamp, which would keep −0.
  for (size_t i = 0; i < 3 * pixels; ++i) rgb[i] = std::isfinite(rgb[i]) ? std::min(std::max(0.0f, rgb[i] * scale), kBrightest) : 0.0f;
  impl_->processor()(rgb, pixels);
  for (size_t i = 0; i < 3 * pixels; ++i) rgb[i] = displayed(rgb[i]);
}

bool ViewTransform::codesFromSteps() const { return impl_->steps != nullptr; }

void ViewTransform::applyToBytes(const float* rgb, size_t pixels, std::vector<float>& scratch, unsigned char* out) const {
  const float scale = impl_->scale;
  if (const StepCode* steps = impl_->steps.get()) return codeLanes(rgb, 3 * pixels, scale, *steps, out);
  scratch.assign(rgb, rgb + 3 * pixels);
  apply(scratch.data(), pixels);
  for (size_t i = 0; i < 3 * pixels; ++i) out[i] = scaledToByte(scratch[i]);
}

}  // namespace glint
