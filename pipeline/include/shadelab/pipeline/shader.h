// How a shader is written: a plain, stateless C++ struct that the pipeline instantiates
// its loops for, so there is no virtual call per vertex or per fragment.
//
//   struct MyShader {
//     struct Uniforms { glm::mat4 mvp; };
//     static constexpr std::array varyings{Varying{"color", 3, Qualifier::Smooth}};
//     static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out);
//     static void fragment(const Fragment<3>& in, const Uniforms& u, FragmentOutput& out);
//   };
//
// Optional members: `static constexpr bool discards` and `writes_depth` (both false when
// absent; either one turns early depth testing off, as in GL), `color_outputs` (1 when
// absent). A shader that wants SIMD speed, or derivatives of arbitrary expressions, defines
// `fragment_batch(const FragmentBatch<N>&, const Uniforms&, BatchOutput&)` instead of
// `fragment` and evaluates a batch of 2x2 quads in lockstep, one value per lane. Likewise
// `vertex_batch(const VertexBatch&, const Uniforms&, VertexBatchOutput<N>&)` instead of
// `vertex` shades kVertexBatchSize vertices in lockstep.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/types.h"
#include "shadelab/pipeline/vertex_input.h"

SHADELAB_API_BEGIN

namespace shadelab {

// GL_MAX_VERTEX_ATTRIBS (GL 4.6 guarantees 16).
inline constexpr uint32_t kMaxVertexAttributes = 16;
// GL_MAX_VERTEX_OUTPUT_COMPONENTS (GL 4.6 guarantees 64): the varying floats per vertex.
// Bounds the per-vertex storage of the clipper, which works on the stack.
inline constexpr uint32_t kMaxVaryingComponents = 64;

// One varying as a shader declares it: `components` consecutive floats.
struct Varying {
  const char* name;
  uint32_t components;  // 1 to 4
  Qualifier qualifier;
};

template <size_t K>
constexpr uint32_t total_components(const std::array<Varying, K>& varyings) {
  uint32_t sum = 0;
  for (const Varying& varying : varyings) sum += varying.components;
  return sum;
}

// Offset (in floats) of varying `index` within a vertex's varyings.
template <size_t K>
constexpr uint32_t component_offset(const std::array<Varying, K>& varyings, size_t index) {
  uint32_t offset = 0;
  for (size_t i = 0; i < index; ++i) offset += varyings[i].components;
  return offset;
}

// What a vertex shader reads: the attributes of one vertex. An attribute the draw does not
// supply reads as GL's current-attribute default (0, 0, 0, 1).
class VertexAttributes {
 public:
  VertexAttributes(std::span<const VertexAttribute> attributes, uint32_t vertex_id)
      : attributes_(attributes), vertex_id_(vertex_id) {}

  glm::vec4 operator[](uint32_t index) const {
    glm::vec4 value(0.0f, 0.0f, 0.0f, 1.0f);
    if (index < attributes_.size()) {
      const VertexAttribute& attribute = attributes_[index];
      const float* source = attribute.data.data() + size_t(vertex_id_) * attribute.components;
      for (uint32_t c = 0; c < attribute.components; ++c) value[c] = source[c];
    }
    return value;
  }
  // gl_VertexID: the vertex's index in the vertex buffers (the index-buffer value).
  uint32_t vertex_id() const { return vertex_id_; }

 private:
  std::span<const VertexAttribute> attributes_;
  uint32_t vertex_id_;
};

template <uint32_t N>
struct VertexOutput {
  glm::vec4 position{0.0f, 0.0f, 0.0f, 1.0f};  // gl_Position, clip space
  std::array<float, N> varyings{};

  void write(uint32_t offset, float value) { varyings[offset] = value; }
  template <int C>
  void write(uint32_t offset, const glm::vec<C, float>& value) {
    for (int c = 0; c < C; ++c) varyings[offset + c] = value[c];
  }
};

// Fragments are shaded in batches of up to kBatchQuads 2x2 quads of one draw, laid out
// for SIMD: every value is an array over the batch's lanes, lane 4 q + i being lane i of
// quad q. Each quad belongs to one triangle; a batch gathers the quads of consecutive
// triangles (a mesh's small triangles cover a quad or two each, and a batch of one quad
// would shade twelve padding lanes), and no pixel is covered by two of its quads (two quads of
// neighbouring triangles may lie at the same place, each covering its own pixels). Within a quad
// (window coordinates, y up) lane 0 is (x, y), lane 1 is (x + 1, y), lane 2 is (x, y + 1), lane 3
// is (x + 1, y + 1), with x and y even. Helper lanes (uncovered, outside the viewport, or rejected
// by early depth) are shaded like the others so derivatives exist, and are never written; lanes
// past 4 * quad_count hold copies of lane 0 and are neither counted nor written. 4 quads = 16
// lanes: one AVX-512 register, or two AVX2 ones, per value.
inline constexpr uint32_t kBatchQuads = 4;
inline constexpr uint32_t kBatchLanes = 4 * kBatchQuads;

using LaneArray = std::array<float, kBatchLanes>;

// Vertices are shaded kVertexBatchSize at a time by a shader that defines `vertex_batch`:
// as many as a fragment batch has lanes, so the same SIMD registers (and the same lane
// helpers) serve both.
inline constexpr uint32_t kVertexBatchSize = kBatchLanes;

// What a batch vertex shader reads: lane i is the vertex vertex_ids[i]. Lanes from `count`
// on repeat lane 0's vertex, so that every lane reads a vertex the draw has; what the
// shader writes for them is dropped.
struct VertexBatch {
  std::span<const VertexAttribute> attributes;
  std::array<uint32_t, kVertexBatchSize> vertex_ids;
  uint32_t count;  // 1 to kVertexBatchSize

  VertexAttributes lane(uint32_t i) const { return {attributes, vertex_ids[i]}; }
};

template <uint32_t N>
using VertexBatchOutput = std::array<VertexOutput<N>, kVertexBatchSize>;

template <uint32_t N>
struct FragmentBatch {
  alignas(64) std::array<LaneArray, N> varyings;  // varyings[component][lane]
  // gl_FragCoord: (x + 0.5, y + 0.5, z_window, 1 / w_clip).
  alignas(64) LaneArray frag_x;
  alignas(64) LaneArray frag_y;
  alignas(64) LaneArray frag_z;
  alignas(64) LaneArray frag_w;
  uint32_t quad_count;                             // 1 to kBatchQuads
  std::array<uint32_t, kBatchQuads> primitive_id;  // gl_PrimitiveID of each quad's triangle
  uint16_t front_facing_mask;  // bit l set: lane l's triangle is front-facing (gl_FrontFacing)
  uint16_t helper_mask;        // bit l set: lane l is a helper invocation

  bool front_facing(uint32_t lane) const { return (front_facing_mask >> lane) & 1u; }
  uint32_t primitive_id_of(uint32_t lane) const { return primitive_id[lane / 4]; }
};

// Fine derivatives within each lane's quad (GL_ARB_derivative_control's dFdxFine and
// dFdyFine, which is what llvmpipe computes): d/dx along the lane's row, d/dy along its
// column. Exact for a function linear in window coordinates.
constexpr float lane_dfdx(const LaneArray& values, uint32_t lane) {
  const uint32_t row = lane & ~1u;
  return values[row + 1] - values[row];
}
constexpr float lane_dfdy(const LaneArray& values, uint32_t lane) {
  const uint32_t column = lane & ~2u;
  return values[column + 2] - values[column];
}

struct BatchOutput {
  alignas(64)
      std::array<std::array<LaneArray, 4>, kMaxColorAttachments> color;  // [output][channel][lane]
  alignas(64) LaneArray depth;  // gl_FragDepth, read only when the shader writes depth
  uint16_t discard_mask = 0;    // bit l set: lane l discarded
};

// One lane of a FragmentBatch, for shaders written per fragment. Derivatives of the
// interpolated varyings and of gl_FragCoord come from the lane's quad.
template <uint32_t N>
class Fragment {
 public:
  Fragment(const FragmentBatch<N>& batch, uint32_t lane) : batch_(batch), lane_(lane) {}

  float varying(uint32_t component) const { return batch_.varyings[component][lane_]; }
  template <int C>
  glm::vec<C, float> read(uint32_t offset) const {
    glm::vec<C, float> value;
    for (int c = 0; c < C; ++c) value[c] = batch_.varyings[offset + c][lane_];
    return value;
  }
  float dFdx(uint32_t component) const { return lane_dfdx(batch_.varyings[component], lane_); }
  float dFdy(uint32_t component) const { return lane_dfdy(batch_.varyings[component], lane_); }
  float fwidth(uint32_t component) const {
    const float dx = dFdx(component), dy = dFdy(component);
    return (dx < 0 ? -dx : dx) + (dy < 0 ? -dy : dy);
  }

  glm::vec4 frag_coord() const {
    return glm::vec4(batch_.frag_x[lane_], batch_.frag_y[lane_], batch_.frag_z[lane_],
                     batch_.frag_w[lane_]);
  }
  bool front_facing() const { return batch_.front_facing(lane_); }
  uint32_t primitive_id() const { return batch_.primitive_id_of(lane_); }
  bool helper_invocation() const { return (batch_.helper_mask >> lane_) & 1u; }
  // The lane within its quad: 0 to 3.
  uint32_t lane() const { return lane_ & 3u; }

 private:
  const FragmentBatch<N>& batch_;
  uint32_t lane_;
};

struct FragmentOutput {
  std::array<glm::vec4, kMaxColorAttachments> color{};
  float depth = 0.0f;  // gl_FragDepth, read only when the shader writes depth
  bool discarded = false;
  void discard() { discarded = true; }
};

// ---- What the pipeline reads off a shader type ----

template <class S>
inline constexpr uint32_t varying_components_v = total_components(S::varyings);

template <class S>
concept PerVertexShader = requires(const VertexAttributes& in, const typename S::Uniforms& uniforms,
                                   VertexOutput<varying_components_v<S>>& out) {
  S::vertex(in, uniforms, out);
};

template <class S>
concept VertexBatchShader = requires(const VertexBatch& in, const typename S::Uniforms& uniforms,
                                     VertexBatchOutput<varying_components_v<S>>& out) {
  S::vertex_batch(in, uniforms, out);
};

template <class S>
concept PerFragmentShader = requires(const Fragment<varying_components_v<S>>& in,
                                     const typename S::Uniforms& uniforms, FragmentOutput& out) {
  S::fragment(in, uniforms, out);
};

template <class S>
concept PerBatchShader = requires(const FragmentBatch<varying_components_v<S>>& in,
                                  const typename S::Uniforms& uniforms, BatchOutput& out) {
  S::fragment_batch(in, uniforms, out);
};

template <class S>
constexpr uint32_t shader_color_outputs() {
  if constexpr (requires { S::color_outputs; }) return S::color_outputs;
  return 1;
}

template <class S>
concept HasVertexShader = PerVertexShader<S> || VertexBatchShader<S>;

template <class S>
concept HasFragmentShader = PerFragmentShader<S> || PerBatchShader<S>;

template <class S>
concept Shader = HasVertexShader<S> && HasFragmentShader<S> &&
                 (varying_components_v<S> <= kMaxVaryingComponents) &&
                 (shader_color_outputs<S>() <= kMaxColorAttachments);

// Runs S's vertex shader on the vertices add() is given: each at once with `vertex`, or
// kVertexBatchSize at a time with `vertex_batch` (the one used when a shader has both),
// flush() shading a partial batch. Each shaded vertex goes to done(vertex_id, output), in
// the order the vertices were added. The rasterizer's vertex stage and the ray caster both
// shade through it, so a vertex gets the same values on both paths.
template <class S, class Done>
class VertexShaderRunner {
 public:
  static constexpr uint32_t N = varying_components_v<S>;

  VertexShaderRunner(std::span<const VertexAttribute> attributes,
                     const typename S::Uniforms& uniforms, Done done)
      : uniforms_(uniforms), done_(std::move(done)) {
    batch_.attributes = attributes;
    batch_.count = 0;
  }

  void add(uint32_t vertex_id) {
    if constexpr (VertexBatchShader<S>) {
      batch_.vertex_ids[batch_.count++] = vertex_id;
      if (batch_.count == kVertexBatchSize) flush();
    } else {
      VertexOutput<N> out;
      S::vertex(VertexAttributes(batch_.attributes, vertex_id), uniforms_, out);
      done_(vertex_id, out);
    }
  }

  void flush() {
    if constexpr (VertexBatchShader<S>) {
      if (batch_.count == 0) return;
      for (uint32_t lane = batch_.count; lane < kVertexBatchSize; ++lane)
        batch_.vertex_ids[lane] = batch_.vertex_ids[0];
      VertexBatchOutput<N> out;
      S::vertex_batch(batch_, uniforms_, out);
      for (uint32_t lane = 0; lane < batch_.count; ++lane)
        done_(batch_.vertex_ids[lane], out[lane]);
      batch_.count = 0;
    }
  }

 private:
  const typename S::Uniforms& uniforms_;
  Done done_;
  VertexBatch batch_;
};

template <class S, class Done>
VertexShaderRunner<S, Done> vertex_shader_runner(std::span<const VertexAttribute> attributes,
                                                 const typename S::Uniforms& uniforms, Done done) {
  return {attributes, uniforms, std::move(done)};
}

template <class S>
constexpr bool shader_discards() {
  if constexpr (requires { S::discards; }) return S::discards;
  return false;
}
template <class S>
constexpr bool shader_writes_depth() {
  if constexpr (requires { S::writes_depth; }) return S::writes_depth;
  return false;
}

}  // namespace shadelab

SHADELAB_API_END
