// The uniforms every lighting shader in shaders_cpp/ reads, with the OpenGL 4 Shading
// Language Cookbook's names: a point light {Position (eye space), La, Ld, Ls} and a
// material {Ka, Kd, Ks, Shininess}; Gooch's cool-to-warm parameters as Real-Time
// Rendering (4th ed., 5.1) writes them. One Uniforms type for all of them, so a scene
// file fills it once whichever model it names, and switching a model is a one-word change.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

struct PointLight {
  glm::vec4 position{0.0f, 0.0f, 0.0f, 1.0f};  // eye space
  glm::vec3 La{0.1f}, Ld{1.0f}, Ls{1.0f};
};

struct PhongMaterial {
  glm::vec3 Ka{1.0f}, Kd{0.8f}, Ks{0.5f};
  float shininess = 32.0f;
};

// Each term of the Phong reflection model can be switched off, so ambient only, diffuse
// only, ambient + diffuse and full ADS are one shader with different uniforms.
struct LightingTerms {
  bool ambient = true;
  bool diffuse = true;
  bool specular = true;
};

// One-sided shaders light every fragment with the mesh's normal, so the inside of an open
// mesh, seen through its holes, faces away from the light and comes out dark. Two-sided
// ones light back faces (gl_FrontFacing false) with the reversed normal, as the cookbook's
// two-sided shader does with its FrontColor and BackColor.
enum class Sides { One, Two };

// Gooch shading: t = (1 + n.l) / 2 blends k_cool (t = 0, facing away from the light) to
// k_warm (t = 1), with k_cool = cool + alpha Kd and k_warm = warm + beta Kd (Kd is the
// material's diffuse colour). With `highlight`, RTR's highlight term
// s = clamp(100 (r.v) - 97, 0, 1) mixes in highlight_color.
struct GoochParameters {
  glm::vec3 cool{0.0f, 0.0f, 0.55f};
  glm::vec3 warm{0.3f, 0.3f, 0.0f};
  float alpha = 0.25f;
  float beta = 0.25f;
  bool highlight = false;
  glm::vec3 highlight_color{1.0f};
};

// How the normal matrix is made from the model-view matrix.
enum class NormalMatrixMode {
  InverseTranspose,  // correct under any invertible model-view matrix
  UpperLeft,         // the plain upper-left 3x3: wrong under non-uniform scaling
};

inline glm::mat3 normal_matrix(const glm::mat4& model_view,
                               NormalMatrixMode mode = NormalMatrixMode::InverseTranspose) {
  const glm::mat3 upper_left(model_view);
  return mode == NormalMatrixMode::UpperLeft ? upper_left
                                             : glm::transpose(glm::inverse(upper_left));
}

struct ShadingUniforms {
  glm::mat4 model_view{1.0f};
  glm::mat3 normal_matrix{1.0f};  // see normal_matrix()
  glm::mat4 model_view_projection{1.0f};
  PointLight light;
  PhongMaterial material;
  LightingTerms terms;
  GoochParameters gooch;
};

// The uniforms of a model drawn with `model_view` and `projection`.
inline ShadingUniforms make_shading_uniforms(
    const glm::mat4& model_view, const glm::mat4& projection,
    NormalMatrixMode mode = NormalMatrixMode::InverseTranspose) {
  ShadingUniforms u;
  u.model_view = model_view;
  u.normal_matrix = normal_matrix(model_view, mode);
  u.model_view_projection = projection * model_view;
  return u;
}

}  // namespace shadelab::shaders

SHADELAB_API_END
