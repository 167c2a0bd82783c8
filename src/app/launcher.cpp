// glint: the command a user runs. It starts the program, glint-bin beside it, with glibc's huge
// pages for malloc (app/huge_pages.h), which glibc turns on only for a process that starts with
// the tunable set. The program used to set it and execute itself again, but loading its 25
// libraries costs ~9 ms on the project's VMs (their page faults: ld.so and the kernel), so every
// process paid that twice (`glint --version` 21 ms against 12). This launcher links only libc and
// libstdc++'s static parts: it costs ~1.5 ms (docs/PERFORMANCE.md, stop 44).
//
// The program is run only if no other user could have put it there (core/trusted_path.h); its
// arguments are ours, argv[0] included, so its messages name the command as typed.
#include <errno.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <iostream>

#include "app/huge_pages.h"
#include "core/diagnostics.h"
#include "core/trusted_path.h"

namespace {
constexpr const char* kProgram = "glint-bin";
constexpr int kExitBrokenInstallation = 1;  // as for a refused image module: not a bad input (2)
}  // namespace

int main(int, char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) {
    std::cerr << "glint: cannot find its own path (/proc/self/exe), so not " << kProgram << " beside it: " << ec.message() << "\n";
    return kExitBrokenInstallation;
  }
  const std::filesystem::path program = self.parent_path() / kProgram;
  if (access(program.c_str(), X_OK) != 0) {
    std::cerr << glint::printable("glint: cannot run " + program.string() + ": " + std::strerror(errno) + " (it is installed beside glint)") << "\n";
    return kExitBrokenInstallation;
  }
  if (const std::string why = glint::untrustedBecause(program); !why.empty()) {
    std::cerr << glint::printable("glint: refused " + program.string() + ": " + why + " (another user could have put it there)") << "\n";
    return kExitBrokenInstallation;
  }
  glint::requestHugePages();
  execv(program.c_str(), argv);
  std::cerr << glint::printable("glint: cannot run " + program.string() + ": " + std::strerror(errno)) << "\n";
  return kExitBrokenInstallation;
}
