// How a shader is written in C++: a plain, stateless struct, which shader_kernel<S>() turns
// into the pipeline's ShaderKernel (kernel.h) by instantiating the shader's own loops, so
// there is no virtual call per vertex or per fragment.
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
// absent), and the multisample ones, false when absent: `sample_shading` (the shader reads
// gl_SampleID or gl_SamplePosition, so it runs per sample), `writes_sample_mask`
// (gl_SampleMask) and `interpolates_at` (it calls interpolate_at_*). A shader that wants SIMD
// speed, or derivatives of arbitrary expressions, defines `fragment_batch(const FragmentBatch<N>&,
// const Uniforms&, BatchOutput&)` instead of `fragment` and evaluates a batch of 2x2 quads in
// lockstep, one value per lane. Likewise `vertex_batch(const VertexBatch&, const Uniforms&,
// VertexBatchOutput<N>&)` instead of `vertex` shades kVertexBatchSize vertices in lockstep.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/types.h"

SHADELAB_API_BEGIN

namespace shadelab {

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

template <uint32_t N>
using VertexBatchOutput = std::array<VertexOutput<N>, kVertexBatchSize>;

// What a batch fragment shader reads: the batch's lanes (kernel.h has their layout) with
// every varying interpolated.
template <uint32_t N>
struct FragmentBatch {
  alignas(64) std::array<LaneArray, N> varyings;  // varyings[component][lane]
  // gl_FragCoord: (x + 0.5, y + 0.5, z_window, 1 / w_clip); shaded per sample, x and y are
  // the sample's position and z and 1 / w are the sample's.
  alignas(64) LaneArray frag_x;
  alignas(64) LaneArray frag_y;
  alignas(64) LaneArray frag_z;
  alignas(64) LaneArray frag_w;
  uint32_t quad_count;                             // 1 to kBatchQuads
  std::array<uint32_t, kBatchQuads> primitive_id;  // gl_PrimitiveID of each quad's triangle
  uint16_t front_facing_mask;  // bit l set: lane l's triangle is front-facing (gl_FrontFacing)
  uint16_t helper_mask;        // bit l set: lane l is a helper invocation
  const FragmentKernelInput* input;  // what the batch was filled from (interpolate_at_*)

  bool front_facing(uint32_t lane) const { return (front_facing_mask >> lane) & 1u; }
  uint32_t primitive_id_of(uint32_t lane) const { return primitive_id[lane / 4]; }

  // gl_SampleID: the sample the batch is shaded for, or -1 where it is shaded per pixel.
  int32_t sample_id() const { return input->sample_id; }
  // gl_SamplePosition: that sample's place in its pixel; the centre when shaded per pixel.
  SamplePosition sample_position() const {
    return input->sample_id < 0 ? SamplePosition{0.5f, 0.5f}
                                : input->sample_positions[input->sample_id];
  }
  // gl_SampleMaskIn[0]: the lane's covered samples (after the sample mask); shaded per
  // sample, the lane's sample alone.
  uint32_t sample_mask_in(uint32_t lane) const { return (*input->sample_mask_in)[lane]; }

  // interpolateAtOffset: component c of lane `lane` at `offset` pixels from its pixel's
  // centre, evaluated from the triangle's barycentric planes, in float.
  float interpolate_at_offset(uint32_t c, uint32_t lane, float dx, float dy) const {
    const std::array<float, 9>& plane = *input->plane[lane / 4];
    std::array<float, 3> b;
    for (uint32_t i = 0; i < 3; ++i)
      b[i] = (*input->at_centre[i])[lane] + plane[2 * i] * dx + plane[2 * i + 1] * dy;
    return value_at(c, lane, b);
  }
  // interpolateAtSample: component c at sample `sample` of the lane's pixel, exactly as
  // a `sample` varying is. A sample the framebuffer does not have is an Error (GL leaves
  // the position undefined).
  float interpolate_at_sample(uint32_t c, uint32_t lane, int32_t sample) const {
    if (sample < 0 || uint32_t(sample) >= input->sample_count)
      throw Error("interpolateAtSample: sample " + std::to_string(sample) + " of a " +
                  std::to_string(input->sample_count) + "-sample framebuffer (samples are 0 to " +
                  std::to_string(input->sample_count - 1) + ")");
    const auto at = [&](uint32_t i) { return (*input->at_sample[3 * size_t(sample) + i])[lane]; };
    return value_at(c, lane, {at(0), at(1), at(2)});
  }
  // interpolateAtCentroid: component c at the lane's centroid, exactly as a `centroid`
  // varying is.
  float interpolate_at_centroid(uint32_t c, uint32_t lane) const {
    const InterpolationMode mode = input->modes[c];
    const float* data = input->interpolation[lane / 4];
    if (mode == InterpolationMode::Flat) return data[c];
    const auto& weights =
        input->weights[size_t(is_noperspective(mode) ? InterpolationMode::NoPerspectiveCentroid
                                                     : InterpolationMode::SmoothCentroid)];
    return data[c] + (*weights[0])[lane] * data[N + c] + (*weights[1])[lane] * data[2 * N + c];
  }

 private:
  // Component c from screen-space barycentrics b: as the library interpolates at a
  // centroid or a sample, operation for operation, so that the two agree bit for bit.
  float value_at(uint32_t c, uint32_t lane, const std::array<float, 3>& b) const {
    const InterpolationMode mode = input->modes[c];
    const float* data = input->interpolation[lane / 4];
    if (mode == InterpolationMode::Flat) return data[c];
    if (is_noperspective(mode)) return data[c] + b[1] * data[N + c] + b[2] * data[2 * N + c];
    const std::array<float, 9>& plane = *input->plane[lane / 4];
    const float q0 = b[0] * plane[6], q1 = b[1] * plane[7], q2 = b[2] * plane[8];
    const float normalize = 1.0f / (q0 + q1 + q2);
    return data[c] + (q1 * normalize) * data[N + c] + (q2 * normalize) * data[2 * N + c];
  }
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

  // The multisample built-ins and interpolation functions (FragmentBatch has them all).
  int32_t sample_id() const { return batch_.sample_id(); }
  SamplePosition sample_position() const { return batch_.sample_position(); }
  uint32_t sample_mask_in() const { return batch_.sample_mask_in(lane_); }
  float interpolate_at_offset(uint32_t component, float dx, float dy) const {
    return batch_.interpolate_at_offset(component, lane_, dx, dy);
  }
  float interpolate_at_sample(uint32_t component, int32_t sample) const {
    return batch_.interpolate_at_sample(component, lane_, sample);
  }
  float interpolate_at_centroid(uint32_t component) const {
    return batch_.interpolate_at_centroid(component, lane_);
  }
  // The lane within its quad: 0 to 3.
  uint32_t lane() const { return lane_ & 3u; }

 private:
  const FragmentBatch<N>& batch_;
  uint32_t lane_;
};

struct FragmentOutput {
  std::array<glm::vec4, kMaxColorAttachments> color{};
  float depth = 0.0f;          // gl_FragDepth, read only when the shader writes depth
  uint32_t sample_mask = ~0u;  // gl_SampleMask[0], read only when the shader writes it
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
constexpr bool shader_discards() {
  if constexpr (requires { S::discards; }) return S::discards;
  return false;
}
template <class S>
constexpr bool shader_writes_depth() {
  if constexpr (requires { S::writes_depth; }) return S::writes_depth;
  return false;
}

template <class S>
constexpr bool shader_sample_shading() {
  if constexpr (requires { S::sample_shading; }) return S::sample_shading;
  return false;
}
template <class S>
constexpr bool shader_writes_sample_mask() {
  if constexpr (requires { S::writes_sample_mask; }) return S::writes_sample_mask;
  return false;
}
template <class S>
constexpr bool shader_interpolates_at() {
  if constexpr (requires { S::interpolates_at; }) return S::interpolates_at;
  return false;
}

template <class S>
concept HasVertexShader = PerVertexShader<S> || VertexBatchShader<S>;

template <class S>
concept HasFragmentShader = PerFragmentShader<S> || PerBatchShader<S>;

template <class S>
concept Shader = HasVertexShader<S> && HasFragmentShader<S> &&
                 std::is_trivially_copyable_v<typename S::Uniforms> &&
                 (varying_components_v<S> <= kMaxVaryingComponents) &&
                 (shader_color_outputs<S>() >= 1) &&
                 (shader_color_outputs<S>() <= kMaxColorAttachments);

// ---- The kernel of a shader type ----

// Hidden in every shared object that instantiates them: a plugin's kernel of a shader type
// the library also instantiates must be the plugin's own code, compiled with its flags,
// not bound to the library's copy.
#pragma GCC visibility push(hidden)

namespace kernel_detail {

// The interpolation FragmentKernelInput describes, for N components. A batch of one
// triangle reads the triangle's data once, as scalars the compiler broadcasts; a batch of
// several spreads each quad's data over its four lanes. Inlined into the kernel, where the
// batch it fills is a local the weights cannot alias, so the loops vectorize.
template <uint32_t N, bool kOneTriangle>
[[gnu::always_inline]] inline void interpolate(const FragmentKernelInput& in,
                                               std::array<LaneArray, N>& out) {
  for (uint32_t c = 0; c < N; ++c) {
    LaneArray& value = out[c];
    const InterpolationMode mode = in.modes[c];
    const LaneArray& w1 = *in.weights[size_t(mode)][0];
    const LaneArray& w2 = *in.weights[size_t(mode)][1];
    if constexpr (kOneTriangle) {
      const float* f0 = in.interpolation[0];
      if (mode == InterpolationMode::Flat) {
        value.fill(f0[c]);
        continue;
      }
      // Read once: `value` could alias the data as far as the compiler knows.
      const float base = f0[c], step1 = f0[N + c], step2 = f0[2 * N + c];
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
        value[lane] = base + w1[lane] * step1 + w2[lane] * step2;
    } else {
      // A flat component needs only f0, and is done before d1 and d2 are read: read ahead
      // of that test, GCC loads them as scalars and spreads each with a shuffle; read
      // after it, each is a broadcast load (docs/benchmarks.md measured the difference).
      alignas(64) LaneArray f0, d1, d2;
      for (uint32_t quad = 0; quad < kBatchQuads; ++quad)
        for (uint32_t i = 0; i < 4; ++i) f0[4 * quad + i] = in.interpolation[quad][c];
      if (mode == InterpolationMode::Flat) {
        value = f0;
        continue;
      }
      for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
        const float* data = in.interpolation[quad];
        for (uint32_t i = 0; i < 4; ++i) {
          d1[4 * quad + i] = data[N + c];
          d2[4 * quad + i] = data[2 * N + c];
        }
      }
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
        value[lane] = f0[lane] + w1[lane] * d1[lane] + w2[lane] * d2[lane];
    }
  }
}

// The shader's FragmentBatch: gl_FragCoord from the quads' places, the rest as given, the
// varyings interpolated or copied.
template <uint32_t N>
[[gnu::always_inline]] inline void fill_batch(const FragmentKernelInput& in,
                                              FragmentBatch<N>& batch) {
  const SamplePosition at =
      in.sample_id < 0 ? SamplePosition{0.5f, 0.5f} : in.sample_positions[in.sample_id];
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    for (uint32_t i = 0; i < 4; ++i) {
      batch.frag_x[4 * quad + i] = float(in.quad_x[quad] + int32_t(i & 1)) + at.x;
      batch.frag_y[4 * quad + i] = float(in.quad_y[quad] + int32_t(i >> 1)) + at.y;
    }
  }
  batch.frag_z = *in.frag_z;
  batch.frag_w = *in.frag_w;
  batch.quad_count = in.quad_count;
  batch.primitive_id = in.primitive_id;
  batch.front_facing_mask = in.front_facing_mask;
  batch.helper_mask = in.helper_mask;
  batch.input = &in;
  if constexpr (N > 0) {
    if (in.varyings)
      std::copy(in.varyings, in.varyings + N, batch.varyings.begin());
    else if (in.one_triangle)
      interpolate<N, true>(in, batch.varyings);
    else
      interpolate<N, false>(in, batch.varyings);
    if (in.varyings_out) [[unlikely]]
      std::copy(batch.varyings.begin(), batch.varyings.end(), in.varyings_out);
  }
}

template <Shader S>
void shade_vertices(const void* uniforms, const VertexBatch& in, const VertexKernelOutput& out) {
  constexpr uint32_t N = varying_components_v<S>;
  const auto& u = *static_cast<const typename S::Uniforms*>(uniforms);
  const auto store = [&](uint32_t vertex, const VertexOutput<N>& result) {
    out.position[vertex] = result.position;
    if constexpr (N > 0)
      std::copy(result.varyings.begin(), result.varyings.end(), out.varyings + size_t(vertex) * N);
  };
  if constexpr (VertexBatchShader<S>) {
    VertexBatchOutput<N> results;
    S::vertex_batch(in, u, results);
    for (uint32_t lane = 0; lane < in.count; ++lane) store(in.vertex_ids[lane], results[lane]);
  } else {
    for (uint32_t lane = 0; lane < in.count; ++lane) {
      VertexOutput<N> result;
      S::vertex(in.lane(lane), u, result);
      store(in.vertex_ids[lane], result);
    }
  }
}

template <Shader S>
void shade_fragments(const void* uniforms, const FragmentKernelInput& in, BatchOutput& out) {
  constexpr uint32_t N = varying_components_v<S>;
  const auto& u = *static_cast<const typename S::Uniforms*>(uniforms);
  FragmentBatch<N> batch;
  fill_batch(in, batch);
  if constexpr (PerBatchShader<S>) {
    S::fragment_batch(batch, u, out);
  } else {
    constexpr uint32_t outputs = shader_color_outputs<S>();
    // Read first: as far as the compiler knows, a store to `out` could change `in`.
    const uint32_t lanes = 4 * in.quad_count;
    for (uint32_t lane = 0; lane < lanes; ++lane) {
      FragmentOutput lane_out;
      S::fragment(Fragment<N>(batch, lane), u, lane_out);
      for (uint32_t k = 0; k < outputs; ++k)
        for (int channel = 0; channel < 4; ++channel)
          out.color[k][channel][lane] = lane_out.color[k][channel];
      out.depth[lane] = lane_out.depth;
      out.sample_mask[lane] = lane_out.sample_mask;
      if (lane_out.discarded) out.discard_mask |= uint16_t(1u << lane);
    }
  }
}

}  // namespace kernel_detail

// The kernel of shader type S: its vertex and fragment loops, instantiated here.
template <Shader S>
inline constexpr ShaderKernel kShaderKernel{
    .abi_version = kKernelAbiVersion,
    .varyings = S::varyings.data(),
    .varying_count = uint32_t(S::varyings.size()),
    .components = varying_components_v<S>,
    .color_outputs = shader_color_outputs<S>(),
    .discards = shader_discards<S>(),
    .writes_depth = shader_writes_depth<S>(),
    .sample_shading = shader_sample_shading<S>(),
    .writes_sample_mask = shader_writes_sample_mask<S>(),
    .interpolates_at = shader_interpolates_at<S>(),
    .uniforms_size = sizeof(typename S::Uniforms),
    .shade_vertices = &kernel_detail::shade_vertices<S>,
    .shade_fragments = &kernel_detail::shade_fragments<S>,
};

template <Shader S>
constexpr const ShaderKernel& shader_kernel() {
  return kShaderKernel<S>;
}

#pragma GCC visibility pop

}  // namespace shadelab

SHADELAB_API_END
