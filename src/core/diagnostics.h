// Errors and warnings about user input. Every message about a scene names where it comes from:
// file:line:column and the JSON path, so that a user can go straight to the mistake.
#pragma once
#include <new>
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

// `text` safe to print on a terminal and whole in a C string: control characters (NUL, ESC, BEL,
// DEL, …; not newline or tab) become \xNN, so a key or -D value cannot cut a message short or send
// escape sequences to the terminal. Every InputError and RenderError message passes through it.
std::string printable(std::string_view text);

// Bad input: the process exits with code 2 and prints what().
class InputError : public std::runtime_error {
 public:
  InputError(const SourceLocation& where, const std::string& message);
  explicit InputError(const std::string& message) : std::runtime_error(printable(message)) {}
};

// Failure while rendering (I/O, out of memory): exit code 1.
class RenderError : public std::runtime_error {
 public:
  explicit RenderError(const std::string& message) : std::runtime_error(printable(message)) {}
};

// Out of memory despite the estimate (another process took it, or an allocation the budget does
// not see): a RenderError (exit 1) that says in which phase and what was being allocated.
class OutOfMemory : public RenderError {
 public:
  explicit OutOfMemory(const std::string& what) : RenderError("out of memory while " + what) {}
};

// Runs `f`; an allocation failure inside becomes OutOfMemory(what). Nested calls keep the
// innermost description (the most precise one).
template <class F>
auto allocating(const std::string& what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const OutOfMemory&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw OutOfMemory(what);
  } catch (const std::length_error&) {  // a size beyond what a container can hold
    throw OutOfMemory(what);
  }
}

// Optimal-string-alignment edit distance, used for "did you mean"; memory O(|b|).
int editDistance(std::string_view a, std::string_view b);
// Names longer than this get no "did you mean" (and are shortened in the list of choices).
constexpr size_t kMaxSuggestedLength = 256;

// "; did you mean \"x\"?" when a choice is close to `given`, then "; valid: a, b, c".
std::string suggestChoices(std::string_view given, const std::vector<std::string>& choices);

// Warnings collected while loading (repairs, ignored glTF features); printed unless --quiet.
struct Warnings {
  std::vector<std::string> messages;
  void add(std::string m) { messages.push_back(std::move(m)); }
};

}  // namespace glint
