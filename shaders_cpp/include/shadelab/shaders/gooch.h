// Gooch shading, the cool-to-warm technical-illustration model (Real-Time Rendering, 4th
// ed., 5.1): at eye-space position p with unit normal n, light position L (eye space) and
// viewer at the origin, s = normalize(L - p) and
//   t = (1 + n.s) / 2,  k_cool = cool + alpha Kd,  k_warm = warm + beta Kd,
//   colour = t k_warm + (1 - t) k_cool,
// so surfaces facing the light are warm and those facing away cool, never black. With
// GoochParameters::highlight, RTR's highlight s_h = clamp(100 (r.v) - 97, 0, 1), with
// r = reflect(-s, n) and v = normalize(-p), mixes in the highlight colour:
//   colour = s_h highlight_color + (1 - s_h) colour.
// Reads ShadingUniforms::gooch, the light's position and the material's Kd. Evaluated per
// vertex (Gouraud shading: the colour is interpolated) or per fragment (the eye-space
// position and normal are). Attribute 0: object-space position (xyz); attribute 1:
// object-space normal (xyz).
#pragma once

#include <algorithm>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "shadelab/api.h"
#include "shadelab/pipeline/types.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// The Gooch colour at eye-space `position` with unit normal `n`, in float.
inline glm::vec3 gooch_shading(const PointLight& light, const PhongMaterial& material,
                               const GoochParameters& gooch, const glm::vec3& position,
                               const glm::vec3& n) {
  const glm::vec3 s = glm::normalize(glm::vec3(light.position) - position);
  const float t = (1.0f + glm::dot(n, s)) / 2.0f;
  const glm::vec3 cool = gooch.cool + gooch.alpha * material.Kd;
  const glm::vec3 warm = gooch.warm + gooch.beta * material.Kd;
  const glm::vec3 color = t * warm + (1.0f - t) * cool;
  if (!gooch.highlight) return color;
  const glm::vec3 v = glm::normalize(-position);
  const float s_h = std::clamp(100.0f * glm::dot(glm::reflect(-s, n), v) - 97.0f, 0.0f, 1.0f);
  return s_h * gooch.highlight_color + (1.0f - s_h) * color;
}

struct GoochModel {
  static glm::vec3 shade(const ShadingUniforms& u, const glm::vec3& position, const glm::vec3& n) {
    return gooch_shading(u.light, u.material, u.gooch, position, n);
  }

  struct BatchConstants {
    explicit BatchConstants(const ShadingUniforms& u)
        : light(Vec3Lanes::broadcast(glm::vec3(u.light.position))),
          cool(Vec3Lanes::broadcast(u.gooch.cool + u.gooch.alpha * u.material.Kd)),
          warm(Vec3Lanes::broadcast(u.gooch.warm + u.gooch.beta * u.material.Kd)),
          highlight_color(Vec3Lanes::broadcast(u.gooch.highlight_color)),
          highlight(u.gooch.highlight) {}
    Vec3Lanes light, cool, warm, highlight_color;
    bool highlight;
  };
  static Vec3Lanes shade(const BatchConstants& k, const Vec3Lanes& position, const Vec3Lanes& n) {
    const Lanes one(1.0f);
    const Vec3Lanes s = normalize(k.light - position);
    const Lanes t = (one + dot(n, s)) / Lanes(2.0f);
    const Vec3Lanes color = k.warm * t + k.cool * (one - t);
    if (!k.highlight) return color;
    const Vec3Lanes v = normalize(-position);
    const Lanes s_h = xsimd::min(
        xsimd::max(Lanes(100.0f) * dot(reflect(-s, n), v) - Lanes(97.0f), Lanes(0.0f)), one);
    return k.highlight_color * s_h + color * (one - s_h);
  }
};

template <Sides sides = Sides::One, Qualifier color = Qualifier::Smooth>
struct GoochPerVertexShader : PerVertexLighting<GoochModel, sides, color> {};

template <Sides sides = Sides::One>
struct GoochPerFragmentShader : PerFragmentLighting<GoochModel, sides> {};

}  // namespace shadelab::shaders

SHADELAB_API_END
