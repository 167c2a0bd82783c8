#include "app/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace glint {

Progress::Progress(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled), tty_(::isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}

void Progress::update(double fraction) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  auto now = std::chrono::steady_clock::now();
  double elapsed = std::chrono::duration<double>(now - start_).count();
  if (tty_) {
    if (drawn_ && now - lastDraw_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
    lastDraw_ = now;
    drawn_ = true;
    int width = 30, filled = static_cast<int>(fraction * width);
    double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    std::fprintf(stderr, "\r%s [%s%s] %3.0f%%  ETA %.1fs ", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), fraction * 100.0, eta);
  } else {
    // Plain lines only for renders long enough to want them (a log per 10 % after 1 s).
    int decile = static_cast<int>(fraction * 10.0);
    if (decile == lastDecile_ || elapsed < 1.0) return;
    lastDecile_ = decile;
    std::fprintf(stderr, "%s: %3d%% (%.2fs)\n", label_.c_str(), decile * 10, elapsed);
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (tty_ && drawn_) std::fprintf(stderr, "\n");
}

}  // namespace glint
