// The vertex stage.
// Takes: the draw's vertex attributes and index buffer, the shader's uniforms.
// Produces: ShadedVertices, each vertex the draw references shaded exactly once
// (a post-transform cache as large as the draw), with its clip position and varyings,
// and, for the primitive stage, its clip code and window position.
// Guarantees: vertex shader invocations = distinct vertices referenced; an out-of-range
// index is an error naming the draw, the index position and its value.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec4.hpp>

#include "clipping.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/vertex_input.h"
#include "thread_pool.h"
#include "viewport_transform.h"

namespace shadelab {

struct ShadedVertices {
  uint32_t components = 0;          // varying floats per vertex
  uint32_t vertex_end = 0;          // one past the largest vertex id shaded
  std::vector<glm::vec4> position;  // clip-space position, by vertex id
  std::vector<float> varyings;      // by vertex id * components
  // By vertex id: clip_outcode() of the position, or kNonFiniteVertex; and the window
  // position, computed when the clip code is 0 (the vertex needs no clipping).
  std::vector<uint8_t> clip_code;
  std::vector<WindowVertex> window;
  // Which vertices the draw references: one slice of vertex_end bytes per thread that
  // marked, 1 where that thread saw the vertex in the index buffer. Each thread marks its
  // own slice: indices are in no particular order, and threads storing to one shared array
  // would fight over its cache lines (the dragon's vertex stage got slower with 2 threads).
  uint32_t mark_slices = 1;
  std::vector<uint8_t> referenced;

  bool is_referenced(uint32_t vertex) const {
    for (uint32_t slice = 0; slice < mark_slices; ++slice)
      if (referenced[size_t(slice) * vertex_end + vertex]) return true;
    return false;
  }

  const glm::vec4& position_of(uint32_t vertex) const { return position[vertex]; }
  const float* varyings_of(uint32_t vertex) const {
    return varyings.data() + size_t(vertex) * components;
  }
};

// The clip code of a vertex with a NaN or infinite clip coordinate.
inline constexpr uint8_t kNonFiniteVertex = 0x80;
static_assert(kClipPlaneCount < 8, "clip codes and kNonFiniteVertex share a byte");

// What the vertex stage needs to know of the draw to prepare vertices for setup.
struct VertexPostTransform {
  const ClipPlanes* clip_planes;
  const ViewportTransform* viewport;
};

// Vertices shaded per task: large enough to amortize scheduling, small enough to balance.
inline constexpr uint32_t kVerticesPerTask = 2048;

// Marks the vertices the draw references and sizes `shaded` for them: its indices but the
// restart index `restart` (restart_index()), each plus the base vertex. `vertex_count` is
// the number of vertices the attributes hold (or the limit on gl_VertexID when the draw
// has no attributes). Throws shadelab::Error for an index whose vertex is outside them.
void mark_referenced_vertices(ThreadPool& pool, uint64_t draw_id, const DrawInput& input,
                              std::optional<uint32_t> restart, uint32_t vertex_count,
                              uint32_t components, ShadedVertices& shaded);

// Throws the Error mark_referenced_vertices would for an index out of range, marking
// nothing (a multi-draw checks every draw's indices before the first is drawn).
void check_vertex_indices(ThreadPool& pool, uint64_t draw_id, const DrawInput& input,
                          std::optional<uint32_t> restart, uint32_t vertex_count);

// Runs the kernel's vertex shader on every referenced vertex of instance `instance` (of
// draw `draw_index` of a multi-draw), kVertexBatchSize at a time, then classifies each
// position against the clip planes and, when inside them, transforms it to the window;
// returns the number of invocations.
uint64_t shade_vertices(ThreadPool& pool, const DrawInput& input, uint32_t instance,
                        uint32_t draw_index, const ShaderKernel& kernel, const void* uniforms,
                        const VertexPostTransform& post, ShadedVertices& shaded);

}  // namespace shadelab
