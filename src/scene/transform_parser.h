// Transforms in a scene file. Forms (schema: $defs/transform):
//   {"matrix": [16 numbers, row-major as written]}
//   {"translate": [x,y,z], "rotate": {"axis": [x,y,z], "degrees": a}, "scale": [x,y,z] | s}
//       applied as scale, then rotate, then translate: M = T · R · S
//   {"look_at": {"eye": [...], "target": [...], "up": [...]}}  (−Z of the object faces target)
//   [t1, t2, ...]  each one of the forms above, applied in order: M = tn · … · t2 · t1
#pragma once
#include "scene/json_reader.h"

namespace glint {
DMat4 parseTransform(const JsonNode& node);
// worldFromCamera for a camera at `eye` looking at `target`; fails on degenerate input.
DMat4 lookAtTransform(const JsonNode& where, DVec3 eye, DVec3 target, DVec3 up);
}  // namespace glint
