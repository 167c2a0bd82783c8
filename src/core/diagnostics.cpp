#include "core/diagnostics.h"

#include <algorithm>
#include <numeric>

namespace glint {

std::string SourceLocation::format() const {
  std::string s = origin.empty() ? std::string("<input>") : origin;
  if (line > 0) s += ":" + std::to_string(line) + ":" + std::to_string(column);
  s += ":";
  if (!jsonPath.empty()) s += " at " + jsonPath + ":";
  return s;
}

InputError::InputError(const SourceLocation& where, const std::string& message)
    : std::runtime_error(where.format() + " " + message) {}

int editDistance(std::string_view a, std::string_view b) {
  std::vector<int> row(b.size() + 1);
  std::iota(row.begin(), row.end(), 0);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diag = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      int up = row[j];
      int cost = (std::tolower(a[i - 1]) == std::tolower(b[j - 1])) ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string suggestChoices(std::string_view given, const std::vector<std::string>& choices) {
  std::string out;
  if (choices.empty()) return "; nothing is defined here";
  const std::string* best = nullptr;
  int bestDistance = 1 << 30;
  for (const auto& c : choices) {
    int d = editDistance(given, c);
    if (d < bestDistance) { bestDistance = d; best = &c; }
  }
  // Close enough to be a typo: at most a third of the word changed (and at least one edit).
  int limit = std::max<int>(2, static_cast<int>(given.size()) / 3);
  if (best && bestDistance <= limit) out += "; did you mean \"" + *best + "\"?";
  std::vector<std::string> sorted = choices;
  std::sort(sorted.begin(), sorted.end());
  out += " (valid: ";
  for (size_t i = 0; i < sorted.size(); ++i) {
    if (i) out += ", ";
    if (i == 12) { out += "... " + std::to_string(sorted.size() - 12) + " more"; break; }
    out += sorted[i];
  }
  out += ")";
  return out;
}

}  // namespace glint
