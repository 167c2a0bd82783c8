#include "core/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace glint {
namespace {
// A fixed buffer: the handler may only use async-signal-safe calls (unlink, _exit).
char temporaryPath[4096];
std::atomic<bool> haveTemporary{false};

extern "C" void onInterrupt(int sig) {
  if (haveTemporary.load()) unlink(temporaryPath);
  _exit(128 + sig);
}
}  // namespace

void installInterruptHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void registerTemporaryFile(const std::string& path) {
  haveTemporary = false;
  size_t n = std::min(path.size(), sizeof temporaryPath - 1);
  std::memcpy(temporaryPath, path.data(), n);
  temporaryPath[n] = '\0';
  haveTemporary = true;
}

void unregisterTemporaryFile() { haveTemporary = false; }
}  // namespace glint
