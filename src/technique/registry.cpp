#include "technique/registry.h"

namespace glint {

// Each module's factory (declared here from the same list, so a module adds one line in one place).
#define GLINT_TECHNIQUE(name, factory) std::shared_ptr<const Technique> factory(const Scene&, const RenderPlan&);
#include "technique/techniques.def"
#undef GLINT_TECHNIQUE

const TechniqueRegistry& builtinTechniques() {
  // Immutable after its first (thread-safe) initialisation: a table, not state.
  static const TechniqueRegistry table{
#define GLINT_TECHNIQUE(name, factory) TechniqueEntry{name, factory},
#include "technique/techniques.def"
#undef GLINT_TECHNIQUE
  };
  return table;
}

}  // namespace glint
