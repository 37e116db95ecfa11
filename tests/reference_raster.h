// An independent reference for coverage: the textbook rule, evaluated per pixel with
// 64-bit integers on vertices given directly in fixed point (1/256 pixel), without any of
// the library's incremental stepping, binning or quads.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/vec4.hpp>

namespace shadelab::testing {

struct FixedPoint {
  int64_t x, y;  // window coordinates in 1/256 pixel, y up
};

// The fixed-point position of window coordinate (x, y): rounded to the nearest 1/256 pixel.
inline FixedPoint snap(double x, double y) {
  return FixedPoint{int64_t(std::lround(x * 256.0)), int64_t(std::lround(y * 256.0))};
}

// The clip-space position whose window position is exactly `p` in a size x size viewport
// (size a power of two: 2 X / (256 size) - 1 is then exact in float for every X in range),
// at NDC depth z_ndc, scaled by w.
inline glm::vec4 clip_from_fixed(const FixedPoint& p, int size, float z_ndc = 0.0f,
                                 float w = 1.0f) {
  const double x_ndc = 2.0 * double(p.x) / (256.0 * size) - 1.0;
  const double y_ndc = 2.0 * double(p.y) / (256.0 * size) - 1.0;
  return glm::vec4(float(x_ndc) * w, float(y_ndc) * w, z_ndc * w, w);
}

// Cross product of (b - a) and (p - a): twice the signed area of (a, b, p).
inline int64_t orient(const FixedPoint& a, const FixedPoint& b, const FixedPoint& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// docs/gl-rules.md: a sample on an edge is inside when the edge is a left edge or a horizontal
// edge with the interior above it. For a counter-clockwise triangle (interior on the left
// of each directed edge) that is an edge going down, or going right.
inline bool edge_is_inclusive(const FixedPoint& a, const FixedPoint& b) {
  const int64_t dy = b.y - a.y, dx = b.x - a.x;
  return dy < 0 || (dy == 0 && dx > 0);
}

// Whether the fixed-point point p is covered by triangle (v0, v1, v2), either winding.
inline bool reference_covers_point(FixedPoint v0, FixedPoint v1, FixedPoint v2,
                                   const FixedPoint& p) {
  int64_t area = orient(v0, v1, v2);
  if (area == 0) return false;
  if (area < 0) std::swap(v1, v2);
  const std::array<std::array<FixedPoint, 2>, 3> edges{{{v0, v1}, {v1, v2}, {v2, v0}}};
  for (const auto& [a, b] : edges) {
    const int64_t e = orient(a, b, p);
    if (e < 0 || (e == 0 && !edge_is_inclusive(a, b))) return false;
  }
  return true;
}

// Whether the centre of pixel (x, y) is covered by triangle (v0, v1, v2), either winding.
inline bool reference_covers(FixedPoint v0, FixedPoint v1, FixedPoint v2, int x, int y) {
  return reference_covers_point(v0, v1, v2, {int64_t(x) * 256 + 128, int64_t(y) * 256 + 128});
}

// Coverage count per pixel (row-major, y up) of a list of fixed-point triangles.
inline std::vector<int> reference_coverage(const std::vector<FixedPoint>& vertices, int width,
                                           int height) {
  std::vector<int> count(size_t(width) * height, 0);
  for (size_t t = 0; t + 2 < vertices.size(); t += 3)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        if (reference_covers(vertices[t], vertices[t + 1], vertices[t + 2], x, y))
          ++count[size_t(y) * width + x];
  return count;
}

}  // namespace shadelab::testing
