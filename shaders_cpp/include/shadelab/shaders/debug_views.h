// Debug views: shaders that show a quantity of the mesh or of the pipeline as colour
// instead of lighting the surface. They take ShadingUniforms like the lighting shaders,
// so a scene switches to one by naming it, and write alpha 1. All read attribute 0
// (object-space position, xyz); each says what else it reads.
#pragma once

#include <array>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/shader.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

inline glm::vec4 clip_position(const VertexAttributes& in, const ShadingUniforms& u) {
  return u.model_view_projection * glm::vec4(glm::vec3(in[0]), 1.0f);
}

// The eye-space normal (attribute 1 through the normal matrix), interpolated and
// renormalized, mapped from [-1, 1] to [0, 1]: colour = n * 0.5 + 0.5.
struct NormalColorShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"eye_normal", 3, Qualifier::Smooth}};
  static constexpr uint32_t kEyeNormal = component_offset(varyings, 0);

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.write(kEyeNormal, transform_vertex(in, u, out).normal);
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    const glm::vec3 n = glm::normalize(in.read<3>(kEyeNormal));
    out.color[0] = glm::vec4(n * 0.5f + 0.5f, 1.0f);
  }
};

// The classic bug of passing the position attribute where the normal belongs: per-vertex
// diffuse lighting (DiffusePerVertexShader's) with the object-space position, through the
// normal matrix and normalized, as the normal. Right only for a sphere centred on the
// object's origin, so any other mesh shows the shading the mistake produces.
struct PositionAsNormalShader : PerVertexLighting<DiffuseModel, Sides::One, Qualifier::Smooth, 0> {
};

// Attribute 2, the corner's barycentric (1, 0, 0), (0, 1, 0) or (0, 0, 1), as a varying
// with qualifier Q: colour = the three weights. Smooth shows perspective-correct
// barycentrics, NoPerspective screen-space ones. Attribute 2 exists only on unwelded
// meshes (each triangle has its own corners); without it every fragment is black.
template <Qualifier Q>
struct BarycentricShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"barycentric", 3, Q}};
  static constexpr uint32_t kBarycentric = component_offset(varyings, 0);

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.position = clip_position(in, u);
    out.write(kBarycentric, glm::vec3(in[2]));
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.read<3>(kBarycentric), 1.0f);
  }
};

// gl_PrimitiveID's colour, a bijection of the id's low 24 bits onto the 2^24 8-bit RGB
// colours, so that any two ids that differ by less than 2^24 (every pair in a draw of up
// to 16M triangles) get different colours. Each step is a bijection of [0, 2^24):
//   h = id mod 2^24
//   h = (h * 0x9E3779 + 0x7F4A7C) mod 2^24,  h ^= h >> 12
//   h = (h * 0x5BD1E9) mod 2^24,             h ^= h >> 12
//   colour = (h >> 16, (h >> 8) mod 256, h mod 256) / 255
// (affine maps with an odd multiplier and xor-shifts are invertible). The multipliers
// (the 24-bit golden-ratio fraction, as in Fibonacci hashing, and MurmurHash2's high 24
// bits) carry the low bits of the id into the high ones and the shifts carry those back
// down, so consecutive ids get unrelated colours rather than neighbouring blue levels.
// Distinct is not always far apart: of the first 2^20 pairs of consecutive ids, 0.2 %
// differ by under 16/255 in every channel.
constexpr glm::vec4 primitive_id_color(uint32_t primitive_id) {
  constexpr uint32_t kMask = 0xFFFFFFu;
  // The products overflow 32 bits; unsigned wrap-around is arithmetic mod 2^32, which
  // the mask reduces to mod 2^24.
  uint32_t h = primitive_id & kMask;
  h = (h * 0x9E3779u + 0x7F4A7Cu) & kMask;
  h ^= h >> 12;
  h = (h * 0x5BD1E9u) & kMask;
  h ^= h >> 12;
  return glm::vec4(float(h >> 16) / 255.0f, float((h >> 8) & 0xFFu) / 255.0f,
                   float(h & 0xFFu) / 255.0f, 1.0f);
}

// gl_PrimitiveID through primitive_id_color(). No varyings.
struct PrimitiveIdShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array<Varying, 0> varyings{};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<0>& out) {
    out.position = clip_position(in, u);
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = primitive_id_color(in.primitive_id());
  }
};

// gl_FragCoord.z, the window depth (0 at the near value of the depth range, 1 at the far
// one), as grey. No varyings.
struct DepthShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array<Varying, 0> varyings{};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<0>& out) {
    out.position = clip_position(in, u);
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    const float z = in.frag_coord().z;
    out.color[0] = glm::vec4(z, z, z, 1.0f);
  }
};

// gl_FragCoord.w, the interpolated 1/w (1 / eye-space depth under a perspective
// projection), as grey: above 1 nearer than one unit, so use outputs.scale to see it. No
// varyings.
struct InverseWShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array<Varying, 0> varyings{};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<0>& out) {
    out.position = clip_position(in, u);
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    const float w = in.frag_coord().w;
    out.color[0] = glm::vec4(w, w, w, 1.0f);
  }
};

// The provoking vertex's gl_VertexID in red, through a flat varying (the value GL's flat
// interpolation hands every fragment of the triangle): a value to read back more than a
// colour. Exact for ids below 2^24, the integers a float holds. Green and blue are 0.
struct ProvokingVertexShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{Varying{"provoking_vertex_id", 1, Qualifier::Flat}};
  // Every integer up to 2^24 converts to float exactly.
  static constexpr uint32_t kExactVertexIds = 1u << 24;

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<1>& out) {
    out.position = clip_position(in, u);
    out.varyings[0] = float(in.vertex_id());
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), 0.0f, 0.0f, 1.0f);
  }
};

// (1, 1, 1, 1) from every fragment. With additive blending (source and destination factors
// One, set by the caller) on a colour cleared to 0, each channel counts the fragments that
// reached the pixel, exactly: small integers add exactly in float. No varyings.
struct OverdrawShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array<Varying, 0> varyings{};

  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<0>& out) {
    out.position = clip_position(in, u);
  }
  static void fragment(const Fragment<0>&, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f);
  }
};

}  // namespace shadelab::shaders

SHADELAB_API_END
