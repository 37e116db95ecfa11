// Diffuse (Lambertian) reflection, the OpenGL 4 Shading Language Cookbook's first shader
// (ch. 3, "diffuse"): at eye-space position p with unit normal n and light position L
// (eye space), s = normalize(L - p) and
//   colour = Ld Kd max(s.n, 0),
// with no ambient or specular term (phong.h has those). Evaluated per vertex (Gouraud
// shading: the colour is interpolated) or per fragment (the eye-space position and normal
// are). Attribute 0: object-space position (xyz); attribute 1: object-space normal (xyz).
#pragma once

#include <glm/vec3.hpp>

#include "shadelab/api.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

struct DiffuseModel {
  struct BatchConstants {
    explicit BatchConstants(const ShadingUniforms& u)
        : light(Vec3Lanes::broadcast(glm::vec3(u.light.position))),
          diffuse(Vec3Lanes::broadcast(u.light.Ld * u.material.Kd)) {}
    Vec3Lanes light, diffuse;
  };
  static Vec3Lanes shade(const BatchConstants& k, const Vec3Lanes& position, const Vec3Lanes& n) {
    const Vec3Lanes s = normalize(k.light - position);
    return k.diffuse * xsimd::max(dot(s, n), Lanes(0.0f));
  }
};

template <Sides sides = Sides::One, Qualifier color = Qualifier::Smooth>
struct DiffusePerVertexShader : PerVertexLighting<DiffuseModel, sides, color> {};

template <Sides sides = Sides::One>
struct DiffusePerFragmentShader : PerFragmentLighting<DiffuseModel, sides> {};

}  // namespace shadelab::shaders

SHADELAB_API_END
