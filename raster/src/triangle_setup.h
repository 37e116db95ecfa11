// Triangle setup: the hand-off from the geometry front end to the tile rasterizer.
// Takes: triangles' vertices in window space (to_window(): the viewport transform and
// snapping) and varyings, their primitive ids and provoking vertices' values, and the
// draw's scissor and culling state; a block of up to kSetupLanes unclipped triangles at a
// time (decide_setup, then store_setup); a clipped triangle is a block of one lane.
// Produces: a TriangleSetup (the snapped vertices, facing, the tie rule per edge, depth and
// 1/w per vertex; edge functions derived from them by edge()), its PixelBounds inside the
// scissor, and the varyings' interpolation data where the caller keeps them, or the reason
// the triangle makes no fragments.
// Guarantees: vertices snapped to 8 sub-pixel bits (geometry/src/fixed_point.h); the triangle is
// stored counter-clockwise (positive area) with edge i opposite vertex i, so E_i / area2
// is vertex i's screen-space barycentric; the tie rule of docs/gl-rules.md (left edges and
// horizontal edges with the interior above are inclusive) is each edge's `min_covered`;
// flat varyings hold the provoking vertex's value, bit for bit.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>

#include <glm/vec4.hpp>

#include "fixed_point.h"
#include "sample_pattern.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/state.h"
#include "viewport_transform.h"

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
  // Which of the primitive's vertices (0 to 2, in its assembled order) each set-up vertex
  // is, two bits each (vertex i's at bit 2 i), kMadeByClipper for a vertex the clipper made:
  // what a trace shows of where a set-up vertex came from.
  uint8_t sources;

  static constexpr uint8_t kMadeByClipper = 3;
  // An unclipped triangle's, as assembled (0, 1, 2).
  static constexpr uint8_t kAssembledSources = 0 | 1 << 2 | 2 << 4;
  uint32_t source(int vertex) const { return (uint32_t(sources) >> (2 * vertex)) & 3u; }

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

// Each edge's exact change from a pixel's centre to each of the pattern's samples:
// steps[e][s] for edge e (edge()) and sample s.
using SampleSteps = std::array<std::array<int64_t, kMaxSamples>, 3>;
inline SampleSteps sample_steps(const TriangleSetup& tri, const SamplePattern& pattern) {
  SampleSteps steps{};
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction function = edge(tri, e);
    for (uint32_t s = 0; s < pattern.count; ++s)
      steps[e][s] = int64_t(function.a) * (pattern.x[s] - kSubpixelHalf) +
                    int64_t(function.b) * (pattern.y[s] - kSubpixelHalf);
  }
  return steps;
}

// What setup needs from the draw, decided once per draw.
struct SetupState {
  ViewportTransform viewport;
  PixelRect viewport_pixels;  // the viewport's pixels in the framebuffer
  PixelRect draw_pixels;      // those inside the scissor too: every fragment's bounds
  FrontFace front_face;
  CullMode cull;
  SamplePattern samples;  // the framebuffer's
  uint32_t components;    // varying floats per vertex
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

SetupState make_setup_state(const PipelineState& state, uint32_t framebuffer_width,
                            uint32_t framebuffer_height, uint32_t samples, uint32_t components,
                            const Qualifier* component_qualifiers);

// A triangle whose bounds hold at most kSampleTestedBounds pixels each way is rasterized at
// setup: one quad test (quad_lanes_outside on the quad at its bounds' corner). CoversNoSample
// is one that covers none of its samples, and is binned nowhere: on the dragon at 1080p a
// quarter of the triangles set up are such slivers between pixel centres, and each would
// otherwise cost a bin entry per tile and a pass of the tile rasterizer. The others keep
// their coverage (TriangleSetup::small_coverage). Larger triangles are always binned
// untested, because testing their samples here would be the rasterizer's work done twice.
inline constexpr int32_t kSampleTestedBounds = 2;
static_assert(kSampleTestedBounds <= 2, "setup tests the 2x2 pixels of one quad");
// A triangle whose bounds hold no pixel centre of the draw's pixels is there for the first of
// these that applies, the order GL's pipeline meets them in: OutsideViewport, its bounds
// miss the viewport's pixels in the framebuffer (where GL's clipping drops a triangle);
// BetweenPixelCenters, they meet them but hold none of their centres; OutsideScissor, the
// centres they hold are all outside the scissor.
enum class SetupResult : uint8_t {
  Rasterize,
  CoversNoSample,
  Culled,
  Degenerate,
  OutsideViewport,
  BetweenPixelCenters,
  OutsideScissor
};
// decide_setup counts down from OutsideScissor to select among the three.
static_assert(int(SetupResult::OutsideScissor) - int(SetupResult::BetweenPixelCenters) == 1 &&
              int(SetupResult::OutsideScissor) - int(SetupResult::OutsideViewport) == 2);

// Setup decides for this many triangles side by side: a mesh's triangles need no clipping
// and are decided in blocks (decide_setup), whose lanes the compiler runs as vector lanes.
inline constexpr uint32_t kSetupLanes = 8;
inline constexpr size_t kSetupResults = size_t(SetupResult::OutsideScissor) + 1;

// W triangles for decide_setup(), one per lane, as structures of arrays. In: each
// triangle's window vertices in their facing order and whether all three are valid
// (WindowVertex::valid). An invalid lane decides to Degenerate, but its coordinates too
// must lie in the guard band, as to_window()'s 0 for an invalid vertex and the zeros of
// an unfilled lane do, so that no arithmetic in decide_setup() overflows. Out: everything
// setup decides from the snapped positions alone.
template <uint32_t W>
struct SetupLanes {
  std::array<std::array<int32_t, W>, 3> x{}, y{};
  std::array<uint32_t, W> valid{};

  // Fills lane `lane` with a triangle's window vertices; it is valid when all three are.
  void load(uint32_t lane, std::array<const WindowVertex*, 3> window) {
    uint32_t all_valid = 1;
    for (int i = 0; i < 3; ++i) {
      x[i][lane] = window[i]->x;
      y[i][lane] = window[i]->y;
      all_valid &= uint32_t(window[i]->valid);
    }
    valid[lane] = all_valid;
  }

  std::array<uint32_t, W> result;  // a SetupResult
  // The stored order: vertices 1 and 2 trade places where the triangle is clockwise.
  std::array<std::array<int32_t, W>, 3> stored_x, stored_y;
  std::array<uint32_t, W> counter_clockwise;          // 1: the facing order was kept
  std::array<uint32_t, W> flags;                      // TriangleSetup::flags
  std::array<int64_t, W> twice_area;                  // positive in the stored order
  std::array<int32_t, W> min_x, min_y, max_x, max_y;  // pixel bounds inside draw_pixels
};

// Where the stored vertices came from (TriangleSetup::sources), from where the vertices in
// their facing order came from: a clockwise triangle's vertices 1 and 2 trade places.
constexpr uint32_t stored_sources(uint32_t facing_sources, bool counter_clockwise) {
  const uint32_t first = facing_sources & 3u, second = facing_sources >> 2 & 3u,
                 third = facing_sources >> 4 & 3u;
  return counter_clockwise ? facing_sources : first | third << 2 | second << 4;
}

// Decides every lane of `t` (SetupLanes). One loop over the lanes without a branch: the
// culling state is the draw's, and each lane's result is selected, so the loop runs as
// vector instructions (a mesh's windings, and whether its next triangle covers a sample,
// are coin tosses a branch would mispredict). kMultisample: the framebuffer has several
// samples (state.samples); for one, the sample is the centre, a constant.
template <uint32_t W, bool kMultisample>
[[gnu::always_inline]] inline void decide_setup(const SetupState& state, SetupLanes<W>& t) {
  const bool counter_clockwise_is_front = state.front_face == FrontFace::CounterClockwise;
  const bool cull_front = state.cull == CullMode::Front || state.cull == CullMode::FrontAndBack;
  const bool cull_back = state.cull == CullMode::Back || state.cull == CullMode::FrontAndBack;
  const PixelRect clip = state.draw_pixels, view = state.viewport_pixels;
  const int32_t view_empty = view.empty();
  const int32_t view_x0 = view.min_x * kSubpixelOne, view_x1 = (view.max_x + 1) * kSubpixelOne;
  const int32_t view_y0 = view.min_y * kSubpixelOne, view_y1 = (view.max_y + 1) * kSubpixelOne;
  // The samples' extent in their pixel. Read from the state for one sample too, the loop
  // no longer vectorized, and setup took twice as long.
  const int32_t lo_x = kMultisample ? state.samples.min_x : kSubpixelHalf;
  const int32_t hi_x = kMultisample ? state.samples.max_x : kSubpixelHalf;
  const int32_t lo_y = kMultisample ? state.samples.min_y : kSubpixelHalf;
  const int32_t hi_y = kMultisample ? state.samples.max_y : kSubpixelHalf;
  // A multisample triangle's samples are tested by the tile rasterizer only.
  constexpr int32_t tested_bounds = kMultisample ? 0 : kSampleTestedBounds;
  for (uint32_t lane = 0; lane < W; ++lane) {
    const int32_t x0 = t.x[0][lane], x1 = t.x[1][lane], x2 = t.x[2][lane];
    const int32_t y0 = t.y[0][lane], y1 = t.y[1][lane], y2 = t.y[2][lane];
    const int64_t twice_signed_area = int64_t(x1 - x0) * (y2 - y0) - int64_t(x2 - x0) * (y1 - y0);
    const bool counter_clockwise = twice_signed_area > 0;
    const bool front_facing = counter_clockwise == counter_clockwise_is_front;
    const bool culled = (front_facing & cull_front) | (!front_facing & cull_back);

    // Stored counter-clockwise: a clockwise triangle's vertices 1 and 2 trade places,
    // which flips the winding (flat varyings come from the provoking vertex, not from a
    // position, and are unaffected).
    const std::array<int32_t, 3> x{x0, counter_clockwise ? x1 : x2, counter_clockwise ? x2 : x1};
    const std::array<int32_t, 3> y{y0, counter_clockwise ? y1 : y2, counter_clockwise ? y2 : y1};
    t.twice_area[lane] = counter_clockwise ? twice_signed_area : -twice_signed_area;

    // The pixels with a sample within the vertices' bounds, inside draw_pixels. Pixel x's
    // samples lie from x * 256 + lo to x * 256 + hi (both 128 for one sample, the centre):
    // the first pixel whose last sample is at or after min is ceil((min - hi) / 256), the
    // last whose first is at or before max is floor((max - lo) / 256); arithmetic shifts
    // floor, also for the guard band's negative coordinates.
    const int32_t min_fx = std::min(x0, std::min(x1, x2)), max_fx = std::max(x0, std::max(x1, x2));
    const int32_t min_fy = std::min(y0, std::min(y1, y2)), max_fy = std::max(y0, std::max(y1, y2));
    const int32_t first_x = -((hi_x - min_fx) >> kSubpixelBits);
    const int32_t first_y = -((hi_y - min_fy) >> kSubpixelBits);
    const int32_t last_x = (max_fx - lo_x) >> kSubpixelBits;
    const int32_t last_y = (max_fy - lo_y) >> kSubpixelBits;
    const int32_t min_x = std::max(first_x, clip.min_x), min_y = std::max(first_y, clip.min_y);
    const int32_t max_x = std::min(last_x, clip.max_x), max_y = std::min(last_y, clip.max_y);
    // Edge i runs from vertex i + 1 to vertex i + 2. The tie rule, for a counter-clockwise
    // triangle (interior on the left of the edge's direction): left edges run downwards
    // (dy < 0); horizontal edges with the interior above run rightwards (dy == 0, dx > 0).
    // The small triangle's quad test, at the pixel of its bounds' lower left corner: lanes
    // past the bounds are off. Every coordinate difference here is below 2^30 + 2^19
    // (fixed_point.h), so the products are of two int32s.
    uint32_t flags = front_facing ? TriangleSetup::kFrontFacing : 0u;
    uint32_t covered = (max_x > min_x ? 0b1111u : 0b0101u) & (max_y > min_y ? 0b1111u : 0b0011u);
    const int32_t px = min_x * kSubpixelOne + kSubpixelHalf;
    const int32_t py = min_y * kSubpixelOne + kSubpixelHalf;
    for (int i = 0; i < 3; ++i) {
      const int s = (i + 1) % 3, e = (i + 2) % 3;
      const int32_t dx = x[e] - x[s], dy = y[e] - y[s];
      const uint32_t inclusive = uint32_t(dy < 0) | (uint32_t(dy == 0) & uint32_t(dx > 0));
      flags |= inclusive * (uint32_t(TriangleSetup::kInclusiveEdge0) << i);
      // edge(): a = -dy, b = dx, less min_covered (1 on an exclusive edge).
      const int64_t value =
          int64_t(-dy) * (px - x[s]) + int64_t(dx) * (py - y[s]) - int64_t(1u - inclusive);
      covered &=
          ~quad_lanes_outside(value, int64_t(-dy) * kSubpixelOne, int64_t(dx) * kSubpixelOne);
    }
    // Bitwise, not short-circuit, operators: a branch in the loop would keep it scalar.
    const bool empty = (min_x > max_x) | (min_y > max_y);
    const bool small = (max_x - min_x < tested_bounds) & (max_y - min_y < tested_bounds);
    covered = small ? covered : 0u;
    t.flags[lane] = flags | covered << TriangleSetup::kSmallCoverageShift;

    // The first reason that applies, this one's precedence (docs/gl-rules.md, "Counting"):
    // degenerate, culled, no pixel, covers no sample. An empty one's
    // is selected by arithmetic: with bools and selects here, GCC no longer vectorizes the
    // loop.
    uint32_t result = uint32_t(SetupResult::Rasterize);
    result = (small & (covered == 0)) ? uint32_t(SetupResult::CoversNoSample) : result;
    // Empty bounds: outside the viewport's pixels in the framebuffer, or between their pixel
    // centres, or else outside the scissor (SetupResult).
    const int32_t outside = view_empty | int32_t(max_fx <= view_x0) | int32_t(min_fx >= view_x1) |
                            int32_t(max_fy <= view_y0) | int32_t(min_fy >= view_y1);
    const int32_t between = int32_t(std::max(first_x, view.min_x) > std::min(last_x, view.max_x)) |
                            int32_t(std::max(first_y, view.min_y) > std::min(last_y, view.max_y));
    const uint32_t missed =
        uint32_t(int32_t(SetupResult::OutsideScissor) - between - outside * (2 - between));
    result = empty ? missed : result;
    result = culled ? uint32_t(SetupResult::Culled) : result;
    result = ((t.valid[lane] == 0) | (twice_signed_area == 0)) ? uint32_t(SetupResult::Degenerate)
                                                               : result;
    t.result[lane] = result;
    t.counter_clockwise[lane] = counter_clockwise;
    for (int i = 0; i < 3; ++i) {
      t.stored_x[i][lane] = x[i];
      t.stored_y[i][lane] = y[i];
    }
    t.min_x[lane] = min_x;
    t.min_y[lane] = min_y;
    t.max_x[lane] = max_x;
    t.max_y[lane] = max_y;
  }
}

// Completes lane `lane` of `t`, which decide_setup() found to Rasterize: `window` and
// `varyings` are its vertices in facing order (as `t` got them), `facing_sources` where they
// came from (TriangleSetup::sources, in that order); flat varyings take `provoking_varyings`.
// Fills `out` and `pixel_rect`, and writes 3 * components floats at `interpolation`.
template <uint32_t W>
[[gnu::always_inline]] inline void store_setup(
    const SetupState& state, const SetupLanes<W>& t, uint32_t lane,
    std::array<const WindowVertex*, 3> window, std::array<const float*, 3> varyings,
    const float* provoking_varyings, uint32_t primitive_id, uint32_t facing_sources,
    TriangleSetup& out, PixelBounds& pixel_rect, float* interpolation) {
  // The stored order, selected rather than branched on (decide_setup).
  const bool counter_clockwise = t.counter_clockwise[lane];
  const int second = counter_clockwise ? 1 : 2, third = 3 - second;
  const std::array<const WindowVertex*, 3> corner{window[0], window[second], window[third]};
  for (int i = 0; i < 3; ++i) {
    out.x[i] = t.stored_x[i][lane];
    out.y[i] = t.stored_y[i][lane];
    out.z[i] = corner[i]->z;
    out.inv_w[i] = corner[i]->inv_w;
  }
  // Here, not in decide_setup: a division under a condition keeps its loop scalar.
  out.inv_twice_area = float(1.0 / double(t.twice_area[lane]));
  out.primitive_id = primitive_id;
  out.flags = uint8_t(t.flags[lane]);
  out.sources = uint8_t(stored_sources(facing_sources, counter_clockwise));
  pixel_rect =
      PixelBounds::of(PixelRect{t.min_x[lane], t.min_y[lane], t.max_x[lane], t.max_y[lane]});

  // Interpolation data: f0, then d1 = f1 - f0 and d2 = f2 - f0, so that a varying whose
  // three values are equal interpolates to exactly f0 (both differences are zero).
  const uint32_t n = state.components;
  float* f0 = interpolation;
  float* d1 = f0 + n;
  float* d2 = d1 + n;
  const float* a0 = varyings[0];
  const float* a1 = varyings[second];
  const float* a2 = varyings[third];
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
}

}  // namespace shadelab
