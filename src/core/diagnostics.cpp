#include "core/diagnostics.h"

#include <algorithm>
#include <numeric>

namespace glint {

std::string SourceLocation::format() const {
  std::string s = origin.empty() ? std::string("<input>") : origin;
  if (line > 0) {  // appended piece by piece: GCC 12 warns falsely (-Wrestrict, bug 105329) on ":" + std::to_string(…)
    s += ':';
    s += std::to_string(line);
    s += ':';
    s += std::to_string(column);
  }
  s += ":";
  if (!jsonPath.empty()) s += " at " + jsonPath + ":";
  return s;
}

std::string printable(std::string_view text) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7F) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += ch;
    }
  }
  return out;
}

InputError::InputError(const SourceLocation& where, const std::string& message)
    : std::runtime_error(printable(where.format() + " " + message)) {}

int editDistance(std::string_view a, std::string_view b) {
  // Optimal-string-alignment distance: insertions, deletions, substitutions and adjacent
  // transpositions ("fvo" → "fov" is one edit), case-insensitive. Three rows of the matrix, not
  // the whole of it: memory O(|b|) (two 30 000-character names once took 3.6 GB).
  const size_t n = a.size(), m = b.size();
  std::vector<int> before(m + 1), previous(m + 1), current(m + 1);
  for (size_t j = 0; j <= m; ++j) previous[j] = static_cast<int>(j);
  auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  for (size_t i = 1; i <= n; ++i) {
    current[0] = static_cast<int>(i);
    for (size_t j = 1; j <= m; ++j) {
      int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        current[j] = std::min(current[j], before[j - 2] + 1);
    }
    std::swap(before, previous);
    std::swap(previous, current);
  }
  return previous[m];
}

std::string suggestChoices(std::string_view given, const std::vector<std::string>& choices) {
  std::string out;
  if (choices.empty()) return "; nothing is defined here";
  const std::string* best = nullptr;
  int bestDistance = 1 << 30;
  // A typo is short: names beyond kMaxSuggestedLength get the list but no "did you mean" (the
  // distance costs |given| × |choice| steps), and choices whose length alone rules them out are skipped.
  const int limit = std::max<int>(2, static_cast<int>(given.size()) / 3);
  for (const auto& c : choices) {
    if (given.size() > kMaxSuggestedLength || c.size() > kMaxSuggestedLength) continue;
    int d = editDistance(given, c);
    // A choice that is a prefix of what was written ("spotlight" → "spot"), or the reverse,
    // counts as close.
    bool prefix = c.size() >= 3 && given.size() >= 3 &&
                  (given.substr(0, c.size()) == c || std::string_view(c).substr(0, given.size()) == given);
    if (prefix) d = std::min(d, 1);
    if (d < bestDistance) { bestDistance = d; best = &c; }
  }
  // Close enough to be a typo: at most a third of the word changed (at least 2 edits allowed).
  if (best && bestDistance <= limit) out += "; did you mean \"" + *best + "\"?";
  std::vector<std::string> sorted = choices;
  std::sort(sorted.begin(), sorted.end());
  out += " (valid: ";
  for (size_t i = 0; i < sorted.size(); ++i) {
    if (i) out += ", ";
    if (i == 12) { out += "... " + std::to_string(sorted.size() - 12) + " more"; break; }
    out += sorted[i].size() > kMaxSuggestedLength ? sorted[i].substr(0, kMaxSuggestedLength) + "…" : sorted[i];
  }
  out += ")";
  return out;
}

}  // namespace glint
