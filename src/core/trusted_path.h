// Whether a file Glint is about to run or load from beside itself could have been put there by
// another user: the image module (core/image_module.h) and the program the `glint` launcher starts
// (app/launcher.cpp). docs/SECURITY.md, "The image module" and "The launcher".
#pragma once
#include <filesystem>
#include <string>

namespace glint {

// Why the file at `path` may have been put there by another user (empty if it cannot have been):
// the file and every folder above it must be owned by this user or root and writable by nobody
// else. A folder writable by others is allowed only if it is sticky (like /tmp: others cannot
// rename or remove what is ours), and group write only for this user's own group. Checked for the
// path as given and as resolved, so neither a planted symlink nor a planted folder passes.
std::string untrustedBecause(const std::filesystem::path& path);

}  // namespace glint
