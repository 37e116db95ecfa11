// What a draw reads: vertex attributes (float, 1-4 components each, tightly packed) and
// an optional u16/u32 index buffer. The pipeline only borrows these spans for the draw.
#pragma once

#include <cstdint>
#include <span>
#include <variant>
#include <vector>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// One vertex attribute: `components` floats per element, element i at data[i * components].
// The element of vertex v is v; with a divisor (glVertexAttribDivisor), the attribute is
// per instance instead: instance n reads element base_instance + n / divisor.
struct VertexAttribute {
  std::span<const float> data;
  uint32_t components = 4;  // 1 to 4; the missing components read as GL fills them (0, 0, 0, 1)
  uint32_t divisor = 0;     // 0: per vertex
};

using IndexBuffer =
    std::variant<std::monostate, std::span<const uint16_t>, std::span<const uint32_t>>;

// The inputs of one draw call: glDrawArrays(first, count) when `indices` is empty,
// glDrawElementsBaseVertex(count, first index, base_vertex) when it holds indices.
struct DrawInput {
  std::span<const VertexAttribute> attributes;
  IndexBuffer indices;
  uint32_t first = 0;  // first vertex (non-indexed) or first index (indexed)
  uint32_t count = 0;  // vertices (non-indexed) or indices (indexed) to draw
  // Indexed draws only: added to every index (after the primitive-restart comparison) to
  // give the vertex id; every sum must name a vertex the attributes hold.
  int32_t base_vertex = 0;
  // glDraw*InstancedBaseInstance: the draw is drawn instance_count times, instance n with
  // gl_InstanceID n, each instance's primitives after the last one's, gl_PrimitiveID
  // counting from 0 in each; the instanced attributes start at element base_instance.
  uint32_t instance_count = 1;
  uint32_t base_instance = 0;
};

// glDrawElements(GL_..., indices.size(), GL_UNSIGNED_INT, 0) over `attributes`: the
// whole index buffer. The result borrows both spans.
inline DrawInput indexed_draw(std::span<const VertexAttribute> attributes,
                              std::span<const uint32_t> indices) {
  return DrawInput{attributes, indices, 0, uint32_t(indices.size())};
}

}  // namespace shadelab

SHADELAB_API_END
