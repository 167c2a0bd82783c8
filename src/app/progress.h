// Progress on stderr, phase by phase: on a terminal a line with the phase's name, a bar, the
// phase's own ETA and the time so far; otherwise a plain line per phase and per 10 % of a long
// phase (renders over a second); nothing with --quiet. The ETA is the current phase's, from its
// own rate: no phase knows how long the ones after it will take. Safe to call from worker threads.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace glint {

class Progress {
 public:
  Progress(std::string label, bool enabled);
  // `phase` under way, `fraction` of it done (0 at its start).
  void update(const std::string& phase, double fraction);
  void finish();

 private:
  std::string label_;
  bool enabled_, tty_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, phaseStart_, lastDraw_;
  std::string phase_;
  int lastDecile_ = -1;
  bool drawn_ = false;
};

}  // namespace glint
