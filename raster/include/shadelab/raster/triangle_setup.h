// Triangle setup: the hand-off from the geometry front end to the tile rasterizer.
// Takes: one (possibly clipped) triangle's vertices in window space (to_window(): the
// viewport transform and snapping) and varyings, its primitive id and provoking vertex's
// values, and the draw's scissor and culling state.
// Produces: a TriangleSetup (the snapped vertices, facing, the tie rule per edge, depth and
// 1/w per vertex; edge functions derived from them by edge()), its PixelBounds inside the
// scissor, and the varyings' interpolation data where the caller keeps them, or the reason
// the triangle makes no fragments.
// Guarantees: vertices snapped to 8 sub-pixel bits (raster/fixed_point.h); the triangle is
// stored counter-clockwise (positive area) with edge i opposite vertex i, so E_i / area2
// is vertex i's screen-space barycentric; the tie rule of GL_RULES.md (left edges and
// horizontal edges with the interior above are inclusive) is each edge's `min_covered`;
// flat varyings hold the provoking vertex's value, bit for bit.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/raster/fixed_point.h"

SHADELAB_API_BEGIN

namespace shadelab {

// E(x, y) = a (px - x0) + b (py - y0) at the fixed-point sample position (px, py) of pixel
// (x, y), with (x0, y0) the edge's start vertex; positive inside.
struct EdgeFunction {
  int32_t a;            // y_start - y_end
  int32_t b;            // x_end - x_start
  int32_t x0, y0;       // the edge's start vertex, fixed point
  int32_t min_covered;  // 0 for inclusive edges (E >= 0 covers), 1 for exclusive (E > 0)

  // E's change from one pixel's sample to the next one's, to the right and upwards.
  int64_t step_x() const { return int64_t(a) * kSubpixelOne; }
  int64_t step_y() const { return int64_t(b) * kSubpixelOne; }
};

inline int64_t evaluate_edge(const EdgeFunction& e, int64_t px, int64_t py) {
  return int64_t(e.a) * (px - e.x0) + int64_t(e.b) * (py - e.y0);
}

// The lanes of a 2x2 quad (lane 0 at pixel (x, y), 1 at (x + 1, y), 2 at (x, y + 1), 3 at
// (x + 1, y + 1)) that one edge leaves out: bit l is set where lane l's value is below 0.
// `value` is the edge at lane 0 less its min_covered (so the tie rule is >= 0); `step_x`
// and `step_y` are its change per pixel. Without branches: for a small triangle's quads
// the answer is a coin toss, and a mispredicted branch costs more than the four tests.
inline uint32_t quad_lanes_outside(int64_t value, int64_t step_x, int64_t step_y) {
  return uint32_t(value < 0) | uint32_t(value + step_x < 0) << 1 |
         uint32_t(value + step_y < 0) << 2 | uint32_t(value + step_x + step_y < 0) << 3;
}

// A set-up triangle: one 64-byte cache line, because setup writes one per triangle and
// every tile it touches reads it back (on the dragon, 871k of them, each a pixel or two:
// the rasterizer's time goes to bringing these lines in). Edge functions are derived from
// the snapped vertices where they are used (edge()); the pixel bounds are kept beside the
// triangle (PixelBounds).
struct alignas(64) TriangleSetup {
  std::array<int32_t, 3> x, y;  // snapped window vertices, fixed point, counter-clockwise
  std::array<float, 3> inv_w;   // 1 / w_clip of each vertex
  std::array<float, 3> z;       // window depth of each vertex
  float inv_twice_area;         // 1 / (twice the area in fixed units squared)
  uint32_t primitive_id;        // gl_PrimitiveID of the original primitive
  uint8_t flags;  // kInclusiveEdge0 << i for edge i, kFrontFacing, a small triangle's coverage

  static constexpr uint8_t kInclusiveEdge0 = 1u;
  static constexpr uint8_t kFrontFacing = 1u << 3;
  // A triangle whose pixel bounds are at most kSampleTestedBounds pixels each way has its
  // samples tested at setup, and the top four bits of `flags` keep which of its bounds'
  // pixels it covers: bit 0 the bounds' lower left pixel, 1 the one to its right, 2 the one
  // above it, 3 the one above and right. The tile rasterizer then places its quads without
  // an edge test. Zero for a larger triangle (a small one that covers nothing is never
  // binned).
  static constexpr uint32_t kSmallCoverageShift = 4;

  bool front_facing() const { return flags & kFrontFacing; }
  uint32_t small_coverage() const { return uint32_t(flags) >> kSmallCoverageShift; }
};
static_assert(sizeof(TriangleSetup) == 64, "a set-up triangle is one cache line");

// Edge i, opposite vertex i: from vertex i + 1 to vertex i + 2.
inline EdgeFunction edge(const TriangleSetup& tri, int i) {
  const int s = (i + 1) % 3, e = (i + 2) % 3;
  return EdgeFunction{tri.y[s] - tri.y[e], tri.x[e] - tri.x[s], tri.x[s], tri.y[s],
                      (tri.flags & (TriangleSetup::kInclusiveEdge0 << i)) ? 0 : 1};
}

// The window rectangle a draw may touch: viewport, scissor and framebuffer intersected.
struct PixelRect {
  int32_t min_x, min_y, max_x, max_y;  // inclusive; empty when min > max
  bool empty() const { return min_x > max_x || min_y > max_y; }
};

// What setup needs from the draw, decided once per draw.
struct SetupState {
  float viewport_scale_x, viewport_scale_y;    // width / 2, height / 2
  float viewport_offset_x, viewport_offset_y;  // x + width / 2, y + height / 2
  float depth_scale, depth_offset;             // (far - near) / 2, (near + far) / 2
  PixelRect scissor;
  FrontFace front_face;
  CullMode cull;
  uint32_t components;  // varying floats per vertex
  // Interpolation mode per component after the draw's overrides.
  std::array<Qualifier, kMaxVaryingComponents> qualifier;
};

// A triangle's pixel rectangle in 16 bits a side: setup stores it beside the triangle
// (TileBins::bounds), so that binning and the tiles place a triangle by reading 8 bytes
// instead of its 64 and recomputing them. Setup's bounds lie inside the draw's scissor,
// hence inside the framebuffer, whose pixels 16 bits hold (tile_bins.cpp checks).
struct PixelBounds {
  int16_t min_x, min_y, max_x, max_y;

  // `rect` must not be empty and must lie inside a framebuffer.
  static PixelBounds of(const PixelRect& rect) {
    return PixelBounds{int16_t(rect.min_x), int16_t(rect.min_y), int16_t(rect.max_x),
                       int16_t(rect.max_y)};
  }
  PixelRect rect() const { return PixelRect{min_x, min_y, max_x, max_y}; }
  // The bounds inside `clip`.
  PixelRect within(const PixelRect& clip) const {
    return PixelRect{std::max<int32_t>(min_x, clip.min_x), std::max<int32_t>(min_y, clip.min_y),
                     std::min<int32_t>(max_x, clip.max_x), std::min<int32_t>(max_y, clip.max_y)};
  }
};

// The pixels whose centres lie within the snapped vertices' bounds, inside `clip`.
inline PixelRect pixel_bounds(const TriangleSetup& tri, const PixelRect& clip) {
  const int32_t min_fx = std::min({tri.x[0], tri.x[1], tri.x[2]});
  const int32_t max_fx = std::max({tri.x[0], tri.x[1], tri.x[2]});
  const int32_t min_fy = std::min({tri.y[0], tri.y[1], tri.y[2]});
  const int32_t max_fy = std::max({tri.y[0], tri.y[1], tri.y[2]});
  // Pixel x's centre is x * 256 + 128: the first centre at or after min is
  // ceil((min - 128) / 256), the last at or before max is floor((max - 128) / 256);
  // arithmetic shifts floor, also for the guard band's negative coordinates.
  return PixelRect{std::max(-((kSubpixelHalf - min_fx) >> kSubpixelBits), clip.min_x),
                   std::max(-((kSubpixelHalf - min_fy) >> kSubpixelBits), clip.min_y),
                   std::min((max_fx - kSubpixelHalf) >> kSubpixelBits, clip.max_x),
                   std::min((max_fy - kSubpixelHalf) >> kSubpixelBits, clip.max_y)};
}

SetupState make_setup_state(const PipelineState& state, uint32_t framebuffer_width,
                            uint32_t framebuffer_height, uint32_t components,
                            const Qualifier* component_qualifiers);

// A vertex after the viewport transform, snapped to the sub-pixel grid. The vertex stage
// computes it once per vertex for the triangles that need no clipping (a mesh vertex is
// shared by about six of them); the clipper's new vertices get it before setup. Both go
// through to_window(), so a vertex snaps to the same point either way.
struct WindowVertex {
  int32_t x, y;  // fixed point (raster/fixed_point.h)
  float z;       // window depth
  float inv_w;   // 1 / w_clip
  bool valid;    // false: w <= 0, or too far out to snap (such a triangle is degenerate)
};

// Inline: the vertex stage calls it once per vertex, and a call returned the vertex
// through memory.
inline WindowVertex to_window(const SetupState& state, const glm::vec4& p) {
  WindowVertex out{0, 0, 0.0f, 0.0f, false};
  // Clipping leaves w > 0 except for the degenerate vertex (0, 0, 0, 0), which passes
  // every plane at distance 0; its triangle has no area on screen.
  if (!(p.w > 0.0f)) return out;
  out.inv_w = 1.0f / p.w;
  // The viewport transform as llvmpipe computes it: NDC = clip * (1 / w), then one fused
  // multiply-add, so snapped coordinates agree with it bit for bit.
  const float xw = std::fma(p.x * out.inv_w, state.viewport_scale_x, state.viewport_offset_x);
  const float yw = std::fma(p.y * out.inv_w, state.viewport_scale_y, state.viewport_offset_y);
  out.z = std::fma(p.z * out.inv_w, state.depth_scale, state.depth_offset);
  // After clipping every vertex is inside the guard band, give or take the clipper's
  // rounding (the slack); anything else (a w so small that 1/w overflows) cannot be
  // snapped within the bit budget and is dropped as degenerate.
  const float limit = kGuardBandPixels + kGuardBandSlackPixels;
  if (!(std::fabs(xw) <= limit && std::fabs(yw) <= limit && std::isfinite(out.z))) return out;
  out.x = snap_to_subpixel(xw);
  out.y = snap_to_subpixel(yw);
  out.valid = true;
  return out;
}

// A triangle whose bounds hold at most kSampleTestedBounds pixels each way is rasterized at
// setup: one quad test (covered_samples). CoversNoSample is one that covers none of its
// samples, and is binned nowhere: on the dragon at 1080p a quarter of the triangles set
// up are such slivers between pixel centres, and each would otherwise cost a bin entry
// per tile and a pass of the tile rasterizer. The others keep their coverage
// (TriangleSetup::small_coverage). Larger triangles are always binned untested, because
// testing their samples here would be the rasterizer's work done twice.
inline constexpr int32_t kSampleTestedBounds = 2;
static_assert(kSampleTestedBounds <= 2, "covered_samples tests the 2x2 pixels of one quad");
enum class SetupResult : uint8_t { Rasterize, CoversNoSample, Culled, Degenerate, OutsideScissor };

// The pixel centres of `bounds` (at most 2x2 pixels) that pass every edge, the tie rule
// included, as TriangleSetup::small_coverage keeps them: the rasterizer's quad test
// (quad_lanes_outside) on the quad at the bounds' corner, whatever its alignment.
inline uint32_t covered_samples(const TriangleSetup& tri, const PixelRect& bounds) {
  // Lanes past the bounds are off.
  uint32_t lanes = (bounds.max_x > bounds.min_x ? 0b1111u : 0b0101u) &
                   (bounds.max_y > bounds.min_y ? 0b1111u : 0b0011u);
  const int64_t px = pixel_center_fixed(bounds.min_x), py = pixel_center_fixed(bounds.min_y);
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction edge = shadelab::edge(tri, e);
    lanes &= ~quad_lanes_outside(evaluate_edge(edge, px, py) - edge.min_covered, edge.step_x(),
                                 edge.step_y());
  }
  return lanes;
}

// Sets up triangle (window[0], window[1], window[2]) in its facing order, `varyings[i]`
// being vertex i's; flat varyings take `provoking_varyings`. On Rasterize, fills `out`,
// sets `pixel_rect` to its pixel bounds inside the scissor and writes 3 * components floats at
// `interpolation`; on any other result `out` means nothing and the rest is untouched.
// Inline: it runs once per triangle, and as a call in another translation unit its
// arguments went through the stack, where reloading them stalled on store forwarding (a
// quarter of the primitive loop's time on the dragon, perf annotate).
[[gnu::always_inline]] inline SetupResult setup_triangle(
    const SetupState& state, std::array<const WindowVertex*, 3> window,
    std::array<const float*, 3> varyings, const float* provoking_varyings, uint32_t primitive_id,
    TriangleSetup& out, PixelBounds& pixel_rect, float* interpolation) {
  if (!(uint32_t(window[0]->valid) & uint32_t(window[1]->valid) & uint32_t(window[2]->valid)))
    return SetupResult::Degenerate;
  const int64_t twice_signed_area =
      int64_t(window[1]->x - window[0]->x) * (window[2]->y - window[0]->y) -
      int64_t(window[2]->x - window[0]->x) * (window[1]->y - window[0]->y);
  if (twice_signed_area == 0) return SetupResult::Degenerate;

  const bool counter_clockwise = twice_signed_area > 0;
  const bool front_facing = counter_clockwise == (state.front_face == FrontFace::CounterClockwise);
  switch (state.cull) {
    case CullMode::None:
      break;
    case CullMode::Front:
      if (front_facing) return SetupResult::Culled;
      break;
    case CullMode::Back:
      if (!front_facing) return SetupResult::Culled;
      break;
    case CullMode::FrontAndBack:
      return SetupResult::Culled;
  }

  // Store counter-clockwise: a clockwise triangle's vertices 1 and 2 trade places, which
  // flips the winding; flat varyings are unaffected because they come from
  // `provoking_varyings`, not from a position. Selected, not branched on: without culling
  // the winding of a mesh's next triangle is a coin toss.
  const int second = counter_clockwise ? 1 : 2, third = 3 - second;
  const std::array<const WindowVertex*, 3> corner{window[0], window[second], window[third]};
  varyings = {varyings[0], varyings[second], varyings[third]};
  for (int i = 0; i < 3; ++i) {
    out.x[i] = corner[i]->x;
    out.y[i] = corner[i]->y;
    out.z[i] = corner[i]->z;
    out.inv_w[i] = corner[i]->inv_w;
  }
  out.inv_twice_area =
      float(1.0 / double(counter_clockwise ? twice_signed_area : -twice_signed_area));
  out.primitive_id = primitive_id;
  uint32_t flags = front_facing ? TriangleSetup::kFrontFacing : 0;
  for (int i = 0; i < 3; ++i) {
    // The tie rule, for edge i of a counter-clockwise triangle (interior on the left of
    // the edge's direction): left edges run downwards (dy < 0); horizontal edges with the
    // interior above run rightwards (dy == 0, dx > 0).
    const int s = (i + 1) % 3, e = (i + 2) % 3;
    const int32_t dx = out.x[e] - out.x[s], dy = out.y[e] - out.y[s];
    const uint32_t inclusive = uint32_t(dy < 0) | (uint32_t(dy == 0) & uint32_t(dx > 0));
    flags |= inclusive * (uint32_t(TriangleSetup::kInclusiveEdge0) << i);
  }
  out.flags = uint8_t(flags);
  const PixelRect bounds = pixel_bounds(out, state.scissor);
  if (bounds.empty()) return SetupResult::OutsideScissor;
  if (bounds.max_x - bounds.min_x < kSampleTestedBounds &&
      bounds.max_y - bounds.min_y < kSampleTestedBounds) {
    const uint32_t covered = covered_samples(out, bounds);
    if (covered == 0) return SetupResult::CoversNoSample;
    out.flags = uint8_t(flags | covered << TriangleSetup::kSmallCoverageShift);
  }
  pixel_rect = PixelBounds::of(bounds);

  // Interpolation data: f0, then d1 = f1 - f0 and d2 = f2 - f0, so that a varying whose
  // three values are equal interpolates to exactly f0 (both differences are zero).
  const uint32_t n = state.components;
  float* f0 = interpolation;
  float* d1 = f0 + n;
  float* d2 = d1 + n;
  const float* a0 = varyings[0];
  const float* a1 = varyings[1];
  const float* a2 = varyings[2];
  for (uint32_t c = 0; c < n; ++c) {
    if (state.qualifier[c] == Qualifier::Flat) {
      f0[c] = provoking_varyings[c];
      d1[c] = 0.0f;
      d2[c] = 0.0f;
    } else {
      f0[c] = a0[c];
      d1[c] = a1[c] - a0[c];
      d2[c] = a2[c] - a0[c];
    }
  }
  return SetupResult::Rasterize;
}

}  // namespace shadelab

SHADELAB_API_END
