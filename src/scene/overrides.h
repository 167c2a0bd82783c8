// Command-line overrides `-D key.path=value` (as Mitsuba's -D): applied to the JSON document
// before it is parsed, so an override is typed and validated exactly like the file.
// Paths: dot-separated keys, array indices as `.0` or `[0]`, and an array element may be named
// by its "name" (lights.key.intensity). Missing objects along the path are created. The value
// is read as JSON when it parses as JSON (50, true, [1,2,3], "x"), else as a plain string.
#pragma once
#include <string>
#include <vector>

#include "scene/json_source.h"

namespace glint {

struct Override {
  std::string path;   // as written, e.g. camera.fov
  std::string value;  // raw text after '='
  std::string text;   // the whole "-D ..." for messages
};

// Splits "key.path=value"; throws InputError on a missing '='.
Override parseOverride(const std::string& arg);
// "" for a well-formed key path, else what is wrong with it (a leading, trailing or doubled '.',
// an unclosed or empty '[…]').
std::string pathSyntaxProblem(const std::string& path);
// Splits a path into segments: "a.b[2].c" → {a, b, 2, c}.
std::vector<std::string> splitPath(const std::string& path);
void applyOverrides(JsonSource& doc, const std::vector<Override>& overrides);

}  // namespace glint
