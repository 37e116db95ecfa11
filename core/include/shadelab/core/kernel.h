// The shader kernel: the one boundary between the pipeline and a shader. Everything the
// pipeline runs per shader goes through it: shading a batch of vertices, and interpolating
// and shading one batch of 2x2 quads; with it, a runtime description of the shader
// (varyings and their qualifiers, whether it discards or writes depth, its colour outputs,
// the size of its uniforms). Setup, binning, the tile walk, coverage, depth, blending, the
// writes, statistics and tracing are compiled once, in the library, and call a kernel
// through two function pointers per batch.
//
// A C++ shader struct becomes a kernel with shader_kernel<S>() (shader.h), which
// instantiates the shader's own loops, so the shader is still inlined into them; a plugin
// hands kernels across its C entry point (scene/plugin.h). Every type here is standard
// layout, passed by pointer, and versioned by kKernelAbiVersion.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <type_traits>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/core/types.h"
#include "shadelab/core/vertex_input.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Bumped with every change to a layout or a signature in this file (2: weights per
// interpolation mode, for centroid; 3: sample shading, interpolateAt*, gl_SampleMask;
// 4: instanced draws and multi-draws, gl_InstanceID and gl_DrawID).
inline constexpr uint32_t kKernelAbiVersion = 4;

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

// Fragments are shaded in batches of up to kBatchQuads 2x2 quads of one draw, laid out
// for SIMD: every value is an array over the batch's lanes, lane 4 q + i being lane i of
// quad q. Each quad belongs to one triangle; a batch gathers the quads of consecutive
// triangles (a mesh's small triangles cover a quad or two each, and a batch of one quad
// would shade twelve padding lanes), and no pixel is covered by two of its quads. Within a
// quad (window coordinates, y up) lane 0 is (x, y), lane 1 is (x + 1, y), lane 2 is
// (x, y + 1), lane 3 is (x + 1, y + 1), with x and y even. Helper lanes (uncovered, outside
// the viewport, or rejected by early depth) are shaded like the others so derivatives
// exist, and are never written; lanes past 4 * quad_count hold copies of quad 0 and are
// neither counted nor written. 4 quads = 16 lanes: one AVX-512 register, or two AVX2 ones.
inline constexpr uint32_t kBatchQuads = 4;
inline constexpr uint32_t kBatchLanes = 4 * kBatchQuads;

using LaneArray = std::array<float, kBatchLanes>;

// Vertices are shaded kVertexBatchSize at a time: as many as a fragment batch has lanes, so
// the same SIMD registers (and the same lane helpers) serve both.
inline constexpr uint32_t kVertexBatchSize = kBatchLanes;

// What a vertex shader reads: the attributes of one vertex of one instance. An attribute
// the draw does not supply reads as GL's current-attribute default (0, 0, 0, 1); an
// instanced one (VertexAttribute::divisor > 0) is read at element
// base_instance + instance_id / divisor, as GL fetches it.
class VertexAttributes {
 public:
  VertexAttributes(std::span<const VertexAttribute> attributes, uint32_t vertex_id,
                   uint32_t instance_id = 0, uint32_t base_instance = 0, uint32_t draw_index = 0)
      : attributes_(attributes),
        vertex_id_(vertex_id),
        instance_id_(instance_id),
        base_instance_(base_instance),
        draw_index_(draw_index) {}

  glm::vec4 operator[](uint32_t index) const {
    glm::vec4 value(0.0f, 0.0f, 0.0f, 1.0f);
    if (index < attributes_.size()) {
      const VertexAttribute& attribute = attributes_[index];
      const size_t element = attribute.divisor == 0
                                 ? size_t(vertex_id_)
                                 : size_t(base_instance_) + instance_id_ / attribute.divisor;
      const float* source = attribute.data.data() + element * attribute.components;
      for (uint32_t c = 0; c < attribute.components; ++c) value[c] = source[c];
    }
    return value;
  }
  // gl_VertexID: the vertex's index in the vertex buffers (the index-buffer value, plus the
  // base vertex).
  uint32_t vertex_id() const { return vertex_id_; }
  // gl_InstanceID: the instance, from 0 (the base instance is not added, as in GL).
  uint32_t instance_id() const { return instance_id_; }
  // gl_DrawID: the draw's place in its multi-draw's list (0 for a single draw).
  uint32_t draw_index() const { return draw_index_; }

 private:
  std::span<const VertexAttribute> attributes_;
  uint32_t vertex_id_;
  uint32_t instance_id_;
  uint32_t base_instance_;
  uint32_t draw_index_;
};

// What a vertex kernel reads: lane i is the vertex vertex_ids[i] of instance instance_id.
// Lanes from `count` on repeat lane 0's vertex, so that every lane reads a vertex the draw
// has; nothing is written for them.
struct VertexBatch {
  std::span<const VertexAttribute> attributes;
  std::array<uint32_t, kVertexBatchSize> vertex_ids;
  uint32_t count;              // 1 to kVertexBatchSize
  uint32_t instance_id = 0;    // gl_InstanceID
  uint32_t base_instance = 0;  // DrawInput::base_instance, for the instanced attributes
  uint32_t draw_index = 0;     // gl_DrawID

  VertexAttributes lane(uint32_t i) const {
    return {attributes, vertex_ids[i], instance_id, base_instance, draw_index};
  }
};

// Where a vertex kernel writes lane i's results: position[vertex_ids[i]] (gl_Position, clip
// space) and the shader's varying components from varyings + vertex_ids[i] * components.
struct VertexKernelOutput {
  glm::vec4* position;
  float* varyings;
};

// How each varying component interpolates, decided at setup from the shader's qualifiers
// and the draw's overrides: with which of FragmentKernelInput's weights.
enum class InterpolationMode : uint8_t {
  Smooth = 0,
  NoPerspective = 1,
  Flat = 2,
  SmoothCentroid = 3,
  NoPerspectiveCentroid = 4,
  SmoothSample = 5,
  NoPerspectiveSample = 6,
};
inline constexpr size_t kInterpolationModes = 7;

constexpr bool is_noperspective(InterpolationMode mode) {
  return mode == InterpolationMode::NoPerspective ||
         mode == InterpolationMode::NoPerspectiveCentroid ||
         mode == InterpolationMode::NoPerspectiveSample;
}

// gl_SampleMaskIn of every lane of a single-sample framebuffer: its one sample.
inline constexpr std::array<uint32_t, kBatchLanes> kSingleSampleMaskIn = [] {
  std::array<uint32_t, kBatchLanes> mask{};
  mask.fill(1u);
  return mask;
}();

// What a fragment kernel reads for one batch. The fixed-function part (coverage,
// barycentrics, depth, the perspective weights) is the library's; interpolating the
// varyings is the kernel's, so that it runs in the shader's own loops, specialised for its
// component count. The varyings come one of two ways:
//   - interpolated (`varyings` null): component c of a lane is
//       f0[c] + w1 * d1[c] + w2 * d2[c],
//     with (f0, d1 = f1 - f0, d2 = f2 - f0) the lane's quad's triangle's data at
//     interpolation[quad] (`components` floats each, one after the other) and (w1, w2)
//     weights[modes[c]]: perspective or screen-space barycentrics at the pixel's centre
//     (Smooth, NoPerspective), at its centroid (the centroid modes) or at the sample the
//     batch is shaded for (the sample modes, and under minimum sample shading all of
//     them); a Flat component is f0[c] (setup stores the provoking vertex's value there);
//   - given per lane (`varyings` not null: varyings[c][lane]), as the ray cast computes
//     them.
// Quads past quad_count repeat quad 0's data, so every array can be read in full.
struct FragmentKernelInput {
  uint32_t quad_count = 0;
  std::array<int32_t, kBatchQuads> quad_x{}, quad_y{};  // each quad's lane 0, window pixels
  std::array<uint32_t, kBatchQuads> primitive_id{};     // gl_PrimitiveID of each quad's triangle
  uint16_t front_facing_mask = 0;                       // bit l: lane l's triangle is front-facing
  uint16_t helper_mask = 0;                             // bit l: lane l is a helper invocation
  const LaneArray* frag_z = nullptr;                    // gl_FragCoord.z per lane
  const LaneArray* frag_w = nullptr;                    // gl_FragCoord.w (the interpolated 1 / w)

  std::array<const float*, kBatchQuads> interpolation{};
  bool one_triangle = false;  // every quad is the same triangle's: its data is read once
  const InterpolationMode* modes = nullptr;  // per component
  // w1, w2 of each mode's components; Flat's are any valid arrays, never read.
  std::array<std::array<const LaneArray*, 2>, kInterpolationModes> weights{};

  const LaneArray* varyings = nullptr;  // per component: the values given per lane, or null
  LaneArray* varyings_out = nullptr;    // when not null, the lanes' varyings are copied here

  // Multisampling. A batch shaded per sample is shaded for one sample of every lane
  // (gl_SampleID); otherwise sample_id is -1 and the batch is shaded per pixel.
  uint32_t sample_count = 1;
  int32_t sample_id = -1;
  const SamplePosition* sample_positions = nullptr;  // sample_count of them (one: the centre)
  // gl_SampleMaskIn per lane.
  const std::array<uint32_t, kBatchLanes>* sample_mask_in = &kSingleSampleMaskIn;
  // interpolateAt*, where the kernel says it calls them (ShaderKernel::interpolates_at;
  // null otherwise): the screen-space barycentrics b0, b1, b2 at the pixel's centre and at
  // each sample (exact, from the edge values: at_sample[3 * s + i]), and each quad's
  // triangle's gradients (db0/dx, db0/dy, db1/dx, db1/dy, db2/dx, db2/dy per pixel) and
  // 1 / w at its vertices, for an offset from the centre.
  std::array<const LaneArray*, 3> at_centre{};
  std::array<const LaneArray*, 3 * kMaxSamples> at_sample{};
  std::array<const std::array<float, 9>*, kBatchQuads> plane{};
};

// What a fragment kernel writes.
struct BatchOutput {
  alignas(64)
      std::array<std::array<LaneArray, 4>, kMaxColorAttachments> color;  // [output][channel][lane]
  alignas(64) LaneArray depth;  // gl_FragDepth, read only when the shader writes depth
  uint16_t discard_mask = 0;    // bit l set: lane l discarded
  // gl_SampleMask per lane, read only when the shader writes it: bit s clear removes sample s.
  std::array<uint32_t, kBatchLanes> sample_mask;
};

using VertexKernel = void (*)(const void* uniforms, const VertexBatch& in,
                              const VertexKernelOutput& out);
using FragmentKernel = void (*)(const void* uniforms, const FragmentKernelInput& in,
                                BatchOutput& out);

struct ShaderKernel {
  uint32_t abi_version = kKernelAbiVersion;
  const Varying* varyings = nullptr;
  uint32_t varying_count = 0;
  uint32_t components = 0;     // the varyings' floats per vertex, together
  uint32_t color_outputs = 1;  // 1 to kMaxColorAttachments
  bool discards = false;       // either one turns early depth testing off, as in GL
  bool writes_depth = false;
  bool sample_shading = false;      // reads gl_SampleID or gl_SamplePosition: runs per sample
  bool writes_sample_mask = false;  // writes gl_SampleMask
  bool interpolates_at = false;     // calls interpolateAtCentroid, -Sample or -Offset
  size_t uniforms_size = 0;         // sizeof the uniforms the kernel reads (checked by every draw)
  VertexKernel shade_vertices = nullptr;
  FragmentKernel shade_fragments = nullptr;

  std::span<const Varying> varying_list() const { return {varyings, varying_count}; }
};

// A draw's uniforms as the kernel receives them: a pointer and the size it points to.
struct UniformBlock {
  const void* data = nullptr;
  size_t size = 0;

  template <class T>
  static UniformBlock of(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>, "uniforms are plain data");
    return {&value, sizeof(T)};
  }
};

// Runs `kernel` on the `batch.count` vertices of `batch`, after filling its lanes past
// count with lane 0's vertex.
inline void shade_vertex_batch(const ShaderKernel& kernel, const void* uniforms, VertexBatch& batch,
                               const VertexKernelOutput& out) {
  for (uint32_t lane = batch.count; lane < kVertexBatchSize; ++lane)
    batch.vertex_ids[lane] = batch.vertex_ids[0];
  kernel.shade_vertices(uniforms, batch, out);
}

// Why `kernel` cannot be drawn, or nothing when it can: an ABI version other than this
// library's, missing entry points, or a description out of GL's limits or at odds with
// itself (a varying without a name, of 0 or more than 4 components or of no GLSL qualifier,
// more than kMaxVaryingComponents components in all, `components` not their sum, colour
// outputs outside 1 to kMaxColorAttachments). Every draw asks it.
std::optional<std::string> kernel_problem(const ShaderKernel& kernel);

static_assert(std::is_standard_layout_v<ShaderKernel> && std::is_standard_layout_v<Varying> &&
                  std::is_standard_layout_v<VertexBatch> &&
                  std::is_standard_layout_v<FragmentKernelInput> &&
                  std::is_standard_layout_v<BatchOutput> &&
                  std::is_standard_layout_v<VertexKernelOutput>,
              "the kernel's types cross a plugin's C entry point");

}  // namespace shadelab

SHADELAB_API_END
