// The input format of fuzz_overrides, shared with the unit test that replays its findings
// (tests/data/fuzz/overrides-*.txt): the first byte picks one of a few real scenes, the rest is
// override lines ("key.path=value", one per line) applied to it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene/overrides.h"
#include "scene/scene_parser.h"

namespace glint::fuzz {

// Scenes rich in keys (materials, lights and every shadow technique, fog, look-up textures) that
// load no files: a parse under the sanitizers costs 10–30 ms, the showcase's (glTF, images) 60.
inline const char* const kOverrideBaseScenes[] = {"shadows-stencil.json", "shadows-projective.json", "lights-spot.json",
                                                  "fog-exp.json",         "shadows-lightmap.json",    "materials.json",
                                                  "lecture-blinn.json",   "textures-lut.json"};

// Throws InputError for a bad override or the scene it makes; nothing else.
inline Scene sceneFromOverrideInput(const uint8_t* data, size_t size, const std::string& scenesDir) {
  ParseOptions options;
  options.sandbox = true;
  const std::string scene = size ? kOverrideBaseScenes[data[0] % std::size(kOverrideBaseScenes)] : kOverrideBaseScenes[0];
  const std::string text = size ? std::string(reinterpret_cast<const char*>(data) + 1, size - 1) : std::string();
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) options.overrides.push_back(parseOverride(text.substr(begin, end - begin)));
    begin = end + 1;
  }
  return loadScene(scenesDir + "/" + scene, options);
}

}  // namespace glint::fuzz
