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
    specular = light.Ls * material.Ks * std::pow(std::max(glm::dot(r, v), 0.0f), material.shininess);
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
    const glm::vec4 position(glm::vec3(in[0]), 1.0f);
    out.position = u.model_view_projection * position;
    out.write(kEyePosition, glm::vec3(u.model_view * position));
    out.write(kEyeNormal, glm::normalize(u.normal_matrix * glm::vec3(in[1])));
  }
  static void fragment(const Fragment<6>& in, const Uniforms& u, FragmentOutput& out) {
    const glm::vec3 n = glm::normalize(in.read<3>(kEyeNormal));
    const glm::vec3 color = phong_reflection(u.light, u.material, in.read<3>(kEyePosition), n);
    out.color[0] = glm::vec4(color, 1.0f);
  }
};

}  // namespace shadelab::shaders
