// The Phong reflection model (ambient + diffuse + specular) evaluated per fragment, with
// the OpenGL 4 Shading Language Cookbook's uniform names: a point light {Position in eye
// space, La, Ld, Ls} and a material {Ka, Kd, Ks, Shininess}.
// Attribute 0: object-space position (xyz); attribute 1: object-space normal (xyz).
#pragma once

#include <array>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/pipeline/shader.h"
#include "shadelab/shaders/lanes.h"

namespace shadelab::shaders {

struct PointLight {
  glm::vec4 position{0.0f, 0.0f, 0.0f, 1.0f};  // eye space
  glm::vec3 La{0.1f}, Ld{1.0f}, Ls{1.0f};
};

struct PhongMaterial {
  glm::vec3 Ka{1.0f}, Kd{0.8f}, Ks{0.5f};
  float shininess = 32.0f;
};

// The reflected light at eye-space `position` with unit normal `n`: ambient + diffuse +
// specular, the specular term only where the surface faces the light (n . s > 0).
inline glm::vec3 phong_reflection(const PointLight& light, const PhongMaterial& material,
                                  const glm::vec3& position, const glm::vec3& n) {
  const glm::vec3 s = glm::normalize(glm::vec3(light.position) - position);
  const glm::vec3 v = glm::normalize(-position);
  const glm::vec3 r = glm::reflect(-s, n);
  const float s_dot_n = std::max(glm::dot(s, n), 0.0f);
  const glm::vec3 ambient = light.La * material.Ka;
  const glm::vec3 diffuse = light.Ld * material.Kd * s_dot_n;
  glm::vec3 specular(0.0f);
  if (s_dot_n > 0.0f)
    specular =
        light.Ls * material.Ks * std::pow(std::max(glm::dot(r, v), 0.0f), material.shininess);
  return ambient + diffuse + specular;
}

struct PhongPerFragmentShader {
  struct Uniforms {
    glm::mat4 model_view{1.0f};
    glm::mat3 normal_matrix{1.0f};  // inverse transpose of model_view's upper-left 3x3
    glm::mat4 model_view_projection{1.0f};
    PointLight light;
    PhongMaterial material;
  };
  static constexpr std::array varyings{Varying{"eye_position", 3, Qualifier::Smooth},
                                       Varying{"eye_normal", 3, Qualifier::Smooth}};
  static constexpr uint32_t kEyePosition = component_offset(varyings, 0);
  static constexpr uint32_t kEyeNormal = component_offset(varyings, 1);

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<6>& out) {
    const glm::vec4 position{glm::vec3(in[0]), 1.0f};
    out.position = u.model_view_projection * position;
    out.write(kEyePosition, glm::vec3(u.model_view * position));
    out.write(kEyeNormal, glm::normalize(u.normal_matrix * glm::vec3(in[1])));
  }
  // phong_reflection() on a whole batch of fragments, a register of lanes at a time.
  static void fragment_batch(const FragmentBatch<6>& in, const Uniforms& u, BatchOutput& out) {
    const Vec3Lanes light = Vec3Lanes::broadcast(glm::vec3(u.light.position));
    const Vec3Lanes ambient = Vec3Lanes::broadcast(u.light.La * u.material.Ka);
    const Vec3Lanes diffuse_color = Vec3Lanes::broadcast(u.light.Ld * u.material.Kd);
    const Vec3Lanes specular_color = Vec3Lanes::broadcast(u.light.Ls * u.material.Ks);
    const Lanes zero(0.0f), shininess(u.material.shininess);
    for (uint32_t r = 0; r < 4 * in.quad_count; r += kLaneWidth) {
      const uint32_t reg = r / kLaneWidth;
      const Vec3Lanes position = load_vec3_lanes(in, kEyePosition, reg);
      const Vec3Lanes n = normalize(load_vec3_lanes(in, kEyeNormal, reg));
      const Vec3Lanes s = normalize(light - position);
      const Vec3Lanes v = normalize(-position);
      const Vec3Lanes reflected = reflect(-s, n);
      const Lanes s_dot_n = xsimd::max(dot(s, n), zero);
      const Lanes highlight = xsimd::pow(xsimd::max(dot(reflected, v), zero), shininess);
      const Lanes lit = xsimd::select(s_dot_n > zero, highlight, zero);
      store_color(out, 0, reg, ambient + diffuse_color * s_dot_n + specular_color * lit, 1.0f);
    }
  }
};

}  // namespace shadelab::shaders
