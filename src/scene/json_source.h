// A JSON document together with where each of its values and keys stands in the text, so that
// later checks (wrong type, unknown key, dangling name) can report file:line:column.
#pragma once
#include <nlohmann/json.hpp>

#include <string>
#include <unordered_map>
#include <vector>

#include "core/diagnostics.h"

namespace glint {

using Json = nlohmann::json;

class JsonSource {
 public:
  // Parses `text`; a syntax error, a duplicate key or a non-finite number throws InputError
  // naming `origin`:line:column.
  static JsonSource parse(std::string text, std::string origin);
  static JsonSource load(const std::string& path);  // reads the file, then parse()

  const Json& root() const { return root_; }
  Json& mutableRoot() { return root_; }
  const std::string& origin() const { return origin_; }

  // Location of the value at `path` (the Glint path syntax: objects[2].material), or of the
  // key naming it when `key` is true; falls back to the nearest located ancestor.
  SourceLocation locate(const std::string& path, bool key = false) const;
  // Remember that the value at `path` came from somewhere else (a -D override).
  void setOverrideOrigin(const std::string& path, const std::string& origin);

 private:
  friend struct LocatingSax;
  struct Position { size_t valueOffset = 0, keyOffset = 0; bool hasKey = false; };
  std::pair<int, int> lineColumn(size_t offset) const;

  std::string text_;
  std::string origin_;
  Json root_;
  std::vector<size_t> lineStarts_;
  std::unordered_map<std::string, Position> positions_;
  std::unordered_map<std::string, std::string> overrideOrigins_;
};

// Path helpers shared by the parser and -D overrides: "a.b" + "c" and "a" + index.
std::string childPath(const std::string& parent, const std::string& key);
std::string indexPath(const std::string& parent, size_t index);

}  // namespace glint
