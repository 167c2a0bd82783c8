// Ctrl-C, SIGTERM and SIGHUP (a closed terminal): the process stops at once, removes the temporary
// files it is writing (outputs are written to a temporary name and renamed, so an existing output
// stays intact) and exits 128 + the signal (130, 143, 129). The registry is process-wide by
// nature: a signal handler can only reach global state. It has a few fixed slots of fixed size,
// because the handler may use only async-signal-safe calls (unlink, _exit).
#pragma once
#include <string>

namespace glint {
void installInterruptHandlers();
// While registered, the file is removed if the process is interrupted. Returns the slot to pass to
// unregisterTemporaryFile, or −1 when every slot is taken (the file is then not removed on a signal).
int registerTemporaryFile(const std::string& path);
void unregisterTemporaryFile(int slot);
}  // namespace glint
