// glTF's metallic-roughness material → Glint's Blinn-Phong terms (docs/GLTF.md, docs/SHADING.md),
// one function for the constants of an untextured material (at import) and for every shaded
// point of a textured one (shading/material_eval):
//
//   M_D = base · (1 − metallic)                      (metals have no diffuse term)
//   F0  = mix(0.04, base, metallic)                  (dielectrics reflect ~4 % at normal incidence)
//   α   = roughness²                                 (glTF's perceptual roughness, squared)
//   s   = 2/α² − 2, clamped to [1, 10⁴]              (the Blinn-Phong exponent whose lobe matches a
//                                                     Beckmann distribution of width α: Walter et
//                                                     al. 2007, "Microfacet Models for Refraction", §5.2)
//   M_S = F0 · (s + 8)/8                             (the normalisation of the Blinn-Phong lobe,
//                                                     (s + 8)/8π, times π: Glint's diffuse term is
//                                                     M_D·I·(n·l) without the BRDF's 1/π, so both lobes
//                                                     keep the same ratio as in the BRDF; Akenine-Möller
//                                                     et al., Real-Time Rendering, 3rd ed., §7.6)
//   M_A = M_D + F0                                   (what the surface reflects of light arriving
//                                                     equally from every direction: the diffuse
//                                                     albedo plus the specular lobe's, which is about
//                                                     F0 for all but grazing light. M_A = M_D alone
//                                                     would make every metal black under an ambient
//                                                     light, however bright the environment.)
//
// Singularities: roughness 0 makes α = 0 and s = 2/0 − 2 = ∞, a perfect mirror; it is capped at
// 10⁴ (α < 0.0141 reaches the cap). Roughness 1 gives s = 0, a constant lobe over the
// hemisphere; it is raised to 1 (a broad sheen). Inputs are clamped to [0, 1]; NaN reads as 0
// for metallic and 1 for roughness (what glTF's defaults make of a missing texture).
#pragma once
#include <algorithm>
#include <cmath>

#include "core/math.h"

namespace glint {

struct BlinnPhongTerms {
  Rgb ambient, diffuse, specular;
  float shininess;
};

inline BlinnPhongTerms blinnPhongFromPbr(Rgb base, float metallic, float roughness) {
  metallic = std::isnan(metallic) ? 0.0f : std::clamp(metallic, 0.0f, 1.0f);
  roughness = std::isnan(roughness) ? 1.0f : std::clamp(roughness, 0.0f, 1.0f);
  for (int c = 0; c < 3; ++c) base[c] = std::isfinite(base[c]) ? std::clamp(base[c], 0.0f, 1e30f) : 0.0f;
  BlinnPhongTerms t;
  t.diffuse = base * (1.0f - metallic);
  const float alpha = roughness * roughness;
  t.shininess = alpha > 0.0141f ? std::clamp(2.0f / (alpha * alpha) - 2.0f, 1.0f, 1.0e4f) : 1.0e4f;
  const Rgb f0 = glm::mix(Rgb(0.04f), base, metallic);
  t.specular = f0 * ((t.shininess + 8.0f) / 8.0f);
  t.ambient = t.diffuse + f0;
  return t;
}

}  // namespace glint
