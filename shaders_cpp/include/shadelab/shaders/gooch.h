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

#include <glm/vec3.hpp>

#include "shadelab/api.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

struct GoochModel {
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
