// Clipping in homogeneous clip space.
// Takes: a triangle's three clip-space vertices with their varyings, and the planes to
// clip against: -w <= z <= w always, and x/y only at the guard band (geometry/src/fixed_point.h),
// since the rasterizer restricts x/y to the viewport itself.
// Produces: a convex polygon (a triangle fan around its first vertex) of up to
// kMaxClippedVertices vertices, in the input's winding order.
// Guarantees: a new vertex on edge (inside a, outside b) is a + t (b - a) with
// t = d_a / (d_a - d_b) (evaluated as (1 - t) a + t b), always computed from the inside vertex so
// that an edge shared by two triangles gets bit-identical new vertices, and set exactly onto the
// plane in the coordinate the plane constrains; smooth varyings use t (which keeps them
// perspective-correct); noperspective varyings use t recomputed in window space, as
// Mesa's draw module does (along the axis the edge spans most on screen); flat varyings
// are not touched here: every piece of a clipped
// triangle takes them from the original provoking vertex. Vertices with w <= 0 lie
// outside -w <= z <= w and so are always clipped away, never divided by.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec4.hpp>

#include "shadelab/core/kernel.h"

namespace shadelab {

// Clip planes as (a, b, c, d): a point is inside when a x + b y + c z + d w >= 0.
inline constexpr uint32_t kClipPlaneCount = 6;  // near, far, left, right, bottom, top
// Each plane can add at most one vertex to a convex polygon.
inline constexpr uint32_t kMaxClippedVertices = 3 + kClipPlaneCount;

struct ClipPlanes {
  std::array<glm::vec4, kClipPlaneCount> plane;
};

// Near and far at -w <= z <= w; left/right/bottom/top at the NDC extents whose window
// coordinates reach the guard band of this viewport.
ClipPlanes make_clip_planes(float guard_ndc_left, float guard_ndc_right, float guard_ndc_bottom,
                            float guard_ndc_top);

// The signed distance of clip position `p` from `plane` (in w units); >= 0 inside.
inline float plane_distance(const glm::vec4& plane, const glm::vec4& p) {
  return plane.x * p.x + plane.y * p.y + plane.z * p.z + plane.w * p.w;
}

// Bit i set: the vertex is outside plane i (or a coordinate is NaN). Inline: the vertex
// stage computes it for every vertex.
inline uint32_t clip_outcode(const ClipPlanes& planes, const glm::vec4& position) {
  uint32_t code = 0;
  for (uint32_t i = 0; i < kClipPlaneCount; ++i)
    if (!(plane_distance(planes.plane[i], position) >= 0.0f)) code |= 1u << i;
  return code;
}

struct ClipVertex {
  glm::vec4 position;
  std::array<float, kMaxVaryingComponents> varyings;
  int source = -1;  // which of the triangle's vertices this is (0 to 2), or -1: a new one
};

struct ClippedPolygon {
  uint32_t vertex_count = 0;  // 0 when nothing is left; otherwise 3 or more
  std::array<ClipVertex, kMaxClippedVertices> vertex;
};

// Which components interpolate in window space (noperspective) rather than clip space.
using NoPerspectiveMask = std::array<bool, kMaxVaryingComponents>;

// Clips the triangle (a, b, c); `components` varyings per vertex.
void clip_triangle(const ClipPlanes& planes, const ClipVertex& a, const ClipVertex& b,
                   const ClipVertex& c, uint32_t components, const NoPerspectiveMask& noperspective,
                   ClippedPolygon& out);

}  // namespace shadelab
