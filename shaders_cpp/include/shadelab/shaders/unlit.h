// Unlit shaders: the smallest shaders on the core's interface, used by the tests and as
// the example of how a shader is written.
#pragma once

#include <array>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/shader.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// Attribute 0: position; attribute 1: colour. The colour varying is smooth by default;
// a draw can override it to noperspective or flat (the provoking vertex's colour).
struct VertexColorShader {
  struct Uniforms {
    glm::mat4 model_view_projection{1.0f};
  };
  static constexpr std::array varyings{Varying{"color", 4, Qualifier::Smooth}};
  static constexpr uint32_t kColor = component_offset(varyings, 0);

  static void vertex(const VertexAttributes& in, const Uniforms& uniforms, VertexOutput<4>& out) {
    out.position = uniforms.model_view_projection * in[0];
    out.write(kColor, in[1]);
  }
  static void fragment(const Fragment<4>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = in.read<4>(kColor);
  }
};

// Attribute 0: position; every fragment gets the uniform colour. No varyings.
struct ConstantColorShader {
  struct Uniforms {
    glm::mat4 model_view_projection{1.0f};
    glm::vec4 color{1.0f};
  };
  static constexpr std::array<Varying, 0> varyings{};

  static void vertex(const VertexAttributes& in, const Uniforms& uniforms, VertexOutput<0>& out) {
    out.position = uniforms.model_view_projection * in[0];
  }
  static void fragment(const Fragment<0>&, const Uniforms& uniforms, FragmentOutput& out) {
    out.color[0] = uniforms.color;
  }
};

}  // namespace shadelab::shaders

SHADELAB_API_END
