// Exact window-space geometry of a clip-space triangle, in double precision, valid for any
// w (also for triangles that cross w = 0, which the projection alone would turn inside
// out): the ray cast's helper lanes and the comparison's edge distances and depths use it.
// With V_i the vertices in homogeneous window coordinates (X, Y, W) and l_i = V_j x V_k the
// line through the other two, a window point p = (x, y, 1) is sum_i (l_i . p / det V) V_i
// (Cramer's rule): those weights are the clip-space (perspective-correct) barycentrics
// scaled by 1 / w, all >= 0 exactly where the triangle covers p.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

// The viewport transform: x_window = offset_x + scale_x * x_ndc, y likewise.
struct WindowTransform {
  double scale_x = 1, scale_y = 1, offset_x = 0, offset_y = 0;

  glm::dvec3 homogeneous(const glm::dvec4& clip) const {
    return glm::dvec3(scale_x * clip.x + offset_x * clip.w, scale_y * clip.y + offset_y * clip.w,
                      clip.w);
  }
};

struct WindowTriangle {
  std::array<glm::dvec3, 3> vertex;  // homogeneous window coordinates
  std::array<glm::dvec3, 3> line;    // line[i] = vertex[j] x vertex[k], opposite vertex i
  double det = 0;                    // det(vertex[0], vertex[1], vertex[2])

  WindowTriangle(const WindowTransform& window, const std::array<glm::dvec4, 3>& clip) {
    for (int i = 0; i < 3; ++i) vertex[i] = window.homogeneous(clip[i]);
    for (int i = 0; i < 3; ++i) line[i] = glm::cross(vertex[(i + 1) % 3], vertex[(i + 2) % 3]);
    det = glm::dot(vertex[0], line[0]);
  }

  // The unnormalized weights l_i . p at window position (x, y).
  glm::dvec3 weights(double x, double y) const {
    const glm::dvec3 p(x, y, 1.0);
    return glm::dvec3(glm::dot(line[0], p), glm::dot(line[1], p), glm::dot(line[2], p));
  }

  // The perspective-correct barycentrics at (x, y) on the triangle's plane, inside or not;
  // the centroid where the plane is seen edge-on.
  glm::dvec3 barycentrics(double x, double y) const {
    const glm::dvec3 l = weights(x, y);
    const double sum = l[0] + l[1] + l[2];
    if (sum == 0 || !std::isfinite(sum)) return glm::dvec3(1.0 / 3.0);
    return l / sum;
  }
};

// Triangle `primitive` of a draw that keeps its clip-space vertices by vertex id (`clip`),
// each triangle's vertex ids (`triangles`) and its viewport (`window`): the ray cast's
// prepared draw and the geometry it hands the comparison.
template <class Draw>
WindowTriangle window_triangle(const Draw& draw, uint32_t primitive) {
  const std::array<uint32_t, 3>& corner = draw.triangles[primitive];
  return WindowTriangle(draw.window,
                        {draw.clip[corner[0]], draw.clip[corner[1]], draw.clip[corner[2]]});
}

}  // namespace shadelab::crosscheck

SHADELAB_API_END
