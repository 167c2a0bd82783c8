#include "core/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace glint {
namespace {
// Writers that run at the same time (a compare sweep's files are written one by one, but a render
// may write its EXR while a light-map cache file is stored) each take a slot.
constexpr int kSlots = 8;
char temporaryPaths[kSlots][4096];
// 0 free, 1 being filled, 2 registered: the handler unlinks only complete paths.
std::atomic<int> slotState[kSlots];

extern "C" void onInterrupt(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (slotState[i].load() == 2) unlink(temporaryPaths[i]);
  _exit(128 + sig);
}
}  // namespace

void installInterruptHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&sa.sa_mask, sig);  // one handler at a time
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

int registerTemporaryFile(const std::string& path) {
  if (path.size() >= sizeof temporaryPaths[0]) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (!slotState[i].compare_exchange_strong(expected, 1)) continue;
    std::memcpy(temporaryPaths[i], path.data(), path.size());
    temporaryPaths[i][path.size()] = '\0';
    slotState[i].store(2);
    return i;
  }
  return -1;
}

void unregisterTemporaryFile(int slot) {
  if (slot >= 0 && slot < kSlots) slotState[slot].store(0);
}
}  // namespace glint
