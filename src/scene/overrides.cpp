#include "scene/overrides.h"

namespace glint {

Override parseOverride(const std::string& arg) {
  auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(SourceLocation{"-D " + arg, 0, 0, ""}, "expected -D key.path=value");
  return Override{arg.substr(0, eq), arg.substr(eq + 1), "-D " + arg};
}

std::vector<std::string> splitPath(const std::string& path) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : path) {
    if (c == '.' || c == '[' || c == ']') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else cur += c;
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string pathSyntaxProblem(const std::string& path) {
  if (path.front() == '.') return "it starts with '.'";
  if (path.back() == '.') return "it ends with '.'";
  if (path.find("..") != std::string::npos) return "it has an empty key between two '.'";
  int open = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '[') {
      if (open) return "'[' inside '[…]'";
      open = 1;
      if (i + 1 < path.size() && path[i + 1] == ']') return "'[]' has no index";
    } else if (path[i] == ']') {
      if (!open) return "']' without '['";
      open = 0;
      if (i + 1 < path.size() && path[i + 1] != '.' && path[i + 1] != '[') return "']' must be followed by '.', '[' or the end";
    }
  }
  return open ? "'[' is not closed" : "";
}

static bool isIndex(const std::string& s) {
  return !s.empty() && s.size() < 10 && std::all_of(s.begin(), s.end(), ::isdigit);
}

void applyOverrides(JsonSource& doc, const std::vector<Override>& overrides) {
  for (const auto& o : overrides) {
    SourceLocation where{o.text, 0, 0, o.path};
    auto segs = splitPath(o.path);
    if (segs.empty()) throw InputError(where, "empty key path");
    if (const std::string why = pathSyntaxProblem(o.path); !why.empty()) throw InputError(where, "malformed key path: " + why);
    Json value;
    try {
      value = Json::parse(o.value);
    } catch (const Json::parse_error&) {
      value = o.value;  // not JSON: a plain string
    } catch (const Json::out_of_range&) {  // JSON, but a number beyond double (1e400): found by fuzz_overrides
      throw InputError(where, "the value has a number outside the range of a double (about ±1.8e308)");
    }
    if (value.is_number_float() && !std::isfinite(value.get<double>())) throw InputError(where, "the value is not a finite number");
    Json* node = &doc.mutableRoot();
    std::string canonical;
    for (size_t i = 0; i < segs.size(); ++i) {
      const std::string& s = segs[i];
      bool last = i + 1 == segs.size();
      if (node->is_array()) {
        size_t idx = node->size();
        if (isIndex(s)) idx = std::stoul(s);
        else
          for (size_t k = 0; k < node->size(); ++k)
            if ((*node)[k].is_object() && (*node)[k].value("name", std::string()) == s) { idx = k; break; }
        if (idx >= node->size()) {
          std::vector<std::string> names;
          for (size_t k = 0; k < node->size(); ++k)
            names.push_back((*node)[k].is_object() && (*node)[k].contains("name") && (*node)[k]["name"].is_string()
                                ? (*node)[k]["name"].get<std::string>() : std::to_string(k));
          throw InputError(where, "no element \"" + s + "\" in the array at " + (canonical.empty() ? "<root>" : canonical) + suggestChoices(s, names));
        }
        canonical = indexPath(canonical, idx);
        node = &(*node)[idx];
      } else {
        if (node->is_null()) {
          *node = Json::object();
          // An object this override creates stands in no file: errors about it name the -D.
          if (!canonical.empty()) doc.setOverrideOrigin(canonical, o.text);
        }
        // A technique written as its name ("shadow": "shadowmap") is the object {"technique": name}:
        // so that `shadow.technique` or `shadow.resolution` can be set on it.
        const bool techniqueKey = canonical.size() >= 6 && (canonical.ends_with(".shadow") || canonical.ends_with(".reflection"));
        if (node->is_string() && techniqueKey) *node = Json{{"technique", node->get<std::string>()}};
        if (!node->is_object()) throw InputError(where, "cannot set \"" + s + "\": " + (canonical.empty() ? "<root>" : canonical) + " is not an object");
        canonical = childPath(canonical, s);
        node = &(*node)[s];
      }
      if (last) *node = value;
    }
    doc.setOverrideOrigin(canonical, o.text);
  }
}

}  // namespace glint
