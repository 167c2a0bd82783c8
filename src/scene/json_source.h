// A JSON document together with where each of its values and keys stands in the text, so that
// later checks (wrong type, unknown key, dangling name) can report file:line:column.
#pragma once
#include <nlohmann/json.hpp>

#include <string>
#include <unordered_map>
#include <vector>

#include "core/diagnostics.h"
#include "core/input_file.h"
#include "core/memory.h"

namespace glint {

using Json = nlohmann::json;

class JsonSource {
 public:
  // Parses `text`; a syntax error, a duplicate key, a non-finite number, a NUL byte or nesting
  // deeper than kMaxJsonDepth (core/json_nesting) throws InputError naming `origin`:line:column.
  static JsonSource parse(std::string text, std::string origin);
  // Reads the file (core/input_file: a regular file, read through one descriptor), then parse().
  // The parsed document is charged to `budget` (kParsedBytesPerTextByte per byte of text) before
  // it is read; `identity`, if given, receives the file's identity.
  static JsonSource load(const std::string& path, MemoryBudget* budget = nullptr, FileIdentity* identity = nullptr);

  // What the parsed document and its locations hold per byte of text, at most (a flat array of
  // one-digit numbers: a 16-byte value, a location and a child entry per 2 bytes).
  static constexpr uint64_t kParsedBytesPerTextByte = 32;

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
  // Where each value stands, as a tree that mirrors the document (memory linear in its size: a
  // string path per value would grow with depth × values). Children of a container are listed
  // in order; an object member also keeps its key.
  struct Located {
    size_t valueOffset = 0, keyOffset = 0;
    bool hasKey = false;
    int32_t children = -1;  // index into children_ for a container, −1 for a scalar
    int32_t key = -1;       // index into keys_ for an object member
    uint32_t parent = 0;    // the root is its own parent
  };
  std::string pathOf(uint32_t node) const;  // the Glint path syntax, as childPath/indexPath build it
  std::pair<int, int> lineColumn(size_t offset) const;
  // The deepest located value along `path`: (node, characters of `path` it accounts for), root first.
  std::vector<std::pair<uint32_t, size_t>> descend(const std::string& path) const;

  std::string text_;
  std::string origin_;
  Json root_;
  std::vector<size_t> lineStarts_;
  std::vector<Located> located_;  // [0] the root, when there is one
  std::vector<std::vector<uint32_t>> children_;
  std::vector<std::string> keys_;
  std::unordered_map<std::string, std::string> overrideOrigins_;
};

// Path helpers shared by the parser and -D overrides: "a.b" + "c" and "a" + index.
std::string childPath(const std::string& parent, const std::string& key);
std::string indexPath(const std::string& parent, size_t index);

}  // namespace glint
