#include "shadelab/raster/triangle_setup.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "shadelab/raster/fixed_point.h"

namespace shadelab {

SetupState make_setup_state(const PipelineState& state, uint32_t framebuffer_width,
                            uint32_t framebuffer_height, uint32_t components,
                            const Qualifier* component_qualifiers) {
  SetupState setup{};
  const Viewport& viewport = state.viewport;
  const float width = float(viewport.width);
  const float height = float(viewport.height);
  setup.viewport_scale_x = width / 2;
  setup.viewport_scale_y = height / 2;
  setup.viewport_offset_x = float(viewport.x) + width / 2;
  setup.viewport_offset_y = float(viewport.y) + height / 2;
  setup.depth_scale = (state.depth_range.far_value - state.depth_range.near_value) / 2;
  setup.depth_offset = (state.depth_range.near_value + state.depth_range.far_value) / 2;

  // Clipping to -w <= x, y <= w is what limits fragments to the viewport in GL; the
  // rasterizer does it here instead, with the scissor and the framebuffer's edges.
  PixelRect rect{
      std::max(viewport.x, 0), std::max(viewport.y, 0),
      int32_t(std::min<int64_t>(int64_t(viewport.x) + viewport.width, framebuffer_width) - 1),
      int32_t(std::min<int64_t>(int64_t(viewport.y) + viewport.height, framebuffer_height) - 1)};
  if (state.scissor) {
    const ScissorRect& s = *state.scissor;
    rect.min_x = std::max(rect.min_x, s.x);
    rect.min_y = std::max(rect.min_y, s.y);
    rect.max_x = int32_t(std::min<int64_t>(rect.max_x, int64_t(s.x) + s.width - 1));
    rect.max_y = int32_t(std::min<int64_t>(rect.max_y, int64_t(s.y) + s.height - 1));
  }
  setup.scissor = rect;
  setup.front_face = state.rasterizer.front_face;
  setup.cull = state.rasterizer.cull;
  setup.components = components;
  for (uint32_t c = 0; c < components; ++c) setup.qualifier[c] = component_qualifiers[c];
  return setup;
}

// Whether any pixel centre of `bounds` (at most 2x2 pixels) passes every edge, the tie rule
// included: the rasterizer's quad test (quad_lanes_outside) on the quad at the bounds'
// corner, whatever its alignment.
static bool covers_a_sample(const TriangleSetup& tri, const PixelRect& bounds) {
  // Lanes past the bounds are off.
  uint32_t lanes = (bounds.max_x > bounds.min_x ? 0b1111u : 0b0101u) &
                   (bounds.max_y > bounds.min_y ? 0b1111u : 0b0011u);
  const int64_t px = pixel_center_fixed(bounds.min_x), py = pixel_center_fixed(bounds.min_y);
  for (int e = 0; e < 3; ++e) {
    const EdgeFunction edge = shadelab::edge(tri, e);
    lanes &= ~quad_lanes_outside(evaluate_edge(edge, px, py) - edge.min_covered, edge.step_x(),
                                 edge.step_y());
  }
  return lanes != 0;
}

WindowVertex to_window(const SetupState& state, const glm::vec4& p) {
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

SetupResult setup_triangle(const SetupState& state, std::array<const WindowVertex*, 3> window,
                           std::array<const float*, 3> varyings, const float* provoking_varyings,
                           uint32_t primitive_id, TriangleSetup& out, PixelBounds& pixel_rect,
                           std::vector<float>& arena) {
  std::array<int32_t, 3> fx, fy;
  std::array<float, 3> z, inv_w;
  for (int i = 0; i < 3; ++i) {
    if (!window[i]->valid) return SetupResult::Degenerate;
    fx[i] = window[i]->x;
    fy[i] = window[i]->y;
    z[i] = window[i]->z;
    inv_w[i] = window[i]->inv_w;
  }

  int64_t twice_area =
      int64_t(fx[1] - fx[0]) * (fy[2] - fy[0]) - int64_t(fx[2] - fx[0]) * (fy[1] - fy[0]);
  if (twice_area == 0) return SetupResult::Degenerate;

  const bool counter_clockwise = twice_area > 0;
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

  // Store counter-clockwise: swapping vertices 1 and 2 flips the winding; flat varyings
  // are unaffected because they come from `provoking_varyings`, not from a position.
  if (!counter_clockwise) {
    std::swap(varyings[1], varyings[2]);
    std::swap(fx[1], fx[2]);
    std::swap(fy[1], fy[2]);
    std::swap(z[1], z[2]);
    std::swap(inv_w[1], inv_w[2]);
    twice_area = -twice_area;
  }

  out.x = fx;
  out.y = fy;
  out.inv_w = inv_w;
  out.z = z;
  out.inv_twice_area = float(1.0 / double(twice_area));
  out.primitive_id = primitive_id;
  out.flags = front_facing ? TriangleSetup::kFrontFacing : 0;
  for (int i = 0; i < 3; ++i) {
    // The tie rule, for edge i of a counter-clockwise triangle (interior on the left of
    // the edge's direction): left edges run downwards (dy < 0); horizontal edges with the
    // interior above run rightwards (dy == 0, dx > 0).
    const int s = (i + 1) % 3, e = (i + 2) % 3;
    const int32_t dx = fx[e] - fx[s], dy = fy[e] - fy[s];
    if (dy < 0 || (dy == 0 && dx > 0)) out.flags |= uint8_t(TriangleSetup::kInclusiveEdge0 << i);
  }
  const PixelRect bounds = pixel_bounds(out, state.scissor);
  if (bounds.empty()) return SetupResult::OutsideScissor;
  if (bounds.max_x - bounds.min_x < kSampleTestedBounds &&
      bounds.max_y - bounds.min_y < kSampleTestedBounds && !covers_a_sample(out, bounds))
    return SetupResult::CoversNoSample;
  pixel_rect = PixelBounds::of(bounds);

  // Interpolation data: f0, then d1 = f1 - f0 and d2 = f2 - f0, so that a varying whose
  // three values are equal interpolates to exactly f0 (both differences are zero).
  const uint32_t n = state.components;
  const size_t offset = arena.size();
  arena.resize(offset + 3 * size_t(n));
  float* f0 = arena.data() + offset;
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
