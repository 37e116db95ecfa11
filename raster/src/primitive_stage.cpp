#include "primitive_stage.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "primitive_assembly.h"

namespace shadelab {

PrimitiveCounters& PrimitiveCounters::operator+=(const PrimitiveCounters& other) {
  primitives_submitted += other.primitives_submitted;
  clipping_input += other.clipping_input;
  clipping_output += other.clipping_output;
  clipped += other.clipped;
  nonfinite += other.nonfinite;
  tiles_touched += other.tiles_touched;
  for (size_t r = 0; r < kSetupResults; ++r) setup_results[r] += other.setup_results[r];
  return *this;
}

namespace {

// Vertex `vertex` of the draw as the clipper takes it: the triangle's vertex `corner`.
void load_clip_vertex(const ShadedVertices& shaded, uint32_t vertex, int corner, ClipVertex& out) {
  out.source = corner;
  out.position = shaded.position_of(vertex);
  const float* source = shaded.varyings_of(vertex);
  std::copy(source, source + shaded.components, out.varyings.begin());
}

// How far ahead process_chunk fetches a triangle's vertices (in primitives). A mesh's
// index buffer names its vertices in no cache-friendly order: on the dragon most of a
// triangle's vertices miss every cache, and setting one up takes less time than a miss.
// Measured on the dragon (bench/).
constexpr uint32_t kPrefetchVerticesAhead = 8;

// What setup decided for a block's lanes, counted in a register and added to the counters
// once per block: an increment per lane in memory made each triangle wait for the last
// one's, and a branch per result mispredicts on a mesh. Each result's count is 4 bits.
struct SetupTally {
  uint64_t fields = 0;

  void add(uint32_t result) { fields += uint64_t(1) << (4 * result); }
  void add_to(PrimitiveCounters& counters) const {
    for (size_t result = 0; result < kSetupResults; ++result)
      counters.setup_results[result] += (fields >> (4 * result)) & 0xFu;
  }
};
static_assert(kSetupLanes < 16 && 4 * kSetupResults <= 64, "a block's tally fits its fields");

// Keeps lane `lane` of a decided block (decide_setup) when it makes fragments: only then
// does it take the chunk's next slots.
template <uint32_t W>
[[gnu::always_inline]] inline void keep_decided(
    const PrimitiveStageState& state, const SetupLanes<W>& lanes, uint32_t lane,
    std::array<const WindowVertex*, 3> window, std::array<const float*, 3> varyings,
    const float* provoking_varyings, uint32_t primitive_id, uint32_t sources, TileBins& bins) {
  if (SetupResult(lanes.result[lane]) != SetupResult::Rasterize) return;
  const size_t index = bins.triangles.size();
  store_setup(state.setup, lanes, lane, window, varyings, provoking_varyings, primitive_id, sources,
              bins.triangles.emplace_back(), bins.bounds.emplace_back(),
              bins.interpolation_of(index));
}

// Sets up one of the clipper's triangles, (v0, v1, v2) of its polygon: a block of one lane.
template <bool kMultisample>
void setup_clipped(const PrimitiveStageState& state, std::array<const ClipVertex*, 3> v,
                   const float* provoking_varyings, uint32_t primitive_id, TileBins& bins,
                   PrimitiveCounters& counters) {
  // The clipper's vertices snap through the same to_window() as the vertex stage's.
  const std::array<WindowVertex, 3> window{to_window(state.setup.viewport, v[0]->position),
                                           to_window(state.setup.viewport, v[1]->position),
                                           to_window(state.setup.viewport, v[2]->position)};
  uint32_t sources = 0;
  for (int i = 0; i < 3; ++i)
    sources |= uint32_t(v[i]->source < 0 ? TriangleSetup::kMadeByClipper : v[i]->source) << (2 * i);
  SetupLanes<1> lane;
  lane.load(0, {&window[0], &window[1], &window[2]});
  decide_setup<1, kMultisample>(state.setup, lane);
  ++counters.setup_results[lane.result[0]];
  keep_decided(state, lane, 0, {&window[0], &window[1], &window[2]},
               {v[0]->varyings.data(), v[1]->varyings.data(), v[2]->varyings.data()},
               provoking_varyings, primitive_id, sources, bins);
}

// One chunk of consecutive primitives: assemble, clip, set up, in primitive order. Blocks
// of kSetupLanes primitives are assembled first; those that need no clipping (a mesh's
// triangles) are decided side by side (decide_setup), then every primitive of the block is
// kept, clipped or dropped in order. kMultisample: the framebuffer has several samples.
template <bool kMultisample, class VertexOfElement>
void process_chunk(const PrimitiveStageState& state, const ShadedVertices& shaded,
                   VertexOfElement vertex_of_element, uint32_t begin, uint32_t end, TileBins& bins,
                   PrimitiveCounters& counters) {
  const AssemblyView assembly = state.assembly.view();
  for (uint32_t block = begin; block < end; block += kSetupLanes) {
    const uint32_t count = std::min(kSetupLanes, end - block);
    std::array<std::array<uint32_t, 3>, kSetupLanes> vertex;
    std::array<uint32_t, kSetupLanes> provoking;
    std::array<uint8_t, kSetupLanes> any_code, all_codes;  // the vertices' codes, or-ed and and-ed
    // Lanes left invalid (past `count`, or needing the clipper) decide to Degenerate and are
    // never read.
    SetupLanes<kSetupLanes> lanes;
    for (uint32_t k = 0; k < count; ++k) {
      const uint32_t primitive = block + k;
      if (primitive + kPrefetchVerticesAhead < end) {
        const AssembledTriangle ahead = assembly.triangle(primitive + kPrefetchVerticesAhead);
        for (int i = 0; i < 3; ++i) {
          const uint32_t v = vertex_of_element(ahead.element[i]);
          __builtin_prefetch(&shaded.clip_code[v]);
          // A vertex's window position and varyings may each straddle two cache lines.
          __builtin_prefetch(&shaded.window[v]);
          __builtin_prefetch(&shaded.window[v].valid);
          const float* varyings = shaded.varyings_of(v);
          __builtin_prefetch(varyings);
          if (shaded.components > 0) __builtin_prefetch(varyings + shaded.components - 1);
        }
      }
      const AssembledTriangle tri = assembly.triangle(primitive);
      for (int i = 0; i < 3; ++i) vertex[k][i] = vertex_of_element(tri.element[i]);
      provoking[k] = vertex[k][tri.provoking];
      const uint8_t code0 = shaded.clip_code[vertex[k][0]];
      const uint8_t code1 = shaded.clip_code[vertex[k][1]];
      const uint8_t code2 = shaded.clip_code[vertex[k][2]];
      any_code[k] = code0 | code1 | code2;
      all_codes[k] = code0 & code1 & code2;
      if (any_code[k] != 0) continue;
      lanes.load(k, {&shaded.window[vertex[k][0]], &shaded.window[vertex[k][1]],
                     &shaded.window[vertex[k][2]]});
    }
    decide_setup<kSetupLanes, kMultisample>(state.setup, lanes);

    SetupTally tally;
    for (uint32_t k = 0; k < count; ++k) {
      const uint32_t primitive = block + k;
      if (any_code[k] & kNonFiniteVertex) {
        ++counters.nonfinite;
        continue;
      }
      ++counters.clipping_input;
      const float* provoking_varyings = shaded.varyings_of(provoking[k]);
      const std::array<uint32_t, 3>& v = vertex[k];
      if (any_code[k] == 0) {
        ++counters.clipping_output;
        tally.add(lanes.result[k]);
        keep_decided(state, lanes, k,
                     {&shaded.window[v[0]], &shaded.window[v[1]], &shaded.window[v[2]]},
                     {shaded.varyings_of(v[0]), shaded.varyings_of(v[1]), shaded.varyings_of(v[2])},
                     provoking_varyings, primitive, TriangleSetup::kAssembledSources, bins);
        continue;
      }
      ++counters.clipped;
      if (all_codes[k]) continue;  // all three outside one plane: nothing is left

      ClipVertex a, b, c;
      load_clip_vertex(shaded, v[0], 0, a);
      load_clip_vertex(shaded, v[1], 1, b);
      load_clip_vertex(shaded, v[2], 2, c);
      ClippedPolygon polygon;
      clip_triangle(state.clip_planes, a, b, c, shaded.components, state.noperspective, polygon);
      for (uint32_t i = 1; i + 1 < polygon.vertex_count; ++i) {
        ++counters.clipping_output;
        setup_clipped<kMultisample>(
            state, {&polygon.vertex[0], &polygon.vertex[i], &polygon.vertex[i + 1]},
            provoking_varyings, primitive, bins, counters);
      }
    }
    tally.add_to(counters);
  }
}

}  // namespace

PrimitiveCounters run_primitive_stage(ThreadPool& pool, const PrimitiveStageState& state,
                                      const DrawInput& input, const ShadedVertices& shaded,
                                      std::vector<TileBins>& chunks) {
  const uint32_t primitives = state.assembly.primitive_count();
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
    const auto process = [&](auto vertex_of_element) {
      if (state.setup.samples.multisample())
        process_chunk<true>(state, shaded, vertex_of_element, begin, end, bins, local);
      else
        process_chunk<false>(state, shaded, vertex_of_element, begin, end, bins, local);
    };
    // As element_vertex(), specialised per index type, and for a base vertex. The sums wrap
    // as uint32_t: every one names a vertex the attributes hold (mark_referenced_vertices
    // checked).
    const uint32_t first = input.first, base = uint32_t(input.base_vertex);
    const auto process_indices = [&](const auto* indices) {
      if (base == 0)
        process([indices](uint32_t e) { return uint32_t(indices[e]); });
      else
        process([indices, base](uint32_t e) { return uint32_t(indices[e]) + base; });
    };
    if (std::holds_alternative<std::monostate>(input.indices))
      process([first](uint32_t e) { return first + e; });
    else if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices))
      process_indices(u16->data() + first);
    else
      process_indices(std::get<std::span<const uint32_t>>(input.indices).data() + first);
    local.tiles_touched = bin_triangles(state.grid, state.setup.samples, bins);
    counters[c] = local;
  });

  PrimitiveCounters total;
  for (const PrimitiveCounters& chunk : counters) total += chunk;
  total.primitives_submitted = primitives;
  return total;
}

}  // namespace shadelab
