#include "shadelab/pipeline/primitive_stage.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "shadelab/pipeline/primitive_assembly.h"

namespace shadelab {

PrimitiveCounters& PrimitiveCounters::operator+=(const PrimitiveCounters& other) {
  primitives_submitted += other.primitives_submitted;
  clipping_input += other.clipping_input;
  clipping_output += other.clipping_output;
  clipped += other.clipped;
  nonfinite += other.nonfinite;
  culled += other.culled;
  degenerate += other.degenerate;
  outside_scissor += other.outside_scissor;
  rasterized += other.rasterized;
  tiles_touched += other.tiles_touched;
  return *this;
}

namespace {

void count_setup(SetupResult result, PrimitiveCounters& counters) {
  switch (result) {
    case SetupResult::Rasterize:
    case SetupResult::CoversNoSample:  // rasterized, at setup: no bin, no fragment
      ++counters.rasterized;
      break;
    case SetupResult::Culled:
      ++counters.culled;
      break;
    case SetupResult::Degenerate:
      ++counters.degenerate;
      break;
    case SetupResult::OutsideScissor:
      ++counters.outside_scissor;
      break;
  }
}

// Sets up one triangle (vertices in window space) and keeps it when it makes fragments.
// Setup writes into the chunk's next slots, which a triangle it does not keep gives back:
// built elsewhere and copied, the 64-byte triangle was reloaded before its stores landed.
[[gnu::always_inline]] inline void setup_into(const PrimitiveStageState& state,
                                              std::array<const WindowVertex*, 3> window,
                                              std::array<const float*, 3> varyings,
                                              const float* provoking_varyings,
                                              uint32_t primitive_id, TileBins& bins,
                                              PrimitiveCounters& counters) {
  const size_t index = bins.triangles.size();
  TriangleSetup& tri = bins.triangles.emplace_back();
  PixelBounds& bounds = bins.bounds.emplace_back();
  const SetupResult result =
      setup_triangle(state.setup, window, varyings, provoking_varyings, primitive_id, tri, bounds,
                     bins.interpolation_of(index));
  count_setup(result, counters);
  if (result != SetupResult::Rasterize) {
    bins.triangles.pop_back();
    bins.bounds.pop_back();
  }
}

void load_clip_vertex(const ShadedVertices& shaded, uint32_t vertex, ClipVertex& out) {
  out.position = shaded.position_of(vertex);
  const float* source = shaded.varyings_of(vertex);
  std::copy(source, source + shaded.components, out.varyings.begin());
}

// How far ahead process_chunk fetches a triangle's vertices (in primitives). A mesh's
// index buffer names its vertices in no cache-friendly order: on the dragon most of a
// triangle's vertices miss every cache, and setting one up takes less time than a miss.
// Measured on the dragon (bench/).
constexpr uint32_t kPrefetchVerticesAhead = 8;

// One chunk of consecutive primitives: assemble, clip, set up, in primitive order.
template <class VertexOfElement>
void process_chunk(const PrimitiveStageState& state, const ShadedVertices& shaded,
                   VertexOfElement vertex_of_element, uint32_t begin, uint32_t end, TileBins& bins,
                   PrimitiveCounters& counters) {
  for (uint32_t primitive = begin; primitive < end; ++primitive) {
    if (primitive + kPrefetchVerticesAhead < end) {
      const AssembledTriangle ahead = assemble_triangle(state.topology, state.provoking_vertex,
                                                        primitive + kPrefetchVerticesAhead);
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = vertex_of_element(ahead.element[k]);
        __builtin_prefetch(&shaded.clip_code[v]);
        // A vertex's window position and varyings may each straddle two cache lines.
        __builtin_prefetch(&shaded.window[v]);
        __builtin_prefetch(&shaded.window[v].valid);
        const float* varyings = shaded.varyings_of(v);
        __builtin_prefetch(varyings);
        if (shaded.components > 0) __builtin_prefetch(varyings + shaded.components - 1);
      }
    }
    const AssembledTriangle tri =
        assemble_triangle(state.topology, state.provoking_vertex, primitive);
    std::array<uint32_t, 3> vertex;
    for (int k = 0; k < 3; ++k) vertex[k] = vertex_of_element(tri.element[k]);
    const uint8_t code0 = shaded.clip_code[vertex[0]];
    const uint8_t code1 = shaded.clip_code[vertex[1]];
    const uint8_t code2 = shaded.clip_code[vertex[2]];
    if ((code0 | code1 | code2) & kNonFiniteVertex) {
      ++counters.nonfinite;
      continue;
    }
    ++counters.clipping_input;
    const float* provoking_varyings = shaded.varyings_of(vertex[tri.provoking]);

    if ((code0 | code1 | code2) == 0) {
      ++counters.clipping_output;
      setup_into(state,
                 {&shaded.window[vertex[0]], &shaded.window[vertex[1]], &shaded.window[vertex[2]]},
                 {shaded.varyings_of(vertex[0]), shaded.varyings_of(vertex[1]),
                  shaded.varyings_of(vertex[2])},
                 provoking_varyings, primitive, bins, counters);
      continue;
    }
    ++counters.clipped;
    if (code0 & code1 & code2) continue;  // all three outside one plane: nothing is left

    ClipVertex a, b, c;
    load_clip_vertex(shaded, vertex[0], a);
    load_clip_vertex(shaded, vertex[1], b);
    load_clip_vertex(shaded, vertex[2], c);
    ClippedPolygon polygon;
    clip_triangle(state.clip_planes, a, b, c, shaded.components, state.noperspective, polygon);
    for (uint32_t k = 1; k + 1 < polygon.vertex_count; ++k) {
      ++counters.clipping_output;
      const ClipVertex& v0 = polygon.vertex[0];
      const ClipVertex& v1 = polygon.vertex[k];
      const ClipVertex& v2 = polygon.vertex[k + 1];
      // The clipper's vertices snap through the same to_window() as the vertex stage's.
      const WindowVertex w0 = to_window(state.setup, v0.position),
                         w1 = to_window(state.setup, v1.position),
                         w2 = to_window(state.setup, v2.position);
      setup_into(state, {&w0, &w1, &w2},
                 {v0.varyings.data(), v1.varyings.data(), v2.varyings.data()}, provoking_varyings,
                 primitive, bins, counters);
    }
  }
}

}  // namespace

PrimitiveCounters run_primitive_stage(ThreadPool& pool, const PrimitiveStageState& state,
                                      const DrawInput& input, const ShadedVertices& shaded,
                                      std::vector<TileBins>& chunks) {
  const uint32_t primitives = primitive_count(state.topology, input.count);
  const uint64_t rows_allowed =
      std::max<uint64_t>(1, kMaxBinRowEntries / (uint64_t(state.grid.count()) + 1));
  const uint32_t max_chunks = uint32_t(
      std::clamp<uint64_t>(rows_allowed, 1, std::max(1u, pool.threads() * kChunksPerThread)));
  const uint32_t chunk_count = std::clamp<uint32_t>(
      (primitives + kMinPrimitivesPerChunk - 1) / kMinPrimitivesPerChunk, 1u, max_chunks);
  const uint32_t per_chunk = (primitives + chunk_count - 1) / chunk_count;
  chunks.resize(chunk_count);
  std::vector<PrimitiveCounters> counters(chunk_count);

  pool.for_each_index(chunk_count, [&](size_t c) {
    TileBins& bins = chunks[c];
    bins.clear();
    bins.interpolation_stride = 3 * shaded.components;
    // Counted locally and stored once, so chunks on different threads share no cache line.
    PrimitiveCounters local;
    const uint32_t begin = std::min(primitives, uint32_t(c) * per_chunk);
    const uint32_t end = std::min(primitives, begin + per_chunk);
    const uint32_t first = input.first;
    if (std::holds_alternative<std::monostate>(input.indices)) {
      process_chunk(
          state, shaded, [first](uint32_t e) { return first + e; }, begin, end, bins, local);
    } else if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices)) {
      const uint16_t* indices = u16->data() + first;
      process_chunk(
          state, shaded, [indices](uint32_t e) { return uint32_t(indices[e]); }, begin, end, bins,
          local);
    } else {
      const uint32_t* indices = std::get<std::span<const uint32_t>>(input.indices).data() + first;
      process_chunk(
          state, shaded, [indices](uint32_t e) { return indices[e]; }, begin, end, bins, local);
    }
    local.tiles_touched = bin_triangles(state.grid, bins);
    counters[c] = local;
  });

  PrimitiveCounters total;
  for (const PrimitiveCounters& chunk : counters) total += chunk;
  total.primitives_submitted = primitives;
  return total;
}

}  // namespace shadelab
