// Ctrl-C and SIGTERM: the process stops at once, removes the temporary file it may be writing
// (outputs are written to a temporary name and renamed, so an existing output stays intact) and
// exits 130 (SIGINT) or 143 (SIGTERM). The registry is process-wide by nature: a signal handler
// can only reach global state. Only one temporary file is ever open at a time.
#pragma once
#include <string>

namespace glint {
void installInterruptHandlers();
// While registered, the file is removed if the process is interrupted.
void registerTemporaryFile(const std::string& path);
void unregisterTemporaryFile();
}  // namespace glint
