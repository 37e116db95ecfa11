// The Phong reflection model (OpenGL 4 Shading Language Cookbook, ch. 3, "ADS"): at
// eye-space position p with unit normal n, light position L (eye space) and viewer at the
// origin, s = normalize(L - p), v = normalize(-p), r = reflect(-s, n) and
//   colour = La Ka + Ld Kd max(s.n, 0) + Ls Ks max(r.v, 0)^shininess,
// the specular term only where the surface faces the light (s.n > 0). Each term can be
// switched off (ShadingUniforms::terms). Evaluated per vertex (Gouraud shading: the
// colour is interpolated) or per fragment (the eye-space position and normal are).
// Attribute 0: object-space position (xyz); attribute 1: object-space normal (xyz).
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/pipeline/types.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// The reflected light at eye-space `position` with unit normal `n`, in float: what the
// per-vertex shaders compute at each vertex.
inline glm::vec3 phong_reflection(const PointLight& light, const PhongMaterial& material,
                                  const LightingTerms& terms, const glm::vec3& position,
                                  const glm::vec3& n) {
  glm::vec3 color(0.0f);
  if (terms.ambient) color = light.La * material.Ka;
  const glm::vec3 s = glm::normalize(glm::vec3(light.position) - position);
  const float s_dot_n = glm::dot(s, n);
  if (terms.diffuse) color += light.Ld * material.Kd * std::max(s_dot_n, 0.0f);
  if (terms.specular && s_dot_n > 0.0f) {
    const glm::vec3 v = glm::normalize(-position);
    const glm::vec3 r = glm::reflect(-s, n);
    color += light.Ls * material.Ks * std::pow(std::max(glm::dot(r, v), 0.0f), material.shininess);
  }
  return color;
}

struct PhongModel {
  static glm::vec3 shade(const ShadingUniforms& u, const glm::vec3& position, const glm::vec3& n) {
    return phong_reflection(u.light, u.material, u.terms, position, n);
  }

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
  // phong_reflection() on a register of lanes. The terms switch per batch, not per lane,
  // so a term that is off costs nothing.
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
