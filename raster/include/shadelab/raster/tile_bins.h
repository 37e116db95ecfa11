// Binning: the hand-off between setup and the tiles, like llvmpipe's lp_scene.
// Takes: a chunk of set-up triangles in primitive order.
// Produces: for each screen tile, the chunk's triangles that may cover it, in primitive
// order (a compressed row per tile).
// Guarantees: a triangle is binned into a tile only when its bounds meet the tile and no
// edge excludes the whole tile; order within a tile is primitive order, so a tile's
// result does not depend on how tiles are spread over threads.
#pragma once

#include <cstdint>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/raster/triangle_setup.h"

SHADELAB_API_BEGIN

namespace shadelab {

struct TileGrid {
  uint32_t tile_size = 0;  // pixels, even so 2x2 quads never straddle tiles
  uint32_t tiles_x = 0;
  uint32_t tiles_y = 0;
  uint32_t count() const { return tiles_x * tiles_y; }
};

TileGrid make_tile_grid(uint32_t framebuffer_width, uint32_t framebuffer_height,
                        uint32_t tile_size);

// The pixel rectangle of tile `tile`, clipped to the framebuffer.
PixelRect tile_rect(const TileGrid& grid, uint32_t tile, uint32_t framebuffer_width,
                    uint32_t framebuffer_height);

struct TileBins {
  std::vector<TriangleSetup> triangles;  // this chunk's triangles, in primitive order
  std::vector<PixelBounds> bounds;       // their pixel bounds inside the draw's scissor
  // Their varyings' f0, d1, d2 blocks, interpolation_stride floats per triangle (setup
  // appends a triangle's as it keeps it): the rasterizer finds triangle i's without
  // reading the triangle first.
  std::vector<float> interpolation;
  uint32_t interpolation_stride = 0;  // 3 floats per varying component
  std::vector<uint32_t> tile_start;   // tile t's entries: [tile_start[t], tile_start[t + 1])
  std::vector<uint32_t> entries;      // indices into `triangles`

  void clear() {
    triangles.clear();
    bounds.clear();
    interpolation.clear();
    tile_start.clear();
    entries.clear();
  }
};

// Fills `bins.tile_start` and `bins.entries` from `bins.triangles` and `bins.bounds`.
// Returns the number of (triangle, tile) pairs binned.
uint64_t bin_triangles(const TileGrid& grid, TileBins& bins);

}  // namespace shadelab

SHADELAB_API_END
