// Strict, typed access to a JSON object of a scene. Each accessor checks the type and range
// and throws InputError with file:line:column and the JSON path. finish() rejects every key
// that no accessor asked for, with "did you mean" (as Mitsuba's unreferenced-property check).
#pragma once
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/math.h"
#include "scene/json_source.h"

namespace glint {

// A value in the document together with its path; cheap to copy.
struct JsonNode {
  const JsonSource* source = nullptr;
  const Json* value = nullptr;
  std::string path;

  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void failKey(const std::string& message) const;  // points at the key
  std::string describe() const;  // "a number", "an object", ...

  double number(double lo = -std::numeric_limits<double>::max(), double hi = std::numeric_limits<double>::max()) const;
  int64_t integer(int64_t lo, int64_t hi) const;
  bool boolean() const;
  const std::string& string() const;
  std::string choice(const std::vector<std::string>& choices) const;
  Vec3 vec3() const;
  DVec3 dvec3() const;
  Rgb rgb() const;  // [r, g, b] or a single number for grey; each ≥ 0
  Vec2 vec2() const;
  std::vector<float> floats() const;  // flat array of finite numbers
  size_t size() const;                // array length (fails if not an array)
  JsonNode operator[](size_t i) const;
  bool isObject() const { return value->is_object(); }
  bool isArray() const { return value->is_array(); }
  bool isString() const { return value->is_string(); }
  bool isNumber() const { return value->is_number(); }
};

class ObjectReader {
 public:
  explicit ObjectReader(const JsonNode& node);  // fails unless node is an object
  ~ObjectReader() = default;

  const JsonNode& node() const { return node_; }
  bool has(const std::string& key);  // marks the key as known
  std::optional<JsonNode> get(const std::string& key);
  JsonNode require(const std::string& key, const std::string& what);

  double number(const std::string& key, double fallback, double lo = -std::numeric_limits<double>::max(),
                double hi = std::numeric_limits<double>::max());
  int64_t integer(const std::string& key, int64_t fallback, int64_t lo, int64_t hi);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  std::string choice(const std::string& key, const std::vector<std::string>& choices, const std::string& fallback);
  Vec3 vec3(const std::string& key, Vec3 fallback);
  DVec3 dvec3(const std::string& key, DVec3 fallback);
  Rgb rgb(const std::string& key, Rgb fallback);

  // Rejects keys nobody asked for; `context` names the kind of object for the message.
  void finish(const std::string& context);

 private:
  JsonNode node_;
  std::set<std::string> known_;
};

}  // namespace glint
