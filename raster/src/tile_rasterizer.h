// The tiles: each tile is rasterized by one thread, its triangles in primitive order.
// Takes: the binned chunks (raster/src/tile_bins.h) and where quad batches go (a `Shade`
// callable, shade(QuadBatch&): the fragment stage).
// Produces: for every triangle in the tile, the 2x2 quads (x, y even) that have a covered
// sample, with their coverage and exact edge values, handed on in batches of up to
// kBatchQuads (raster/src/quad_batch.h); a batch gathers the quads of consecutive triangles
// until it is full or the next quad covers a pixel that one of its quads covers.
// Guarantees: a sample is covered when every edge function at it is >= the edge's
// min_covered (the tie rule): exact integers, so a sample on an edge shared by two
// triangles is covered by exactly one; only samples inside the triangle's bounds (which
// lie inside the viewport, scissor and framebuffer) are ever covered. With one sample it is
// the pixel's centre, and a triangle of at most 2x2 pixels was tested at setup by the same
// rule (TriangleSetup::small_coverage), its quads placed from that. With several, each
// sample's edge values are the centre's plus its exact offset (SamplePattern), and a pixel
// is covered where any sample is.
#pragma once

#include <algorithm>
#include <span>

#include "fixed_point.h"
#include "quad_batch.h"
#include "sample_pattern.h"
#include "tile_bins.h"

namespace shadelab {

// Adds one quad of `tri` to `batch`: at (x, y), covering `lanes`, with edge values `edge` at
// lane 0 (and, multisampled, its covered samples). Shades the batch first when the quad
// covers a pixel the batch covers (so every pixel sees its fragments in primitive order),
// and after it when the batch is full.
template <bool kMultisample = false, class Shade>
void add_quad(const TriangleSetup& tri, const float* interpolation, int32_t x, int32_t y,
              uint32_t lanes, const std::array<int64_t, 3>& edge, Shade& shade, QuadBatch& batch,
              uint32_t sample_coverage = 0) {
  // A triangle's own quads never share a pixel: a batch of only its quads cannot conflict.
  if (batch.sole_triangle != &tri && batch.covers_pixels_of(x, y, lanes)) {
    shade(batch);
    batch.clear();
  }
  const uint32_t quad = batch.quad_count++;
  batch.sole_triangle = quad == 0 || batch.sole_triangle == &tri ? &tri : nullptr;
  batch.triangle[quad] = &tri;
  batch.interpolation[quad] = interpolation;
  batch.quad_x[quad] = x;
  batch.quad_y[quad] = y;
  batch.coverage |= uint16_t(lanes << (4 * quad));
  if constexpr (kMultisample) batch.sample_coverage[quad] = sample_coverage;
  for (int e = 0; e < 3; ++e) batch.edge[e][quad] = edge[e];
  if (batch.quad_count == kBatchQuads) {
    shade(batch);
    batch.clear();
  }
}

// A small triangle's quads (TriangleSetup::small_coverage, tested at setup): its covered
// pixels are placed on the 4x4 pixels of the 2x2 quads around its bounds, bit
// 4 * row + column from the quad-aligned corner (x0, y0), and kept where they lie in
// `rect` (a triangle on a tile's edge is binned to each tile it touches). The quads come
// in the order the general loop visits them, so the batches are the same.
template <class Shade>
void rasterize_small_triangle(const TriangleSetup& tri, uint32_t covered, const PixelBounds& bounds,
                              const PixelRect& rect, const float* interpolation, Shade& shade,
                              QuadBatch& batch) {
  const int32_t x0 = bounds.min_x & ~1, y0 = bounds.min_y & ~1;
  uint32_t pixels = ((covered & 0b0011u) | (covered & 0b1100u) << 2)
                    << (4 * (bounds.min_y - y0) + (bounds.min_x - x0));
  const uint32_t columns = ((2u << (rect.max_x - x0)) - 1) & ~((1u << (rect.min_x - x0)) - 1);
  const uint32_t rows =
      ((1u << (4 * (rect.max_y - y0) + 4)) - 1) & ~((1u << (4 * (rect.min_y - y0))) - 1);
  pixels &= columns * 0x1111u & rows;

  std::array<int64_t, 3> origin, step_x, step_y;
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction edge = shadelab::edge(tri, e);
    origin[e] = evaluate_edge(edge, pixel_center_fixed(x0), pixel_center_fixed(y0));
    step_x[e] = edge.step_x();
    step_y[e] = edge.step_y();
  }
  for (int32_t j = 0; j < 2; ++j) {
    for (int32_t i = 0; i < 2; ++i) {
      const uint32_t quad_pixels = pixels >> (8 * j + 2 * i);
      const uint32_t lanes = (quad_pixels & 0b11u) | (quad_pixels >> 2 & 0b1100u);
      if (!lanes) continue;
      std::array<int64_t, 3> edge;
      for (int e = 0; e < 3; ++e) edge[e] = origin[e] + 2 * i * step_x[e] + 2 * j * step_y[e];
      add_quad(tri, interpolation, x0 + 2 * i, y0 + 2 * j, lanes, edge, shade, batch);
    }
  }
}

// Adds the triangle's quads to `batch` (add_quad).
template <class Shade>
void rasterize_triangle(const TriangleSetup& tri, const PixelBounds& bounds,
                        const float* interpolation, const PixelRect& tile, Shade& shade,
                        QuadBatch& batch) {
  const PixelRect rect = bounds.within(tile);
  if (rect.empty()) return;
  if (const uint32_t covered = tri.small_coverage()) {
    rasterize_small_triangle(tri, covered, bounds, rect, interpolation, shade, batch);
    return;
  }
  const int32_t quad_x0 = rect.min_x & ~1;
  const int32_t quad_y0 = rect.min_y & ~1;

  // Edge values at lane 0 of the first quad, per-pixel steps, and the smallest offset from
  // lane 0 to another lane (a linear function is extreme at the corners). Edge values are
  // kept less min_covered (the tie rule), so that a lane is covered where every edge is
  // >= 0 there.
  std::array<int64_t, 3> row_start, step_x, step_y, min_covered, min_offset;
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction edge = shadelab::edge(tri, e);
    min_covered[e] = edge.min_covered;
    row_start[e] = evaluate_edge(edge, pixel_center_fixed(quad_x0), pixel_center_fixed(quad_y0)) -
                   min_covered[e];
    step_x[e] = edge.step_x();
    step_y[e] = edge.step_y();
    min_offset[e] = std::min<int64_t>(step_x[e], 0) + std::min<int64_t>(step_y[e], 0);
  }

  for (int32_t y = quad_y0; y <= rect.max_y; y += 2) {
    uint32_t rows = 0xF;
    if (y < rect.min_y) rows &= 0b1100;
    if (y + 1 > rect.max_y) rows &= 0b0011;
    std::array<int64_t, 3> value = row_start;
    for (int32_t x = quad_x0; x <= rect.max_x;
         x += 2, value[0] += 2 * step_x[0], value[1] += 2 * step_x[1], value[2] += 2 * step_x[2]) {
      uint32_t inside = rows;
      if (x < rect.min_x) inside &= 0b1010;
      if (x + 1 > rect.max_x) inside &= 0b0101;
      // A quad inside every edge (a large triangle's interior) needs no lane tests; the
      // others get all twelve.
      const uint32_t whole = uint32_t(value[0] + min_offset[0] >= 0) &
                             uint32_t(value[1] + min_offset[1] >= 0) &
                             uint32_t(value[2] + min_offset[2] >= 0);
      if (!whole) {
        for (int e = 0; e < 3; ++e) inside &= ~quad_lanes_outside(value[e], step_x[e], step_y[e]);
        if (!inside) continue;
      }
      add_quad(tri, interpolation, x, y, inside,
               {value[0] + min_covered[0], value[1] + min_covered[1], value[2] + min_covered[2]},
               shade, batch);
    }
    for (int e = 0; e < 3; ++e) row_start[e] += 2 * step_y[e];
  }
}

// A multisample triangle's offsets from lane 0's centre to every sample of a quad: for
// edge e and k = kSamples * lane + s, the edge's exact change to sample s of lane `lane`,
// less its min_covered (the tie rule), so that the sample is covered where every edge's
// value at lane 0 plus its offset is >= 0. One fixed-length row per edge, so that a quad's
// tests are a few vector additions and comparisons.
template <uint32_t kSamples>
struct QuadSampleOffsets {
  static constexpr uint32_t kCount = 4 * kSamples;
  alignas(64) std::array<std::array<int64_t, kCount>, 3> offset;

  QuadSampleOffsets(const TriangleSetup& tri, const SamplePattern& pattern) {
    const SampleSteps to_sample = sample_steps(tri, pattern);
    for (int e = 0; e < 3; ++e) {
      const EdgeFunction edge = shadelab::edge(tri, e);
      for (uint32_t k = 0; k < kCount; ++k) {
        const uint32_t lane = k / kSamples, sample = k % kSamples;
        offset[e][k] = (lane & 1 ? edge.step_x() : 0) + (lane & 2 ? edge.step_y() : 0) +
                       to_sample[e][sample] - edge.min_covered;
      }
    }
  }

  // The covered samples of a quad whose edge values at lane 0's centre are `value`, bit
  // kSamples * lane + s for sample s of lane `lane`.
  uint32_t covered(const std::array<int64_t, 3>& value) const {
    uint32_t bits = 0;
    for (uint32_t k = 0; k < kCount; ++k)
      bits |= uint32_t(value[0] + offset[0][k] >= 0 && value[1] + offset[1][k] >= 0 &&
                       value[2] + offset[2][k] >= 0)
              << k;
    return bits;
  }
};

// The lanes of a quad with a covered sample, from its sample bits (QuadSampleOffsets).
template <uint32_t kSamples>
constexpr uint32_t lanes_with_samples(uint32_t samples) {
  constexpr uint32_t all = (1u << kSamples) - 1u;
  uint32_t lanes = 0;
  for (uint32_t lane = 0; lane < 4; ++lane)
    lanes |= uint32_t(((samples >> (kSamples * lane)) & all) != 0) << lane;
  return lanes;
}

// Adds a multisample triangle's quads to `batch` (add_quad): every quad in its bounds,
// each sample of its lanes in `rect` tested.
template <uint32_t kSamples, class Shade>
void rasterize_triangle_samples(const TriangleSetup& tri, const PixelBounds& bounds,
                                const float* interpolation, const PixelRect& tile,
                                const SamplePattern& pattern, Shade& shade, QuadBatch& batch) {
  const PixelRect rect = bounds.within(tile);
  if (rect.empty()) return;
  const int32_t quad_x0 = rect.min_x & ~1;
  const int32_t quad_y0 = rect.min_y & ~1;
  const QuadSampleOffsets<kSamples> offsets(tri, pattern);
  std::array<int64_t, 3> row_start, step_x, step_y;
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction edge = shadelab::edge(tri, e);
    row_start[e] = evaluate_edge(edge, pixel_center_fixed(quad_x0), pixel_center_fixed(quad_y0));
    step_x[e] = edge.step_x();
    step_y[e] = edge.step_y();
  }
  constexpr uint32_t lane_samples = (1u << kSamples) - 1u;
  for (int32_t y = quad_y0; y <= rect.max_y; y += 2) {
    uint32_t rows = 0xF;
    if (y < rect.min_y) rows &= 0b1100;
    if (y + 1 > rect.max_y) rows &= 0b0011;
    std::array<int64_t, 3> value = row_start;
    for (int32_t x = quad_x0; x <= rect.max_x; x += 2) {
      uint32_t inside = rows;
      if (x < rect.min_x) inside &= 0b1010;
      if (x + 1 > rect.max_x) inside &= 0b0101;
      // The samples of lanes outside `rect` (another tile's, or past the bounds) go.
      uint32_t keep = 0;
      for (uint32_t lane = 0; lane < 4; ++lane)
        keep |= (inside >> lane & 1u) ? lane_samples << (kSamples * lane) : 0u;
      const uint32_t samples = offsets.covered(value) & keep;
      if (samples)
        add_quad<true>(tri, interpolation, x, y, lanes_with_samples<kSamples>(samples), value,
                       shade, batch, samples);
      for (int e = 0; e < 3; ++e) value[e] += 2 * step_x[e];
    }
    for (int e = 0; e < 3; ++e) row_start[e] += 2 * step_y[e];
  }
}

// How far ahead rasterize_tile fetches triangle data (in triangles of the tile's row):
// about one cache miss's worth of small triangles. Measured on the dragon (bench/).
inline constexpr uint32_t kPrefetchTrianglesAhead = 8;

// Rasterizes tile `tile` (pixel rectangle `rect`, inside the draw's scissor) with the
// framebuffer's kSamples samples `pattern`: every chunk's row for the tile, chunks in
// order, so triangles reach `shade` in primitive order.
template <uint32_t kSamples, class Shade>
void rasterize_tile(uint32_t tile, const PixelRect& rect, std::span<const TileBins> chunks,
                    const SamplePattern& pattern, Shade& shade) {
  QuadBatch batch;
  for (const TileBins& bins : chunks) {
    const uint32_t begin = bins.tile_start[tile], end = bins.tile_start[tile + 1];
    const uint32_t stride = bins.interpolation_stride;
    for (uint32_t k = begin; k < end; ++k) {
      // Setup wrote these triangles long before (megabytes ago, out of every cache), and a
      // small triangle is rasterized in less time than a miss takes: fetch the setup and
      // the interpolation data (which may straddle cache lines) a few triangles ahead.
      if (k + kPrefetchTrianglesAhead < end) {
        const uint32_t ahead = bins.entries[k + kPrefetchTrianglesAhead];
        __builtin_prefetch(&bins.triangles[ahead]);
        __builtin_prefetch(&bins.bounds[ahead]);
        const float* varyings = bins.interpolation.data() + size_t(ahead) * stride;
        __builtin_prefetch(varyings);
        if (stride > 0) __builtin_prefetch(varyings + stride - 1);
      }
      const uint32_t index = bins.entries[k];
      const float* interpolation = bins.interpolation.data() + size_t(index) * stride;
      if constexpr (kSamples > 1)
        rasterize_triangle_samples<kSamples>(bins.triangles[index], bins.bounds[index],
                                             interpolation, rect, pattern, shade, batch);
      else
        rasterize_triangle(bins.triangles[index], bins.bounds[index], interpolation, rect, shade,
                           batch);
    }
  }
  if (batch.quad_count > 0) shade(batch);
}

}  // namespace shadelab
