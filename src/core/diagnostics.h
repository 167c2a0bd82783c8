// Errors and warnings about user input. Every message about a scene names where it comes from:
// file:line:column and the JSON path, so that a user can go straight to the mistake.
#pragma once
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace glint {

// Where a piece of input came from. `origin` is a file name or a description such as
// "-D camera.fov=50"; line and column are 1-based, 0 when unknown.
struct SourceLocation {
  std::string origin;
  int line = 0;
  int column = 0;
  std::string jsonPath;  // e.g. objects[2].material; empty for the document itself

  std::string format() const;
};

// Bad input: the process exits with code 2 and prints what().
class InputError : public std::runtime_error {
 public:
  InputError(const SourceLocation& where, const std::string& message);
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Failure while rendering (I/O, out of memory): exit code 1.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Damerau-free Levenshtein edit distance, used for "did you mean".
int editDistance(std::string_view a, std::string_view b);

// "; did you mean \"x\"?" when a choice is close to `given`, then "; valid: a, b, c".
std::string suggestChoices(std::string_view given, const std::vector<std::string>& choices);

// Warnings collected while loading (repairs, ignored glTF features); printed unless --quiet.
struct Warnings {
  std::vector<std::string> messages;
  void add(std::string m) { messages.push_back(std::move(m)); }
};

}  // namespace glint
