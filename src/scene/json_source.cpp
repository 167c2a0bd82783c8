#include "scene/json_source.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <iterator>

#include "core/checked_math.h"
#include "core/json_nesting.h"

namespace glint {

std::string childPath(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string indexPath(const std::string& parent, size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

namespace {

// A char iterator that publishes how far the lexer has read, so that SAX events can be
// mapped back to offsets in the text. nlohmann's lexer reads one character past a number;
// the locating SAX below tolerates that by skipping separators forward from the last offset.
struct CountingIterator {
  using iterator_category = std::forward_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  const char* p = nullptr;
  const char** published = nullptr;

  reference operator*() const { return *p; }
  CountingIterator& operator++() { ++p; *published = p; return *this; }
  CountingIterator operator++(int) { CountingIterator old = *this; ++*this; return old; }
  bool operator==(const CountingIterator& o) const { return p == o.p; }
  bool operator!=(const CountingIterator& o) const { return p != o.p; }
};

// What a syntax error at text[at] most likely is, for habits JSON does not allow: a comment, a
// comma before a closing bracket, a string in single quotes. Empty when it is none of them.
std::string syntaxHint(const std::string& text, size_t at) {
  if (at >= text.size()) return "";
  if (text.compare(at, 2, "//") == 0 || text.compare(at, 2, "/*") == 0 || (text[at] == '/' && at > 0 && text[at - 1] == '/'))
    return " (JSON has no comments: remove the // … or /* … */)";
  if (text[at] == '\'') return " (JSON strings are in double quotes)";
  if (text[at] == '}' || text[at] == ']') {
    size_t k = at;
    while (k > 0 && std::isspace(static_cast<unsigned char>(text[k - 1]))) --k;
    if (k > 0 && text[k - 1] == ',') return " (a comma before a closing bracket: JSON allows no trailing comma)";
  }
  return "";
}

}  // namespace

// Builds the DOM like nlohmann's json_sax_dom_parser and records where every value starts.
struct LocatingSax {
  JsonSource& src;
  const char* begin;
  const char* const* readPos;
  size_t lastEnd = 0;
  struct Frame { Json* value; uint32_t node; std::string pendingKey; size_t pendingKeyOffset = 0; };
  std::vector<Frame> stack;
  bool haveRoot = false;
  std::string error;  // set for semantic errors (duplicate key, non-finite number, nesting)
  size_t errorOffset = 0;

  size_t tokenStart() {
    // The current token starts after the previous token's end, past whitespace and separators.
    size_t i = lastEnd;
    const std::string& t = src.text_;
    while (i < t.size() && (t[i] == ' ' || t[i] == '\t' || t[i] == '\n' || t[i] == '\r' || t[i] == ',' || t[i] == ':')) ++i;
    return i;
  }
  void advance() { lastEnd = static_cast<size_t>(*readPos - begin); }

  // Records a value's location as the next child of the current container; returns its node.
  uint32_t locate(size_t offset, bool container) {
    const uint32_t id = uint32_t(src.located_.size());
    JsonSource::Located l;
    l.valueOffset = offset;
    if (container) {
      l.children = int32_t(src.children_.size());
      src.children_.emplace_back();
    }
    if (!stack.empty()) {
      l.parent = stack.back().node;
      src.children_[size_t(src.located_[stack.back().node].children)].push_back(id);
      if (stack.back().value->is_object()) {
        l.keyOffset = stack.back().pendingKeyOffset;
        l.hasKey = true;
        l.key = int32_t(src.keys_.size());
        src.keys_.push_back(stack.back().pendingKey);
      }
    }
    src.located_.push_back(l);
    return id;
  }

  // Places a new value in the current container and returns it.
  Json* place(Json&& v) {
    if (stack.empty()) {
      src.root_ = std::move(v);
      haveRoot = true;
      return &src.root_;
    }
    Frame& f = stack.back();
    if (f.value->is_array()) {
      f.value->push_back(std::move(v));
      return &f.value->back();
    }
    Json& slot = (*f.value)[f.pendingKey];
    slot = std::move(v);
    return &slot;
  }
  bool open(Json&& container) {
    const size_t start = tokenStart();
    if (stack.size() >= size_t(kMaxJsonDepth)) {
      error = "the document is nested more than " + std::to_string(kMaxJsonDepth) + " levels deep; Glint refuses deeper nesting";
      errorOffset = start;
      return false;
    }
    const uint32_t node = locate(start, true);
    Json* v = place(std::move(container));
    stack.push_back({v, node, {}, 0});
    advance();
    return true;
  }
  bool scalar(Json&& v) {
    locate(tokenStart(), false);
    place(std::move(v));
    advance();
    return true;
  }

  bool null() { return scalar(Json(nullptr)); }
  bool boolean(bool b) { return scalar(Json(b)); }
  bool number_integer(Json::number_integer_t v) { return scalar(Json(v)); }
  bool number_unsigned(Json::number_unsigned_t v) { return scalar(Json(v)); }
  bool number_float(Json::number_float_t v, const std::string&) {
    if (!std::isfinite(v)) {
      error = "number is out of range (overflows to infinity); Glint accepts only finite numbers";
      errorOffset = tokenStart();
      return false;
    }
    return scalar(Json(v));
  }
  bool string(std::string& s) { return scalar(Json(s)); }
  bool binary(Json::binary_t&) { return false; }
  bool start_object(std::size_t) { return open(Json::object()); }
  bool key(std::string& k) {
    size_t start = tokenStart();
    Frame& f = stack.back();
    if (f.value->contains(k)) {
      const std::string where = src.pathOf(f.node);
      error = "duplicate key \"" + k + "\" in " + (where.empty() ? std::string("the scene") : where);
      errorOffset = start;
      return false;
    }
    f.pendingKey = k;
    f.pendingKeyOffset = start;
    advance();
    return true;
  }
  bool end_object() { stack.pop_back(); advance(); return true; }
  bool start_array(std::size_t) { return open(Json::array()); }
  bool end_array() { stack.pop_back(); advance(); return true; }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) {
    // nlohmann's message reads "[json.exception.parse_error.101] parse error at line 3, column 5:
    // syntax error while parsing object - ..."; keep the part after the position.
    std::string what = ex.what();
    if (what.rfind("[json.exception.", 0) == 0) what = what.substr(what.find(']') + 2);  // drop the id prefix
    if (auto p = what.find("parse error at line"); p != std::string::npos) {
      auto colon = what.find(": ", p);
      if (colon != std::string::npos) what = what.substr(colon + 2);
    }
    error = what;
    // A number that overflows is reported at its start; syntax errors where the lexer stopped.
    errorOffset = ex.id == 406 ? tokenStart() : (position > 0 ? position - 1 : 0);
    if (ex.id == 101) error += syntaxHint(src.text_, errorOffset);
    return false;
  }
};

std::pair<int, int> JsonSource::lineColumn(size_t offset) const {
  auto it = std::upper_bound(lineStarts_.begin(), lineStarts_.end(), offset);
  size_t line = static_cast<size_t>(it - lineStarts_.begin());  // 1-based
  size_t lineStart = lineStarts_[line - 1];
  return {static_cast<int>(line), static_cast<int>(offset - lineStart + 1)};
}

JsonSource JsonSource::parse(std::string text, std::string origin) {
  JsonSource src;
  src.text_ = std::move(text);
  src.origin_ = std::move(origin);
  src.lineStarts_.push_back(0);
  for (size_t i = 0; i < src.text_.size(); ++i)
    if (src.text_[i] == '\n') src.lineStarts_.push_back(i + 1);
  // nlohmann's lexer would stop at a NUL byte and ignore the rest of the file.
  if (const size_t nul = src.text_.find('\0'); nul != std::string::npos) {
    auto [line, col] = src.lineColumn(nul);
    throw InputError(SourceLocation{src.origin_, line, col, ""}, "the file contains a NUL byte; a scene file is JSON text (UTF-8)");
  }

  const char* begin = src.text_.data();
  const char* readPos = begin;
  LocatingSax sax{src, begin, &readPos};
  CountingIterator first{begin, &readPos}, last{begin + src.text_.size(), &readPos};
  bool ok = Json::sax_parse(first, last, &sax);
  if (!ok || !sax.haveRoot) {
    auto [line, col] = src.lineColumn(std::min(sax.errorOffset, src.text_.size()));
    SourceLocation where{src.origin_, line, col, ""};
    throw InputError(where, sax.error.empty() ? "not a JSON document" : sax.error);
  }
  return src;
}

JsonSource JsonSource::load(const std::string& path, MemoryBudget* budget, FileIdentity* identity) {
  const SourceLocation where{path, 0, 0, ""};
  const InputFile file = InputFile::open(path, nullptr, where);
  if (budget) budget->charge(saturatingMul(file.size(), kParsedBytesPerTextByte), fmt::format("the scene file {} ({} bytes) parsed", path, file.size()), where);
  const std::vector<unsigned char> bytes = file.readAll(file.size(), where);  // a file that grows while read is refused
  if (identity) *identity = file.identity();
  return parse(std::string(bytes.begin(), bytes.end()), path);
}

void JsonSource::setOverrideOrigin(const std::string& path, const std::string& origin) {
  overrideOrigins_[path] = origin;
}

std::string JsonSource::pathOf(uint32_t node) const {
  std::vector<uint32_t> chain;
  for (uint32_t n = node; n != 0; n = located_[n].parent) chain.push_back(n);
  std::string path;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    const Located& l = located_[*it];
    if (l.key >= 0) path = childPath(path, keys_[size_t(l.key)]);
    else {
      const auto& siblings = children_[size_t(located_[l.parent].children)];
      path = indexPath(path, size_t(std::find(siblings.begin(), siblings.end(), *it) - siblings.begin()));
    }
  }
  return path;
}

// Follows `path` down the located tree as far as it goes. An object member matches the longest key
// that `path` continues with (so a key holding '.' or '[' still matches); an array element its
// "[index]". Each step records the node and how much of `path` leads to it.
std::vector<std::pair<uint32_t, size_t>> JsonSource::descend(const std::string& path) const {
  std::vector<std::pair<uint32_t, size_t>> steps;
  if (located_.empty()) return steps;
  uint32_t node = 0;
  size_t pos = 0;
  steps.push_back({0, 0});
  while (pos < path.size() && located_[node].children >= 0) {
    const auto& kids = children_[size_t(located_[node].children)];
    size_t next = std::string::npos;
    uint32_t child = 0;
    if (path[pos] == '[') {
      const size_t close = path.find(']', pos);
      if (close == std::string::npos || close == pos + 1 || close - pos > 12) break;
      const std::string digits = path.substr(pos + 1, close - pos - 1);
      if (!std::all_of(digits.begin(), digits.end(), ::isdigit)) break;
      const size_t index = std::stoull(digits);
      if (index >= kids.size() || located_[kids[index]].key >= 0) break;
      child = kids[index];
      next = close + 1;
    } else {
      const size_t start = pos == 0 ? 0 : (path[pos] == '.' ? pos + 1 : std::string::npos);
      if (start == std::string::npos) break;
      for (uint32_t k : kids) {
        if (located_[k].key < 0) break;
        const std::string& key = keys_[size_t(located_[k].key)];
        const size_t end = start + key.size();
        if (path.compare(start, key.size(), key) == 0 && (end == path.size() || path[end] == '.' || path[end] == '[') &&
            (next == std::string::npos || end > next)) {
          next = end;
          child = k;
        }
      }
      if (next == std::string::npos) break;
    }
    node = child;
    pos = next;
    steps.push_back({node, pos});
  }
  return steps;
}

SourceLocation JsonSource::locate(const std::string& path, bool key) const {
  // Walk up the path until a located (or overridden) ancestor is found.
  const auto steps = descend(path);
  std::string p = path;
  for (;;) {
    if (auto o = overrideOrigins_.find(p); o != overrideOrigins_.end())
      return SourceLocation{o->second, 0, 0, path};
    for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
      if (it->second != p.size()) continue;
      const Located& l = located_[it->first];
      size_t off = (key && l.hasKey && p == path) ? l.keyOffset : l.valueOffset;
      auto [line, col] = lineColumn(off);
      return SourceLocation{origin_, line, col, path};
    }
    if (p.empty()) return SourceLocation{origin_, 0, 0, path};
    size_t cut = p.find_last_of(".[");
    p = (cut == std::string::npos) ? std::string() : p.substr(0, cut);
  }
}

}  // namespace glint
