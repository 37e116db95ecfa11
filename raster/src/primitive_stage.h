// The geometry front end between the vertex stage and the tiles.
// Takes: shaded vertices, the draw's assembly (topology, provoking-vertex convention,
// restart runs), clip planes and setup state.
// Produces: chunks of set-up triangles binned into tiles (raster/src/tile_bins.h), each chunk
// a consecutive run of primitives, and the counters of what happened to each primitive.
// Guarantees: primitive order is kept within every tile; a primitive with a non-finite
// clip coordinate is dropped and counted, never divided by or snapped; pieces of a
// clipped primitive keep its gl_PrimitiveID and its provoking vertex's flat values.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "clipping.h"
#include "primitive_assembly.h"
#include "shadelab/core/vertex_input.h"
#include "thread_pool.h"
#include "tile_bins.h"
#include "vertex_stage.h"

namespace shadelab {

struct PrimitiveCounters {
  uint64_t primitives_submitted = 0;
  uint64_t clipping_input = 0;
  uint64_t clipping_output = 0;
  uint64_t clipped = 0;
  uint64_t nonfinite = 0;
  uint64_t tiles_touched = 0;
  // The primitives set up, by what setup decided for them (SetupResult). Counted by index:
  // a branch on a mesh's results, coin tosses, mispredicts.
  std::array<uint64_t, kSetupResults> setup_results{};

  uint64_t set_up(SetupResult result) const { return setup_results[size_t(result)]; }
  // Rasterized: binned, or rasterized at setup when small enough (CoversNoSample).
  uint64_t rasterized() const {
    return set_up(SetupResult::Rasterize) + set_up(SetupResult::CoversNoSample);
  }
  PrimitiveCounters& operator+=(const PrimitiveCounters& other);
};

struct PrimitiveStageState {
  DrawAssembly assembly;
  ClipPlanes clip_planes;
  NoPerspectiveMask noperspective;
  SetupState setup;
  TileGrid grid;
};

// Primitives a chunk holds at least. Chunks are handed to threads one at a time, and
// their costs differ (culled and visible parts of a mesh), so there are many per thread
// to keep the last one short; their number is also capped so that all chunks' per-tile
// rows together stay small (16384^2 pixels in 8-pixel tiles are 4M tiles).
inline constexpr uint32_t kMinPrimitivesPerChunk = 2048;
inline constexpr uint32_t kChunksPerThread = 32;
inline constexpr uint64_t kMaxBinRowEntries = uint64_t(1) << 24;

PrimitiveCounters run_primitive_stage(ThreadPool& pool, const PrimitiveStageState& state,
                                      const DrawInput& input, const ShadedVertices& shaded,
                                      std::vector<TileBins>& chunks);

}  // namespace shadelab
