#include "core/json_nesting.h"

namespace glint {

size_t findExcessiveNesting(std::string_view text, int maxDepth) {
  int depth = 0;
  bool inString = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (inString) {
      if (c == '\\') ++i;  // the escaped character cannot end the string
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') inString = true;
    else if (c == '[' || c == '{') {
      if (++depth > maxDepth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) --depth;
  }
  return std::string_view::npos;
}

std::pair<int, int> lineColumnOf(std::string_view text, size_t offset) {
  int line = 1;
  size_t lineStart = 0;
  for (size_t i = 0; i < offset && i < text.size(); ++i)
    if (text[i] == '\n') { ++line; lineStart = i + 1; }
  return {line, int(offset - lineStart + 1)};
}

}  // namespace glint
