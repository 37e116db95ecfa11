// The hand-off between the tile rasterizer and the fragment stage.
// Takes: (filled by tile_rasterizer.h) quads of set-up triangles, each with its coverage and
// exact edge values.
// Produces: batches of up to kBatchQuads quads, each quad of one triangle, in primitive
// order per pixel.
// Guarantees: no two quads of a batch cover one pixel (QuadBatch::covers_pixels_of), so a
// batch's per-fragment operations can run in any lane order.
#pragma once

#include <array>
#include <cstdint>

#include "shadelab/core/kernel.h"
#include "triangle_setup.h"

namespace shadelab {

// Up to kBatchQuads quads, no two covering one pixel, each with its triangle and that
// triangle's interpolation data, its origin (even x, y), which lanes are covered, and each
// edge function's exact value at the quad's lane 0; a lane's value adds the edge's per-pixel
// steps (from the triangle, edge()) for its offset in the quad. Shading pads a partial batch
// first: the quads past quad_count repeat quad 0.
struct QuadBatch {
  uint32_t quad_count = 0;
  std::array<const TriangleSetup*, kBatchQuads> triangle{};
  std::array<const float*, kBatchQuads> interpolation{};
  std::array<int32_t, kBatchQuads> quad_x{}, quad_y{};
  uint16_t coverage = 0;                                   // bit l: lane l covered
  std::array<std::array<int64_t, kBatchQuads>, 3> edge{};  // edge[e][quad], at lane 0
  // Multisample draws only: each quad's covered samples, bit samples * i + s for sample s
  // of its lane i (4 lanes of up to 8 samples). A lane is covered where any of its are.
  // Not padded: the padding quads cover nothing.
  std::array<uint32_t, kBatchQuads> sample_coverage{};
  // The triangle every quad belongs to, or null when the batch is empty or mixed.
  const TriangleSetup* sole_triangle = nullptr;

  // Whether a quad at (x, y) covering `lanes` would cover a pixel one of the batch's quads
  // covers: the batch must be shaded first, so that each pixel sees its fragments in
  // primitive order. Quads that only share a place do not conflict: the triangles of a mesh
  // meet along edges, so consecutive small triangles often cover different pixels of one
  // quad, and every per-fragment operation touches only the covered lanes' pixels (helper
  // lanes write nothing). Without branches: the answer is a coin toss on such meshes.
  bool covers_pixels_of(int32_t x, int32_t y, uint32_t lanes) const {
    uint32_t shared = 0;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const uint32_t same_place =
          uint32_t(quad < quad_count) & uint32_t(quad_x[quad] == x) & uint32_t(quad_y[quad] == y);
      // Probability 1/2 tells GCC the choice is unpredictable: it selects (cmov) instead of
      // branching, which a mesh's coin tosses mispredict.
      shared |= __builtin_expect_with_probability(same_place, 1u, 0.5)
                    ? (uint32_t(coverage) >> (4 * quad)) & lanes
                    : 0u;
    }
    return shared != 0;
  }

  // Copies quad 0 into the quads past quad_count, so that shading reads every quad's data
  // with plain loads: selecting quad 0 per quad made the compiler gather from the batch,
  // and the gathers were a fifth of the small-triangle shading path.
  void pad() {
    for (uint32_t quad = quad_count; quad < kBatchQuads; ++quad) {
      triangle[quad] = triangle[0];
      interpolation[quad] = interpolation[0];
      quad_x[quad] = quad_x[0];
      quad_y[quad] = quad_y[0];
      for (int e = 0; e < 3; ++e) edge[e][quad] = edge[e][0];
    }
  }

  // Whether every quad is the same triangle's (a large triangle fills whole batches).
  bool one_triangle() const { return sole_triangle != nullptr; }

  void clear() {
    quad_count = 0;
    coverage = 0;
    sole_triangle = nullptr;
  }
};

}  // namespace shadelab
