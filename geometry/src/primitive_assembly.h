// Primitive assembly: turns the draw's element sequence into triangles (the adjacency
// topologies' adjacent elements are skipped).
// Takes: a topology, the provoking-vertex convention and a primitive number.
// Produces: the primitive's three element positions in the winding order that decides its
// facing, and which of the three is provoking; with primitive restart, the runs of elements
// between restart indices, each assembled as a draw of its own (DrawAssembly).
// Guarantees: the table of docs/gl-rules.md (glProvokingVertex) for every topology; strip
// triangles with odd numbers have their winding reversed (Vulkan's p_i = {v_i,
// v_(i+1+i%2), v_(i+2-i%2)}) while the provoking vertex stays the one the table names.
// The provoking vertex is decided here, once; later stages only carry it.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <variant>
#include <vector>

#include "shadelab/core/state.h"
#include "shadelab/core/types.h"
#include "shadelab/core/vertex_input.h"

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

// A run of the draw's elements between restart indices: where it starts, and the
// gl_PrimitiveID of its first primitive (the count goes on across restarts).
struct ElementRun {
  uint32_t first_element;
  uint32_t first_primitive;
};

// The draw's primitives, as DrawAssembly::view() gives them: the topology's table over the
// whole draw, or over each run of elements between restart indices, runs in order. A
// value, so that a loop holds it in registers (stores to the setup data cannot change it).
struct AssemblyView {
  Topology topology;
  ProvokingVertex convention;
  std::span<const ElementRun> runs;  // empty: the draw is one run (or makes no primitive)

  // Primitive `primitive` (gl_PrimitiveID), its elements counted from the draw's first.
  AssembledTriangle triangle(uint32_t primitive) const {
    if (runs.empty()) [[likely]]
      return assemble_triangle(topology, convention, primitive);
    return triangle_of_runs(primitive);
  }

  // Out of line, so that the loops over a draw without restarts stay small.
  [[gnu::noinline]] AssembledTriangle triangle_of_runs(uint32_t primitive) const {
    const auto run =
        std::upper_bound(runs.begin(), runs.end(), primitive,
                         [](uint32_t p, const ElementRun& r) { return p < r.first_primitive; }) -
        1;
    AssembledTriangle triangle =
        assemble_triangle(topology, convention, primitive - run->first_primitive);
    for (uint32_t& element : triangle.element) element += run->first_element;
    return triangle;
  }
};

// The draw's primitives (assemble_draw), and the runs they are assembled from.
class DrawAssembly {
 public:
  DrawAssembly() : DrawAssembly(Topology::TriangleList, ProvokingVertex::Last, 0) {}
  DrawAssembly(Topology topology, ProvokingVertex convention, uint32_t element_count)
      : topology_(topology),
        convention_(convention),
        primitives_(shadelab::primitive_count(topology, element_count)) {}
  // `runs`: those that make a primitive, in element order; `primitives` in all.
  DrawAssembly(Topology topology, ProvokingVertex convention, std::vector<ElementRun> runs,
               uint32_t primitives)
      : topology_(topology),
        convention_(convention),
        primitives_(primitives),
        runs_(std::move(runs)) {}

  uint32_t primitive_count() const { return primitives_; }
  AssemblyView view() const { return {topology_, convention_, runs_}; }
  AssembledTriangle triangle(uint32_t primitive) const { return view().triangle(primitive); }

 private:
  Topology topology_;
  ProvokingVertex convention_;
  uint32_t primitives_;
  std::vector<ElementRun> runs_;
};

// The runs of `indices` between the elements equal to `restart`, those that make a
// primitive. Header-only, as all of assembly, since the cross-check's library assembles
// draws too.
template <class Index>
DrawAssembly restarted_assembly(const PipelineState& state, std::span<const Index> indices,
                                uint32_t restart) {
  std::vector<ElementRun> runs;
  uint32_t primitives = 0;
  uint32_t start = 0;
  const auto close_run = [&](uint32_t end) {
    const uint32_t count = primitive_count(state.topology, end - start);
    if (count > 0) runs.push_back({start, primitives});
    primitives += count;
  };
  for (uint32_t e = 0; e < indices.size(); ++e) {
    if (indices[e] != restart) continue;
    close_run(e);
    start = e + 1;
  }
  close_run(uint32_t(indices.size()));
  return {state.topology, state.provoking_vertex, std::move(runs), primitives};
}

// The index that restarts the draw's primitives, if it has one: the fixed index of its
// index type, else the state's index; none for a draw without indices.
inline std::optional<uint32_t> restart_index(const PrimitiveRestart& restart,
                                             const IndexBuffer& indices) {
  if (std::holds_alternative<std::monostate>(indices)) return std::nullopt;
  if (restart.fixed_index)
    return std::holds_alternative<std::span<const uint16_t>>(indices) ? 0xFFFFu : 0xFFFFFFFFu;
  return restart.index;
}

// The draw's assembly under `state` (its topology, provoking vertex and primitive restart).
// The draw's index range must lie in its index buffer.
inline DrawAssembly assemble_draw(const PipelineState& state, const DrawInput& input) {
  const std::optional<uint32_t> restart = restart_index(state.primitive_restart, input.indices);
  if (!restart) return {state.topology, state.provoking_vertex, input.count};
  if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices))
    return restarted_assembly(state, u16->subspan(input.first, input.count), *restart);
  return restarted_assembly(
      state, std::get<std::span<const uint32_t>>(input.indices).subspan(input.first, input.count),
      *restart);
}

// The vertex id of element `element` (from input.first) of a valid draw: the vertex itself,
// or its index plus the base vertex.
inline uint32_t element_vertex(const DrawInput& input, uint32_t element) {
  const size_t position = size_t(input.first) + element;
  const uint32_t base = uint32_t(input.base_vertex);
  if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices))
    return uint32_t((*u16)[position]) + base;
  if (auto* u32 = std::get_if<std::span<const uint32_t>>(&input.indices))
    return (*u32)[position] + base;
  return uint32_t(position);
}

}  // namespace shadelab
