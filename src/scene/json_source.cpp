#include "scene/json_source.h"

#include <fstream>
#include <iterator>
#include <sstream>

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

}  // namespace

// Builds the DOM like nlohmann's json_sax_dom_parser and records where every value starts.
struct LocatingSax {
  JsonSource& src;
  const char* begin;
  const char* const* readPos;
  size_t lastEnd = 0;
  struct Frame { Json* value; std::string path; std::string pendingKey; size_t pendingKeyOffset = 0; size_t index = 0; };
  std::vector<Frame> stack;
  bool haveRoot = false;
  std::string error;  // set for semantic errors (duplicate key, non-finite number)
  size_t errorOffset = 0;

  size_t tokenStart() {
    // The current token starts after the previous token's end, past whitespace and separators.
    size_t i = lastEnd;
    const std::string& t = src.text_;
    while (i < t.size() && (t[i] == ' ' || t[i] == '\t' || t[i] == '\n' || t[i] == '\r' || t[i] == ',' || t[i] == ':')) ++i;
    return i;
  }
  void advance() { lastEnd = static_cast<size_t>(*readPos - begin); }

  // Places a new value in the current container; returns it and its path.
  Json* place(Json&& v, std::string& pathOut, size_t offset) {
    if (stack.empty()) {
      src.root_ = std::move(v);
      haveRoot = true;
      pathOut = "";
      src.positions_[""].valueOffset = offset;
      return &src.root_;
    }
    Frame& f = stack.back();
    if (f.value->is_array()) {
      pathOut = indexPath(f.path, f.index++);
      f.value->push_back(std::move(v));
      src.positions_[pathOut].valueOffset = offset;
      return &f.value->back();
    }
    pathOut = childPath(f.path, f.pendingKey);
    Json& slot = (*f.value)[f.pendingKey];
    slot = std::move(v);
    auto& pos = src.positions_[pathOut];
    pos.valueOffset = offset;
    pos.keyOffset = f.pendingKeyOffset;
    pos.hasKey = true;
    return &slot;
  }
  bool scalar(Json&& v) {
    size_t start = tokenStart();
    std::string path;
    place(std::move(v), path, start);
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
  bool start_object(std::size_t) {
    size_t start = tokenStart();
    std::string path;
    Json* v = place(Json::object(), path, start);
    stack.push_back({v, path, {}, 0, 0});
    advance();
    return true;
  }
  bool key(std::string& k) {
    size_t start = tokenStart();
    Frame& f = stack.back();
    if (f.value->contains(k)) {
      error = "duplicate key \"" + k + "\" in " + (f.path.empty() ? std::string("the scene") : f.path);
      errorOffset = start;
      return false;
    }
    f.pendingKey = k;
    f.pendingKeyOffset = start;
    advance();
    return true;
  }
  bool end_object() { stack.pop_back(); advance(); return true; }
  bool start_array(std::size_t) {
    size_t start = tokenStart();
    std::string path;
    Json* v = place(Json::array(), path, start);
    stack.push_back({v, path, {}, 0, 0});
    advance();
    return true;
  }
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

JsonSource JsonSource::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(SourceLocation{path, 0, 0, ""}, "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(SourceLocation{path, 0, 0, ""}, "cannot read file");
  return parse(ss.str(), path);
}

void JsonSource::setOverrideOrigin(const std::string& path, const std::string& origin) {
  overrideOrigins_[path] = origin;
}

SourceLocation JsonSource::locate(const std::string& path, bool key) const {
  // Walk up the path until a located (or overridden) ancestor is found.
  std::string p = path;
  for (;;) {
    if (auto o = overrideOrigins_.find(p); o != overrideOrigins_.end())
      return SourceLocation{o->second, 0, 0, path};
    if (auto it = positions_.find(p); it != positions_.end()) {
      size_t off = (key && it->second.hasKey && p == path) ? it->second.keyOffset : it->second.valueOffset;
      auto [line, col] = lineColumn(off);
      return SourceLocation{origin_, line, col, path};
    }
    if (p.empty()) return SourceLocation{origin_, 0, 0, path};
    size_t cut = p.find_last_of(".[");
    p = (cut == std::string::npos) ? std::string() : p.substr(0, cut);
  }
}

}  // namespace glint
