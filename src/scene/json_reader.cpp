#include "scene/json_reader.h"

#include <fmt/format.h>

namespace glint {

void JsonNode::fail(const std::string& message) const { throw InputError(source->locate(path), message); }
void JsonNode::failKey(const std::string& message) const { throw InputError(source->locate(path, true), message); }

std::string JsonNode::describe() const {
  switch (value->type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::object: return "an object";
    case Json::value_t::array: return "an array of " + std::to_string(value->size()) + (value->size() == 1 ? " element" : " elements");
    case Json::value_t::string: return "the string \"" + value->get<std::string>() + "\"";
    case Json::value_t::boolean: return value->get<bool>() ? "true" : "false";
    default: return "the number " + value->dump();
  }
}

static std::string numText(double v) { return fmt::format("{:g}", v); }

double JsonNode::number(double lo, double hi) const {
  if (!value->is_number()) fail("expected a number, found " + describe());
  double v = value->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  if (v < lo || v > hi) {
    std::string range = "expected a number";
    if (lo > -std::numeric_limits<double>::max()) range += " ≥ " + numText(lo);
    if (hi < std::numeric_limits<double>::max()) range += (lo > -std::numeric_limits<double>::max() ? " and ≤ " : " ≤ ") + numText(hi);
    fail(range + ", found " + numText(v));
  }
  return v;
}

int64_t JsonNode::integer(int64_t lo, int64_t hi) const {
  if (!value->is_number()) fail("expected an integer, found " + describe());
  double d = value->get<double>();
  if (value->is_number_float() && (d != std::floor(d) || !std::isfinite(d))) fail("expected an integer, found " + describe());
  if (d < static_cast<double>(lo) || d > static_cast<double>(hi))
    fail(fmt::format("expected an integer in [{}, {}], found {}", lo, hi, value->dump()));
  return value->is_number_unsigned() ? static_cast<int64_t>(value->get<uint64_t>()) : value->get<int64_t>();
}

bool JsonNode::boolean() const {
  if (!value->is_boolean()) fail("expected true or false, found " + describe());
  return value->get<bool>();
}

const std::string& JsonNode::string() const {
  if (!value->is_string()) fail("expected a string, found " + describe());
  return value->get_ref<const std::string&>();
}

std::string JsonNode::choice(const std::vector<std::string>& choices) const {
  const std::string& s = string();
  for (const auto& c : choices)
    if (c == s) return s;
  fail("unknown value \"" + s + "\"" + suggestChoices(s, choices));
}

size_t JsonNode::size() const {
  if (!value->is_array()) fail("expected an array, found " + describe());
  return value->size();
}

JsonNode JsonNode::operator[](size_t i) const { return JsonNode{source, &(*value)[i], indexPath(path, i)}; }

Vec3 JsonNode::vec3() const {
  if (!value->is_array() || value->size() != 3) fail("expected an array of 3 numbers [x, y, z], found " + describe());
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = static_cast<float>((*this)[i].number(-3.0e38, 3.0e38));
  return v;
}

DVec3 JsonNode::dvec3() const {
  if (!value->is_array() || value->size() != 3) fail("expected an array of 3 numbers [x, y, z], found " + describe());
  DVec3 v;
  for (int i = 0; i < 3; ++i) v[i] = (*this)[i].number(-1e30, 1e30);
  return v;
}

Vec2 JsonNode::vec2() const {
  if (!value->is_array() || value->size() != 2) fail("expected an array of 2 numbers, found " + describe());
  return Vec2(static_cast<float>((*this)[0].number(-3.0e38, 3.0e38)), static_cast<float>((*this)[1].number(-3.0e38, 3.0e38)));
}

Rgb JsonNode::rgb() const {
  if (value->is_number()) return Rgb(static_cast<float>(number(0.0, 3.0e38)));
  if (!value->is_array() || value->size() != 3) fail("expected a colour: [r, g, b] or one number, found " + describe());
  Rgb c;
  for (int i = 0; i < 3; ++i) c[i] = static_cast<float>((*this)[i].number(0.0, 3.0e38));
  return c;
}

std::vector<float> JsonNode::floats() const {
  size_t n = size();
  std::vector<float> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Json& e = (*value)[i];
    if (!e.is_number()) (*this)[i].fail("expected a number, found " + (*this)[i].describe());
    double d = e.get<double>();
    if (!(std::abs(d) <= 3.0e38)) (*this)[i].fail("expected a finite number within float range");
    out.push_back(static_cast<float>(d));
  }
  return out;
}

ObjectReader::ObjectReader(const JsonNode& node) : node_(node) {
  if (!node.value->is_object()) node.fail("expected an object, found " + node.describe());
}

bool ObjectReader::has(const std::string& key) {
  known_.insert(key);
  return node_.value->contains(key);
}

std::optional<JsonNode> ObjectReader::get(const std::string& key) {
  if (!has(key)) return std::nullopt;
  return JsonNode{node_.source, &node_.value->at(key), childPath(node_.path, key)};
}

JsonNode ObjectReader::require(const std::string& key, const std::string& what) {
  auto n = get(key);
  if (!n) node_.fail("missing required key \"" + key + "\" (" + what + ")");
  return *n;
}

double ObjectReader::number(const std::string& key, double fallback, double lo, double hi) {
  auto n = get(key);
  return n ? n->number(lo, hi) : fallback;
}
int64_t ObjectReader::integer(const std::string& key, int64_t fallback, int64_t lo, int64_t hi) {
  auto n = get(key);
  return n ? n->integer(lo, hi) : fallback;
}
bool ObjectReader::boolean(const std::string& key, bool fallback) {
  auto n = get(key);
  return n ? n->boolean() : fallback;
}
std::string ObjectReader::string(const std::string& key, const std::string& fallback) {
  auto n = get(key);
  return n ? n->string() : fallback;
}
std::string ObjectReader::choice(const std::string& key, const std::vector<std::string>& choices, const std::string& fallback) {
  auto n = get(key);
  return n ? n->choice(choices) : fallback;
}
Vec3 ObjectReader::vec3(const std::string& key, Vec3 fallback) {
  auto n = get(key);
  return n ? n->vec3() : fallback;
}
DVec3 ObjectReader::dvec3(const std::string& key, DVec3 fallback) {
  auto n = get(key);
  return n ? n->dvec3() : fallback;
}
Rgb ObjectReader::rgb(const std::string& key, Rgb fallback) {
  auto n = get(key);
  return n ? n->rgb() : fallback;
}

void ObjectReader::finish(const std::string& context) {
  std::vector<std::string> valid(known_.begin(), known_.end());
  for (auto it = node_.value->begin(); it != node_.value->end(); ++it) {
    if (known_.count(it.key())) continue;
    JsonNode child{node_.source, &it.value(), childPath(node_.path, it.key())};
    child.failKey("unknown key \"" + it.key() + "\" in " + context + suggestChoices(it.key(), valid));
  }
}

}  // namespace glint
