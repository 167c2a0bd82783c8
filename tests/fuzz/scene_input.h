// The input format of fuzz_scene and fuzz_render: optional lines "#D key=value" (each a -D
// override), then the scene's JSON, parsed sandboxed in scenes/ (file references cannot leave it).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene/json_source.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

namespace glint::fuzz {

// Throws InputError for a bad override or scene; nothing else.
inline Scene sceneFromFuzzInput(const uint8_t* data, size_t size, const std::string& scenesDir) {
  std::string text(reinterpret_cast<const char*>(data), size);
  ParseOptions options;
  options.sandbox = true;
  options.maxMemoryBytes = size_t(1) << 30;  // refusals, not allocations past libFuzzer's RSS limit
  while (text.rfind("#D ", 0) == 0) {
    const size_t end = text.find('\n');
    options.overrides.push_back(parseOverride(text.substr(3, end == std::string::npos ? std::string::npos : end - 3)));
    text = end == std::string::npos ? std::string() : text.substr(end + 1);
  }
  JsonSource doc = JsonSource::parse(text, "<fuzz>");
  return parseScene(doc, scenesDir, options);
}

}  // namespace glint::fuzz
