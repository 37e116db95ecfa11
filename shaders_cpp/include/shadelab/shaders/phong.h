// The Phong reflection model (OpenGL 4 Shading Language Cookbook, ch. 3, "ADS"): at
// eye-space position p with unit normal n, light position L (eye space) and viewer at the
// origin, s = normalize(L - p), v = normalize(-p), r = reflect(-s, n) and
//   colour = La Ka + Ld Kd max(s.n, 0) + Ls Ks max(r.v, 0)^shininess,
// the specular term only where the surface faces the light (s.n > 0). Each term can be
// switched off (ShadingUniforms::terms). Evaluated per vertex (Gouraud shading: the
// colour is interpolated) or per fragment (the eye-space position and normal are).
// Attribute 0: object-space position (xyz); attribute 1: object-space normal (xyz).
#pragma once

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

struct PhongModel {
  struct BatchConstants {
    explicit BatchConstants(const ShadingUniforms& u)
        : light(Vec3Lanes::broadcast(glm::vec3(u.light.position))),
          ambient(Vec3Lanes::broadcast(u.light.La * u.material.Ka)),
          diffuse(Vec3Lanes::broadcast(u.light.Ld * u.material.Kd)),
          specular(Vec3Lanes::broadcast(u.light.Ls * u.material.Ks)),
          shininess(u.material.shininess),
          terms(u.terms) {}
    Vec3Lanes light, ambient, diffuse, specular;
    Lanes shininess;
    LightingTerms terms;
  };
  // The model on a register of lanes. The terms switch per batch, not per lane, so a term
  // that is off costs nothing; the highlight is computed on every lane and kept where the
  // surface faces the light.
  static Vec3Lanes shade(const BatchConstants& k, const Vec3Lanes& position, const Vec3Lanes& n) {
    const Lanes zero(0.0f);
    Vec3Lanes color{zero, zero, zero};
    if (k.terms.ambient) color = k.ambient;
    if (!k.terms.diffuse && !k.terms.specular) return color;
    const Vec3Lanes s = normalize(k.light - position);
    const Lanes s_dot_n = dot(s, n);
    if (k.terms.diffuse) color = color + k.diffuse * xsimd::max(s_dot_n, zero);
    if (k.terms.specular) {
      const Vec3Lanes v = normalize(-position);
      const Lanes r_dot_v = xsimd::max(dot(reflect(-s, n), v), zero);
      const Lanes highlight = xsimd::select(s_dot_n > zero, xsimd::pow(r_dot_v, k.shininess), zero);
      color = color + k.specular * highlight;
    }
    return color;
  }
};

template <Sides sides = Sides::One, Qualifier color = Qualifier::Smooth>
struct PhongPerVertexShader : PerVertexLighting<PhongModel, sides, color> {};

template <Sides sides = Sides::One>
struct PhongPerFragmentShader : PerFragmentLighting<PhongModel, sides> {};

}  // namespace shadelab::shaders

SHADELAB_API_END
