#include "clipping.h"

#include <cmath>

namespace shadelab {

ClipPlanes make_clip_planes(float guard_ndc_left, float guard_ndc_right, float guard_ndc_bottom,
                            float guard_ndc_top) {
  ClipPlanes planes;
  planes.plane[0] = glm::vec4(0, 0, 1, 1);                  // z >= -w  (near)
  planes.plane[1] = glm::vec4(0, 0, -1, 1);                 // z <= w   (far)
  planes.plane[2] = glm::vec4(1, 0, 0, -guard_ndc_left);    // x >= left * w
  planes.plane[3] = glm::vec4(-1, 0, 0, guard_ndc_right);   // x <= right * w
  planes.plane[4] = glm::vec4(0, 1, 0, -guard_ndc_bottom);  // y >= bottom * w
  planes.plane[5] = glm::vec4(0, -1, 0, guard_ndc_top);     // y <= top * w
  return planes;
}

// The window-space parameter of `point` on the segment inside -> outside, measured along
// whichever of x and y the segment spans more of in NDC (Mesa's draw module picks the first
// that differs in clip space, which fails for an edge vertical on screen whose clip-space
// x still differs); when the two ends coincide on screen the clip-space t is as good as any.
static float window_space_t(const glm::vec4& inside, const glm::vec4& outside,
                            const glm::vec4& point, float clip_t) {
  float best_span = 0.0f;
  float t = clip_t;
  for (int k = 0; k < 2; ++k) {
    const float in_coord = inside[k] / inside.w;
    const float out_coord = outside[k] / outside.w;
    const float span = out_coord - in_coord;
    if (!std::isfinite(span) || !(std::fabs(span) > best_span)) continue;
    const float candidate = (point[k] / point.w - in_coord) / span;
    if (!std::isfinite(candidate)) continue;
    best_span = std::fabs(span);
    t = candidate;
  }
  return t;
}

static void intersect(const glm::vec4& plane, const ClipVertex& inside, const ClipVertex& outside,
                      float d_inside, float d_outside, uint32_t components,
                      const NoPerspectiveMask& noperspective, ClipVertex& out) {
  const float t = d_inside / (d_inside - d_outside);
  // (1 - t) a + t b rather than a + t (b - a): the difference of two vertices near
  // FLT_MAX overflows, the weighted sum does not.
  out.position = (1.0f - t) * inside.position + t * outside.position;
  // Put the new vertex exactly on the plane in the coordinate the plane constrains: with
  // both ends far out (1e30) the lerp alone cannot resolve the plane's position.
  for (int k = 0; k < 3; ++k)
    if (plane[k] != 0.0f) out.position[k] = -plane.w * out.position.w / plane[k];
  const float t_window = window_space_t(inside.position, outside.position, out.position, t);
  out.source = -1;
  for (uint32_t c = 0; c < components; ++c) {
    const float weight = noperspective[c] ? t_window : t;
    out.varyings[c] = inside.varyings[c] + weight * (outside.varyings[c] - inside.varyings[c]);
  }
}

void clip_triangle(const ClipPlanes& planes, const ClipVertex& a, const ClipVertex& b,
                   const ClipVertex& c, uint32_t components, const NoPerspectiveMask& noperspective,
                   ClippedPolygon& out) {
  // Sutherland-Hodgman, one plane at a time, ping-ponging between `out` and a scratch
  // polygon; the planes a triangle does not cross are skipped.
  const uint32_t crossed = clip_outcode(planes, a.position) | clip_outcode(planes, b.position) |
                           clip_outcode(planes, c.position);
  ClippedPolygon scratch;
  ClippedPolygon* current = &out;
  ClippedPolygon* next = &scratch;
  current->vertex_count = 3;
  current->vertex[0] = a;
  current->vertex[1] = b;
  current->vertex[2] = c;

  for (uint32_t p = 0; p < kClipPlaneCount && current->vertex_count >= 3; ++p) {
    if (!(crossed & (1u << p))) continue;
    const glm::vec4& plane = planes.plane[p];
    next->vertex_count = 0;
    const uint32_t n = current->vertex_count;
    for (uint32_t i = 0; i < n; ++i) {
      const ClipVertex& from = current->vertex[i];
      const ClipVertex& to = current->vertex[(i + 1) % n];
      const float d_from = plane_distance(plane, from.position);
      const float d_to = plane_distance(plane, to.position);
      const bool from_inside = d_from >= 0.0f;
      const bool to_inside = d_to >= 0.0f;
      // A convex polygon gains at most one vertex a plane; rounding can make a sliver
      // look non-convex, and such a sliver is dropped rather than overflow the polygon.
      const uint32_t adds = (from_inside ? 1u : 0u) + (from_inside != to_inside ? 1u : 0u);
      if (next->vertex_count + adds > kMaxClippedVertices) {
        out.vertex_count = 0;
        return;
      }
      if (from_inside) next->vertex[next->vertex_count++] = from;
      if (from_inside != to_inside) {
        ClipVertex& created = next->vertex[next->vertex_count++];
        if (from_inside)
          intersect(plane, from, to, d_from, d_to, components, noperspective, created);
        else
          intersect(plane, to, from, d_to, d_from, components, noperspective, created);
      }
    }
    std::swap(current, next);
  }
  if (current->vertex_count < 3) current->vertex_count = 0;
  if (current != &out) {
    out.vertex_count = current->vertex_count;
    for (uint32_t i = 0; i < current->vertex_count; ++i) out.vertex[i] = current->vertex[i];
  }
}

}  // namespace shadelab
