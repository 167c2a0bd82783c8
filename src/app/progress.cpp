#include "app/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace glint {

Progress::Progress(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled), tty_(::isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()), phaseStart_(start_) {}

void Progress::update(const std::string& phase, double fraction) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  const bool newPhase = phase != phase_;
  if (newPhase) {
    phase_ = phase;
    phaseStart_ = now;
    lastDecile_ = -1;
  }
  fraction = std::clamp(fraction, 0.0, 1.0);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double inPhase = std::chrono::duration<double>(now - phaseStart_).count();
  if (tty_) {
    if (!newPhase && drawn_ && now - lastDraw_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
    lastDraw_ = now;
    drawn_ = true;
    const int width = 24, filled = static_cast<int>(fraction * width);
    // The phase's ETA from its own rate; none until it has advanced (fraction 0: no rate yet).
    const std::string eta = fraction > 0.0 && fraction < 1.0 ? fmt::format("ETA {:.1f}s", inPhase * (1.0 - fraction) / fraction) : std::string(9, ' ');
    std::fprintf(stderr, "\r%s: %-14s [%s%s] %3.0f%%  %s  %.1fs \x1b[K", label_.c_str(), phase_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), fraction * 100.0, eta.c_str(), elapsed);
  } else {
    // Plain lines only for renders long enough to want them (after 1 s): each new phase, and each
    // 10 % of a phase that has itself run over a second.
    const int decile = static_cast<int>(fraction * 10.0);
    if (elapsed < 1.0 || (!newPhase && (decile == lastDecile_ || inPhase < 1.0))) return;
    lastDecile_ = decile;
    std::fprintf(stderr, "%s: %s %3d%% (%.2fs)\n", label_.c_str(), phase_.c_str(), decile * 10, elapsed);
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (tty_ && drawn_) std::fprintf(stderr, "\n");
}

}  // namespace glint
