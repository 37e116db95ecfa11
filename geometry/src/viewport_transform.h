// The viewport transform and snapping: clip space to fixed-point window coordinates.
// Takes: a clip-space position and the draw's viewport and depth range.
// Produces: the position in window space, x and y snapped to 8 sub-pixel bits
// (fixed_point.h), z the window depth, and 1 / w.
// Guarantees: computed as llvmpipe computes it (NDC = clip * (1 / w), then one fused
// multiply-add), so snapped coordinates agree with it bit for bit; the vertex stage and the
// clipper's new vertices go through the same function, so a vertex snaps to the same point
// either way; a vertex that cannot be snapped is marked invalid, never wrapped.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/vec4.hpp>

#include "fixed_point.h"
#include "shadelab/core/state.h"

namespace shadelab {

// x_window = offset_x + scale_x * x_ndc, y likewise; z_window = depth_offset + depth_scale *
// z_ndc.
struct ViewportTransform {
  float scale_x, scale_y;           // width / 2, height / 2
  float offset_x, offset_y;         // x + width / 2, y + height / 2
  float depth_scale, depth_offset;  // (far - near) / 2, (near + far) / 2
};

// The transform of `state`'s viewport (its size resolved) and depth range (clamped).
inline ViewportTransform make_viewport_transform(const PipelineState& state) {
  const Viewport& viewport = state.viewport;
  const float width = float(viewport.width), height = float(viewport.height);
  return {width / 2,
          height / 2,
          float(viewport.x) + width / 2,
          float(viewport.y) + height / 2,
          (state.depth_range.far_value - state.depth_range.near_value) / 2,
          (state.depth_range.near_value + state.depth_range.far_value) / 2};
}

// A vertex after the viewport transform, snapped to the sub-pixel grid. The vertex stage
// computes it once per vertex for the triangles that need no clipping (a mesh vertex is
// shared by about six of them); the clipper's new vertices get it before setup. Both go
// through to_window(), so a vertex snaps to the same point either way.
struct WindowVertex {
  int32_t x, y;  // fixed point (geometry/src/fixed_point.h)
  float z;       // window depth
  float inv_w;   // 1 / w_clip
  bool valid;    // false: w <= 0, or too far out to snap (such a triangle is degenerate)
};

// Inline: the vertex stage calls it once per vertex, and a call returned the vertex
// through memory.
inline WindowVertex to_window(const ViewportTransform& viewport, const glm::vec4& p) {
  WindowVertex out{0, 0, 0.0f, 0.0f, false};
  // Clipping leaves w > 0 except for the degenerate vertex (0, 0, 0, 0), which passes
  // every plane at distance 0; its triangle has no area on screen.
  if (!(p.w > 0.0f)) return out;
  out.inv_w = 1.0f / p.w;
  // The viewport transform as llvmpipe computes it: NDC = clip * (1 / w), then one fused
  // multiply-add, so snapped coordinates agree with it bit for bit.
  const float xw = std::fma(p.x * out.inv_w, viewport.scale_x, viewport.offset_x);
  const float yw = std::fma(p.y * out.inv_w, viewport.scale_y, viewport.offset_y);
  out.z = std::fma(p.z * out.inv_w, viewport.depth_scale, viewport.depth_offset);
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

}  // namespace shadelab
