// Primitive assembly: turns the draw's element sequence into triangles (the adjacency
// topologies' adjacent elements are skipped).
// Takes: a topology, the provoking-vertex convention and a primitive number.
// Produces: the primitive's three element positions in the winding order that decides its
// facing, and which of the three is provoking.
// Guarantees: the table of docs/gl-rules.md (glProvokingVertex) for every topology; strip
// triangles with odd numbers have their winding reversed (Vulkan's p_i = {v_i,
// v_(i+1+i%2), v_(i+2-i%2)}) while the provoking vertex stays the one the table names.
// The provoking vertex is decided here, once; later stages only carry it.
#pragma once

#include <array>
#include <cstdint>

#include "shadelab/core/types.h"

namespace shadelab {

struct AssembledTriangle {
  std::array<uint32_t, 3> element;  // positions in the draw's element sequence (0-based)
  uint32_t provoking;               // which of `element` is the provoking vertex: 0, 1 or 2
};

// Triangles a draw of `element_count` elements makes. Leftover elements of a list that do
// not make a whole triangle are ignored, as GL ignores them.
constexpr uint32_t primitive_count(Topology topology, uint32_t element_count) {
  switch (topology) {
    case Topology::TriangleList:
      return element_count / 3;
    case Topology::TriangleStrip:
    case Topology::TriangleFan:
      return element_count >= 3 ? element_count - 2 : 0;
    case Topology::TrianglesAdjacency:
      return element_count / 6;
    case Topology::TriangleStripAdjacency:
      return element_count >= 6 ? (element_count - 4) / 2 : 0;
  }
  return 0;
}

// Triangle `primitive` (gl_PrimitiveID, 0-based) of the draw.
constexpr AssembledTriangle assemble_triangle(Topology topology, ProvokingVertex convention,
                                              uint32_t primitive) {
  const bool first = convention == ProvokingVertex::First;
  switch (topology) {
    case Topology::TriangleList: {
      const uint32_t base = 3 * primitive;
      return {{base, base + 1, base + 2}, first ? 0u : 2u};
    }
    case Topology::TriangleStrip: {
      const uint32_t i = primitive;
      if (i % 2 == 0) return {{i, i + 1, i + 2}, first ? 0u : 2u};
      // Odd triangles swap their last two vertices for facing; element i + 2 (LAST)
      // now stands in position 1.
      return {{i, i + 2, i + 1}, first ? 0u : 1u};
    }
    case Topology::TriangleFan: {
      const uint32_t i = primitive;
      // The hub (element 0) is never provoking.
      return {{0, i + 1, i + 2}, first ? 1u : 2u};
    }
    case Topology::TrianglesAdjacency: {
      // Elements 6i + 1, 3 and 5 are the adjacent vertices.
      const uint32_t base = 6 * primitive;
      return {{base, base + 2, base + 4}, first ? 0u : 2u};
    }
    case Topology::TriangleStripAdjacency: {
      // The even elements make a strip (the odd ones are adjacent vertices), and odd
      // triangles are reversed as in a strip: (2i + 2, 2i, 2i + 4) keeps element 2i first
      // in GL's order of the triangle.
      const uint32_t e = 2 * primitive;
      if (primitive % 2 == 0) return {{e, e + 2, e + 4}, first ? 0u : 2u};
      return {{e + 2, e, e + 4}, first ? 1u : 2u};
    }
  }
  return {{0, 0, 0}, 0};
}

}  // namespace shadelab
