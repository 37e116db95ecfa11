#include "tile_bins.h"

#include <algorithm>

#include "fixed_point.h"
#include "shadelab/core/framebuffer.h"

namespace shadelab {

static_assert(kMaxFramebufferSize - 1 <= INT16_MAX, "PixelBounds holds any framebuffer pixel");
// TileGrid::tile_of is exact for every framebuffer pixel and every tile size up to the
// framebuffer's largest side (the renderer allows up to 1024).
static_assert(uint64_t(kMaxFramebufferSize) * kMaxFramebufferSize < (uint64_t(1) << 32));

TileGrid make_tile_grid(uint32_t framebuffer_width, uint32_t framebuffer_height,
                        uint32_t tile_size) {
  TileGrid grid;
  grid.tile_size = tile_size;
  grid.reciprocal = ((uint64_t(1) << 32) / tile_size) + 1;
  grid.tiles_x = (framebuffer_width + tile_size - 1) / tile_size;
  grid.tiles_y = (framebuffer_height + tile_size - 1) / tile_size;
  return grid;
}

PixelRect tile_rect(const TileGrid& grid, uint32_t tile, uint32_t framebuffer_width,
                    uint32_t framebuffer_height) {
  const int32_t tx = int32_t(tile % grid.tiles_x), ty = int32_t(tile / grid.tiles_x);
  const int32_t size = int32_t(grid.tile_size);
  return PixelRect{tx * size, ty * size, std::min(tx * size + size, int32_t(framebuffer_width)) - 1,
                   std::min(ty * size + size, int32_t(framebuffer_height)) - 1};
}

// Whether some sample of `rect` can lie inside every edge: each edge is tested where it is
// largest over the rect's pixels' sample boxes (their centres, for one sample).
static bool edges_may_cover(const TriangleSetup& tri, const PixelRect& rect,
                            const SamplePattern& samples) {
  for (int i = 0; i < 3; ++i) {
    const EdgeFunction edge = shadelab::edge(tri, i);
    const int64_t px = edge.a > 0 ? int64_t(rect.max_x) * kSubpixelOne + samples.max_x
                                  : int64_t(rect.min_x) * kSubpixelOne + samples.min_x;
    const int64_t py = edge.b > 0 ? int64_t(rect.max_y) * kSubpixelOne + samples.max_y
                                  : int64_t(rect.min_y) * kSubpixelOne + samples.min_y;
    if (evaluate_edge(edge, px, py) < edge.min_covered) return false;
  }
  return true;
}

// Calls visit(tile) for each tile the triangle (pixel bounds `pixels`) may cover.
template <class Visit>
static void for_each_tile(const TileGrid& grid, const SamplePattern& samples,
                          const TriangleSetup& tri, const PixelBounds& pixels, Visit&& visit) {
  const int32_t size = int32_t(grid.tile_size);
  const PixelRect bounds = pixels.rect();
  const int32_t tx0 = int32_t(grid.tile_of(bounds.min_x)),
                tx1 = int32_t(grid.tile_of(bounds.max_x));
  const int32_t ty0 = int32_t(grid.tile_of(bounds.min_y)),
                ty1 = int32_t(grid.tile_of(bounds.max_y));
  if (tx0 == tx1 && ty0 == ty1) {
    visit(uint32_t(ty0) * grid.tiles_x + uint32_t(tx0));
    return;
  }
  for (int32_t ty = ty0; ty <= ty1; ++ty) {
    for (int32_t tx = tx0; tx <= tx1; ++tx) {
      const PixelRect rect{std::max(tx * size, bounds.min_x), std::max(ty * size, bounds.min_y),
                           std::min(tx * size + size - 1, bounds.max_x),
                           std::min(ty * size + size - 1, bounds.max_y)};
      if (edges_may_cover(tri, rect, samples)) visit(uint32_t(ty) * grid.tiles_x + uint32_t(tx));
    }
  }
}

uint64_t bin_triangles(const TileGrid& grid, const SamplePattern& samples, TileBins& bins) {
  const uint32_t tiles = grid.count();
  bins.tile_start.assign(size_t(tiles) + 1, 0);
  // Counting sort: count per tile, prefix sums, then fill in primitive order.
  const size_t triangles = bins.triangles.size();
  for (size_t i = 0; i < triangles; ++i)
    for_each_tile(grid, samples, bins.triangles[i], bins.bounds[i],
                  [&](uint32_t tile) { ++bins.tile_start[tile + 1]; });
  for (uint32_t t = 0; t < tiles; ++t) bins.tile_start[t + 1] += bins.tile_start[t];
  bins.entries.resize(bins.tile_start[tiles]);
  std::vector<uint32_t> cursor(bins.tile_start.begin(), bins.tile_start.end() - 1);
  for (uint32_t i = 0; i < triangles; ++i)
    for_each_tile(grid, samples, bins.triangles[i], bins.bounds[i],
                  [&](uint32_t tile) { bins.entries[cursor[tile]++] = i; });
  return bins.entries.size();
}

}  // namespace shadelab
