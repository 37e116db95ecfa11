// Shaders that show what multisampling changes: a varying that is only meaningful inside
// its triangle (the centroid artefact), and a checkerboard finer than the pixels far away
// (per-pixel against per-sample shading, and supersampling with interpolateAtOffset). They
// take ShadingUniforms like the lighting shaders and read attribute 0 (object-space
// position, xyz).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/shader.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// Attribute 2, the corner's barycentric, as a smooth varying; colour = (0, sqrt(b1),
// sqrt(b2)), a square root that is only real inside the triangle, and magenta (1, 0, 1)
// where a weight is negative: a pixel's centre outside the triangle. In a multisample
// framebuffer the partly covered pixels of every edge are shaded at the centre and show
// magenta; `centroid` moves them to a covered sample and the magenta goes. Red is 0
// everywhere else.
struct BarycentricSqrtShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"barycentric", 3, Qualifier::Smooth}};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.position = clip_position(in, u);
    out.write(0, glm::vec3(in[2]));
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    const glm::vec3 b = in.read<3>(0);
    if (std::min({b.x, b.y, b.z}) < 0.0f)
      out.color[0] = glm::vec4(1.0f, 0.0f, 1.0f, 1.0f);
    else
      out.color[0] = glm::vec4(0.0f, std::sqrt(b.y), std::sqrt(b.z), 1.0f);
  }
};

// The checkerboard of kCheckerCells cells per object-space unit in x and z: 1 or 0.
inline constexpr float kCheckerCells = 16.0f;
inline float checker(float x, float z) {
  const int parity = int(std::floor(x * kCheckerCells) + std::floor(z * kCheckerCells)) & 1;
  return float(parity);
}

// The object-space position as a smooth varying; colour = the checkerboard at it, grey.
// Far away its cells shrink below a pixel and one evaluation per pixel aliases; per-sample
// shading (`min_sample_shading`) evaluates it at every sample.
struct CheckerboardShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"position", 3, Qualifier::Smooth}};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.position = clip_position(in, u);
    out.write(0, glm::vec3(in[0]));
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    const float c = checker(in.varying(0), in.varying(2));
    out.color[0] = glm::vec4(c, c, c, 1.0f);
  }
};

// The same checkerboard supersampled in the shader: the mean of four evaluations,
// interpolateAtOffset at the 4x sample positions' offsets from the centre, once per pixel
// in a single-sample framebuffer.
struct CheckerboardSupersampledShader {
  using Uniforms = ShadingUniforms;
  static constexpr bool interpolates_at = true;
  static constexpr std::array varyings{Varying{"position", 3, Qualifier::Smooth}};
  static constexpr std::array<std::array<float, 2>, 4> kOffsets{
      {{-0.125f, -0.375f}, {0.375f, -0.125f}, {-0.375f, 0.125f}, {0.125f, 0.375f}}};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.position = clip_position(in, u);
    out.write(0, glm::vec3(in[0]));
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    float sum = 0.0f;
    for (const auto& [dx, dy] : kOffsets)
      sum += checker(in.interpolate_at_offset(0, dx, dy), in.interpolate_at_offset(2, dx, dy));
    const float c = sum / float(kOffsets.size());
    out.color[0] = glm::vec4(c, c, c, 1.0f);
  }
};

}  // namespace shadelab::shaders

SHADELAB_API_END
