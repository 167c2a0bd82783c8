// Progress on stderr: a bar with ETA on a terminal, a plain line per 10 % otherwise, nothing
// with --quiet. Safe to call from worker threads.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace glint {

class Progress {
 public:
  Progress(std::string label, bool enabled);
  void update(double fraction);
  void finish();

 private:
  std::string label_;
  bool enabled_, tty_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, lastDraw_;
  int lastDecile_ = -1;
  bool drawn_ = false;
};

}  // namespace glint
