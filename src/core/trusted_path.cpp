#include "core/trusted_path.h"

#include <sys/stat.h>
#include <unistd.h>

namespace glint {

std::string untrustedBecause(const std::filesystem::path& path) {
  const uid_t me = geteuid();
  const gid_t myGroup = getegid();
  auto judge = [&](const std::filesystem::path& p, bool isFile) -> std::string {
    struct stat st {};
    if (lstat(p.c_str(), &st) != 0) return p.string() + " cannot be examined";
    if (st.st_uid != me && st.st_uid != 0) return p.string() + " belongs to another user (uid " + std::to_string(st.st_uid) + ")";
    if (S_ISLNK(st.st_mode)) return {};  // a link's own mode means nothing; its folder and target are judged
    const bool sticky = !isFile && (st.st_mode & S_ISVTX);
    if ((st.st_mode & S_IWOTH) && !sticky) return p.string() + " is writable by every user";
    if ((st.st_mode & S_IWGRP) && st.st_gid != myGroup && !sticky) return p.string() + " is writable by group " + std::to_string(st.st_gid);
    return {};
  };
  std::error_code ec;
  const std::filesystem::path resolved = std::filesystem::canonical(path, ec);
  if (ec) return path.string() + " cannot be resolved: " + ec.message();
  for (const std::filesystem::path& p : {std::filesystem::absolute(path, ec), resolved}) {
    if (std::string why = judge(p, true); !why.empty()) return why;
    for (std::filesystem::path dir = p.parent_path();; dir = dir.parent_path()) {
      if (std::string why = judge(dir, false); !why.empty()) return why;
      if (dir == dir.root_path()) break;
    }
  }
  return {};
}

}  // namespace glint
