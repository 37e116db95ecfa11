// The double-precision window-space triangle the interpolation and shader tests compare
// against: screen-space barycentrics from the edge functions of the unsnapped window
// vertices, and the distance to the nearest edge (which decides whether a pixel is too
// close to an edge for snapping to be ignored).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <glm/vec2.hpp>

namespace shadelab::testing {

// Twice the signed area of (0, a, b).
inline double cross(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

// A triangle's vertices in window space (pixels, y up), either winding.
struct WindowTriangle {
  std::array<glm::dvec2, 3> vertex;

  double twice_area() const { return cross(vertex[1] - vertex[0], vertex[2] - vertex[0]); }

  // b_i = E_i / (2 area), E_i the edge function of the edge opposite vertex i; signed
  // areas, so either winding works.
  std::array<double, 3> barycentrics(double px, double py) const {
    const double area = twice_area();
    std::array<double, 3> b;
    for (int i = 0; i < 3; ++i) {
      const glm::dvec2 a = vertex[(i + 1) % 3], c = vertex[(i + 2) % 3];
      b[i] = cross(c - a, glm::dvec2(px, py) - a) / area;
    }
    return b;
  }

  // Distance in pixels from (px, py) to the nearest edge; positive inside.
  double edge_distance(double px, double py) const {
    const std::array<double, 3> b = barycentrics(px, py);
    const double area = std::fabs(twice_area());
    double distance = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      const glm::dvec2 edge = vertex[(i + 2) % 3] - vertex[(i + 1) % 3];
      distance = std::min(distance, b[i] * area / std::hypot(edge.x, edge.y));
    }
    return distance;
  }
};

}  // namespace shadelab::testing
