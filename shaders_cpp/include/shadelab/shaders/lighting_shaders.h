// How the lighting shaders of diffuse.h, phong.h and gooch.h are made from a reflection
// model, so that each model is written once per stage and every model gets the same
// per-vertex and per-fragment shaders, one- and two-sided:
//   - PerVertexLighting (Gouraud shading): the vertex shader evaluates the model and the
//     colour varying carries the result, with the qualifier the shader is instantiated
//     with. Two-sided, it evaluates the model with n and with -n (the cookbook's
//     FrontColor and BackColor) and each fragment takes the one its face needs. It shades
//     a batch of vertices at a time (`vertex_batch`), evaluating the model on registers of
//     vertex lanes: the same code, and so the same values, as a fragment at the same
//     position and normal gets per fragment; and no branch on what a vertex's light is,
//     so a vertex costs the same whichever way the mesh's normals point.
//   - PerFragmentLighting: the vertex shader passes the eye-space position and normal on,
//     and each fragment renormalizes the interpolated normal (reversed on back faces when
//     two-sided) and evaluates the model, a SIMD register of lanes at a time.
// Both read attribute 0 (object-space position, xyz), attribute 1 (object-space normal,
// xyz) and ShadingUniforms; they write the colour with alpha 1.
#pragma once

#include <array>
#include <concepts>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/shader.h"
#include "shadelab/shaders/lanes.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// A reflection model, evaluated at eye-space positions with unit eye-space normals, a
// register of lanes (vertices or fragments) at a time, with BatchConstants: the uniform
// values it needs, broadcast to lanes once per batch.
template <class M>
concept ReflectionModel =
    std::constructible_from<typename M::BatchConstants, const ShadingUniforms&> &&
    requires(const typename M::BatchConstants& constants, const Vec3Lanes& lanes) {
  { M::shade(constants, lanes, lanes) } -> std::same_as<Vec3Lanes>;
};

struct EyeSpaceVertex {
  glm::vec3 position;
  glm::vec3 normal;  // unit length
};

// Writes gl_Position and returns the vertex in eye space, with the normal read from
// attribute `normal_attribute`.
template <uint32_t N>
EyeSpaceVertex transform_vertex(const VertexAttributes& in, const ShadingUniforms& u,
                                VertexOutput<N>& out, uint32_t normal_attribute = 1) {
  const glm::vec4 position{glm::vec3(in[0]), 1.0f};
  out.position = u.model_view_projection * position;
  return {glm::vec3(u.model_view * position),
          glm::normalize(u.normal_matrix * glm::vec3(in[normal_attribute]))};
}

template <Sides sides, Qualifier color>
constexpr auto lit_color_varyings() {
  if constexpr (sides == Sides::One)
    return std::array{Varying{"color", 3, color}};
  else
    return std::array{Varying{"front_color", 3, color}, Varying{"back_color", 3, color}};
}

// `normal_attribute` is 1 but for PositionAsNormalShader, which shows what reading the
// normal from the position attribute does.
template <ReflectionModel Model, Sides sides, Qualifier color, uint32_t normal_attribute = 1>
struct PerVertexLighting {
  using Uniforms = ShadingUniforms;
  static constexpr auto varyings = lit_color_varyings<sides, color>();
  static constexpr uint32_t kComponents = total_components(varyings);
  static constexpr uint32_t kFrontColor = component_offset(varyings, 0);

  static void vertex_batch(const VertexBatch& in, const Uniforms& u,
                           VertexBatchOutput<kComponents>& out) {
    // The registers that hold a vertex: lanes past `count` in them are padding (lane 0's
    // vertex again), shaded and dropped; registers past them are skipped.
    const uint32_t lanes = (in.count + kLaneWidth - 1) / kLaneWidth * kLaneWidth;
    // The eye-space positions and normals by component and lane, as registers load them.
    alignas(64) std::array<LaneArray, 6> eye;
    for (uint32_t lane = 0; lane < lanes; ++lane) {
      const EyeSpaceVertex vertex = transform_vertex(in.lane(lane), u, out[lane], normal_attribute);
      for (uint32_t c = 0; c < 3; ++c) {
        eye[c][lane] = vertex.position[c];
        eye[3 + c][lane] = vertex.normal[c];
      }
    }
    const typename Model::BatchConstants constants(u);
    alignas(64) std::array<LaneArray, 3> front, back;
    for (uint32_t reg = 0; reg < lanes / kLaneWidth; ++reg) {
      const Vec3Lanes position = load_vec3_lanes(&eye[0], reg);
      const Vec3Lanes normal = load_vec3_lanes(&eye[3], reg);
      store_vec3_lanes(front, reg, Model::shade(constants, position, normal));
      if constexpr (sides == Sides::Two)
        store_vec3_lanes(back, reg, Model::shade(constants, position, -normal));
    }
    for (uint32_t lane = 0; lane < in.count; ++lane) {
      for (uint32_t c = 0; c < 3; ++c) out[lane].write(kFrontColor + c, front[c][lane]);
      if constexpr (sides == Sides::Two)
        for (uint32_t c = 0; c < 3; ++c)
          out[lane].write(component_offset(varyings, 1) + c, back[c][lane]);
    }
  }
  static void fragment(const Fragment<kComponents>& in, const Uniforms&, FragmentOutput& out) {
    uint32_t offset = kFrontColor;
    if constexpr (sides == Sides::Two)
      if (!in.front_facing()) offset = component_offset(varyings, 1);
    out.color[0] = glm::vec4(in.template read<3>(offset), 1.0f);
  }
};

template <ReflectionModel Model, Sides sides>
struct PerFragmentLighting {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"eye_position", 3, Qualifier::Smooth},
                                       Varying{"eye_normal", 3, Qualifier::Smooth}};
  static constexpr uint32_t kEyePosition = component_offset(varyings, 0);
  static constexpr uint32_t kEyeNormal = component_offset(varyings, 1);

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<6>& out) {
    const EyeSpaceVertex eye = transform_vertex(in, u, out);
    out.write(kEyePosition, eye.position);
    out.write(kEyeNormal, eye.normal);
  }
  static void fragment_batch(const FragmentBatch<6>& in, const Uniforms& u, BatchOutput& out) {
    const typename Model::BatchConstants constants(u);
    // Two-sided: back faces see the normal reversed (each quad has its triangle's face).
    alignas(64) LaneArray facing;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
      facing[lane] = sides == Sides::Two && !in.front_facing(lane) ? -1.0f : 1.0f;
    for (uint32_t lane = 0; lane < 4 * in.quad_count; lane += kLaneWidth) {
      const uint32_t reg = lane / kLaneWidth;
      const Vec3Lanes position = load_vec3_lanes(in, kEyePosition, reg);
      // Interpolation shortens the unit vertex normals between the vertices.
      const Vec3Lanes n = normalize(load_vec3_lanes(in, kEyeNormal, reg));
      store_color(out, 0, reg, Model::shade(constants, position, n * load_lanes(facing, reg)),
                  1.0f);
    }
  }
};

}  // namespace shadelab::shaders

SHADELAB_API_END
