// The fixed-function state of a draw, one struct per GL state group. Defaults are GL's
// defaults, so a default-constructed PipelineState behaves like a fresh GL context
// (with the depth test enabled only when asked for, as in GL).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/types.h"

SHADELAB_API_BEGIN

namespace shadelab {

// glViewport: the window rectangle clip space maps to. Offsets may be negative; both the
// offset and the size are bounded so that the guard band (geometry/src/fixed_point.h) holds.
struct Viewport {
  int32_t x = 0;
  int32_t y = 0;
  int32_t width = 0;   // 0: the framebuffer's width
  int32_t height = 0;  // 0: the framebuffer's height
};

// glDepthRangef: window depth = (far - near) / 2 * z_ndc + (near + far) / 2.
struct DepthRange {
  float near_value = 0.0f;
  float far_value = 1.0f;
};

// glScissor, enabled when present.
struct ScissorRect {
  int32_t x = 0;
  int32_t y = 0;
  int32_t width = 0;
  int32_t height = 0;
};

struct RasterizerState {
  FrontFace front_face = FrontFace::CounterClockwise;
  CullMode cull = CullMode::None;
};

struct DepthState {
  bool test = false;                     // GL_DEPTH_TEST
  CompareFunc func = CompareFunc::Less;  // glDepthFunc
  bool write = true;                     // glDepthMask
};

struct BlendState {
  bool enabled = false;  // GL_BLEND
  BlendFactor src_rgb = BlendFactor::One;
  BlendFactor dst_rgb = BlendFactor::Zero;
  BlendFactor src_alpha = BlendFactor::One;
  BlendFactor dst_alpha = BlendFactor::Zero;
  BlendEquation equation_rgb = BlendEquation::Add;
  BlendEquation equation_alpha = BlendEquation::Add;
};

// glColorMask, one flag per channel.
struct ColorMask {
  bool r = true, g = true, b = true, a = true;
  bool all() const { return r && g && b && a; }
  bool none() const { return !r && !g && !b && !a; }
};

// glSampleCoverage(value, invert) with GL_SAMPLE_COVERAGE enabled: the fragment keeps the
// samples below floor(value * samples), or, inverted, the others (as llvmpipe builds the
// mask; docs/gl-rules.md, "Multisampling").
struct SampleCoverage {
  float value = 1.0f;  // clamped to [0, 1], as glSampleCoverage clamps it
  bool invert = false;
};

// The multisample state. They apply to multisample framebuffers only, as in GL.
//   sample_mask: glSampleMaski(0, mask) with GL_SAMPLE_MASK enabled when present: bit s
//     clear removes sample s from every fragment's coverage, before shading.
//   sample_coverage: glSampleCoverage, likewise.
//   alpha_to_coverage: GL_SAMPLE_ALPHA_TO_COVERAGE: after shading, sample s stays covered
//     where colour 0's alpha exceeds s / samples.
//   min_sample_shading: glMinSampleShading with GL_SAMPLE_SHADING enabled (0: disabled).
//     Where it times the sample count exceeds 1, the shader runs once per covered sample,
//     every varying interpolated at its sample (as llvmpipe shades: at every sample).
struct MultisampleState {
  std::optional<uint32_t> sample_mask;
  std::optional<SampleCoverage> sample_coverage;
  bool alpha_to_coverage = false;
  float min_sample_shading = 0.0f;  // 0 to 1
};

// GL_PRIMITIVE_RESTART_FIXED_INDEX, and GL_PRIMITIVE_RESTART with glPrimitiveRestartIndex.
// In an indexed draw, an element whose index equals the restart index is no vertex: the
// primitive being assembled ends before it, and assembly starts afresh after it (a strip's
// next triangle takes the three elements that follow). gl_PrimitiveID goes on counting
// across restarts. The index is compared before DrawInput::base_vertex is added. The
// fixed index (0xFFFF for 16-bit indices, 0xFFFFFFFF for 32-bit ones) takes precedence
// over `index`, as in GL; draws without indices never restart (as llvmpipe draws them).
struct PrimitiveRestart {
  bool fixed_index = false;
  std::optional<uint32_t> index;  // GL_PRIMITIVE_RESTART enabled with this index
};

// A run-time change of one varying's interpolation qualifier, so a user can flip a
// varying between smooth, noperspective and flat without recompiling the shader.
struct QualifierOverride {
  uint32_t varying = 0;  // index into the shader's `varyings` declaration
  Qualifier qualifier = Qualifier::Smooth;
};

struct PipelineState {
  Topology topology = Topology::TriangleList;
  ProvokingVertex provoking_vertex = ProvokingVertex::Last;
  PrimitiveRestart primitive_restart;
  Viewport viewport;
  DepthRange depth_range;
  std::optional<ScissorRect> scissor;
  RasterizerState rasterizer;
  MultisampleState multisample;
  DepthState depth;
  BlendState blend;
  ColorMask color_mask;
  std::vector<QualifierOverride> qualifier_overrides;
};

// GL's blend equation (glBlendFuncSeparate, glBlendEquationSeparate): fragment colour
// `source` over `destination`.
glm::vec4 blend_colors(const BlendState& blend, const glm::vec4& source,
                       const glm::vec4& destination);

// glDepthFunc's test of a fragment's depth `incoming` against the stored depth.
bool depth_test_passes(CompareFunc func, float incoming, float stored);

// glColorMask: the channels `mask` enables, from `value` into `destination`.
inline void write_color_masked(const ColorMask& mask, const glm::vec4& value,
                               glm::vec4& destination) {
  if (mask.r) destination.r = value.r;
  if (mask.g) destination.g = value.g;
  if (mask.b) destination.b = value.b;
  if (mask.a) destination.a = value.a;
}

// The pixels a draw may write: its viewport (its size resolved: GL's default of the
// framebuffer's size already applied), the scissor where it has one, and the framebuffer,
// intersected. Empty where they do not meet.
PixelRect draw_pixel_rect(const Viewport& viewport, const std::optional<ScissorRect>& scissor,
                          uint32_t framebuffer_width, uint32_t framebuffer_height);

}  // namespace shadelab

SHADELAB_API_END
