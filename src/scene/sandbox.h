// --sandbox: every file a scene names (and every file a glTF names in turn) must lie inside the
// scene's folder: no absolute paths, no "..", no symbolic link that leads out. Checked on the
// canonical path, so a link inside the folder pointing outside is caught too.
#pragma once
#include <string>

namespace glint {
// Canonical form of `dir` to use as a sandbox root.
std::string sandboxRoot(const std::string& dir);
// True if `path` (absolute or relative to the working directory) resolves inside `root`.
bool insideSandbox(const std::string& root, const std::string& path);
}  // namespace glint
