// Binning: the hand-off between setup and the tiles, like llvmpipe's lp_scene.
// Takes: a chunk of set-up triangles in primitive order.
// Produces: for each screen tile, the chunk's triangles that may cover it, in primitive
// order (a compressed row per tile).
// Guarantees: a triangle is binned into a tile only when its bounds meet the tile and no
// edge excludes the whole tile; order within a tile is primitive order, so a tile's
// result does not depend on how tiles are spread over threads.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "triangle_setup.h"

namespace shadelab {

struct TileGrid {
  uint32_t tile_size = 0;  // pixels, even so 2x2 quads never straddle tiles
  uint32_t tiles_x = 0;
  uint32_t tiles_y = 0;
  // floor(2^32 / tile_size) + 1, so that tile_of() divides by a multiply and a shift:
  // binning divides four bounds per triangle twice, and a division takes ~25 cycles.
  // Exact while pixel * tile_size < 2^32 (the quotient overshoots pixel / tile_size by at
  // most pixel / 2^32 < 1 / tile_size): pixels and tile sizes are at most 2^14.
  uint64_t reciprocal = 0;

  uint32_t count() const { return tiles_x * tiles_y; }
  // The tile column (row) of pixel column (row) `pixel`, which must not be negative.
  uint32_t tile_of(int32_t pixel) const {
    return uint32_t((uint64_t(uint32_t(pixel)) * reciprocal) >> 32);
  }
};

// `tile_size`: even, and at most kMaxFramebufferSize (framebuffer.h), for tile_of().
TileGrid make_tile_grid(uint32_t framebuffer_width, uint32_t framebuffer_height,
                        uint32_t tile_size);

// The pixel rectangle of tile `tile`, clipped to the framebuffer.
PixelRect tile_rect(const TileGrid& grid, uint32_t tile, uint32_t framebuffer_width,
                    uint32_t framebuffer_height);

struct TileBins {
  std::vector<TriangleSetup> triangles;  // this chunk's triangles, in primitive order
  std::vector<PixelBounds> bounds;       // their pixel bounds inside the draw's scissor
  // Their varyings' f0, d1, d2 blocks, interpolation_stride floats per triangle, triangle
  // i's at i * interpolation_stride: the rasterizer finds them without reading the
  // triangle first. It only grows (interpolation_of()), and floats past the last
  // triangle's are stale: keeping the room from draw to draw spares setup a fill of every
  // float before it writes it.
  std::vector<float> interpolation;
  uint32_t interpolation_stride = 0;  // 3 floats per varying component
  std::vector<uint32_t> tile_start;   // tile t's entries: [tile_start[t], tile_start[t + 1])
  std::vector<uint32_t> entries;      // indices into `triangles`

  // Where triangle `index`'s interpolation floats go, grown to hold them if need be.
  float* interpolation_of(size_t index) {
    const size_t end = (index + 1) * interpolation_stride;
    if (interpolation.size() < end) interpolation.resize(std::max(end, 2 * interpolation.size()));
    return interpolation.data() + index * interpolation_stride;
  }

  void clear() {
    triangles.clear();
    bounds.clear();
    tile_start.clear();
    entries.clear();
  }
};

// Fills `bins.tile_start` and `bins.entries` from `bins.triangles` and `bins.bounds`, a
// triangle in each tile where one of its edges' tests at the framebuffer's `samples` may
// pass. Returns the number of (triangle, tile) pairs binned.
uint64_t bin_triangles(const TileGrid& grid, const SamplePattern& samples, TileBins& bins);

}  // namespace shadelab
