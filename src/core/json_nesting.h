// JSON nesting depth, bounded before a document reaches a recursive parser. tinygltf turns a
// glTF's JSON into its own values recursively (a 40 KB file of 20 000 '[' overflows the stack),
// and Glint's own scene reader keeps a path per level (memory that grows with depth²); 512 levels
// is far beyond any real scene or model (glTF's own structure is under 10 deep).
#pragma once
#include <cstddef>
#include <string_view>
#include <utility>

namespace glint {

constexpr int kMaxJsonDepth = 512;

// Offset of the first '[' or '{' outside a string that opens level maxDepth + 1, or npos.
// A fast byte scan: it does not validate the document (the parser does that afterwards).
size_t findExcessiveNesting(std::string_view text, int maxDepth = kMaxJsonDepth);

// 1-based line and column of a byte offset.
std::pair<int, int> lineColumnOf(std::string_view text, size_t offset);

}  // namespace glint
