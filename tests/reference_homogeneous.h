// An independent reference for the coverage of a clip-space triangle, clipped or not:
// homogeneous rasterization in double precision, with no clipping and no division by w.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace shadelab::testing {

enum class Cover { Outside, Inside, Near };

// Homogeneous rasterization in double (Olano and Greer): with h_i = (x_w w, y_w w, w) the
// vertices in homogeneous window coordinates, a window point q = (x, y, 1) shows the
// triangle when q = sum mu_i h_i with every mu_i >= 0 (a point of the triangle in front of
// the eye), and that point is on the inner side of the near (far) plane when
// sum mu_i (z_i + w_i) >= 0 (sum mu_i (w_i - z_i) >= 0). No clipping and no division by w,
// so it is the unclipped triangle's exact coverage whatever its vertices; every condition
// is a window line l . q >= 0.
class ReferenceTriangle {
 public:
  ReferenceTriangle(const std::array<glm::vec4, 3>& clip, uint32_t width, uint32_t height) {
    const double sx = width / 2.0, sy = height / 2.0;
    std::array<glm::dvec3, 3> h;
    for (int i = 0; i < 3; ++i) {
      const glm::dvec4 c(clip[i]);
      h[i] = glm::dvec3((c.x + c.w) * sx, (c.y + c.w) * sy, c.w);
    }
    const double det = glm::dot(h[0], glm::cross(h[1], h[2]));
    if (!(det != 0.0) || !std::isfinite(det)) return;  // degenerate: covers nothing
    std::array<glm::dvec3, 3> mu;
    for (int i = 0; i < 3; ++i) mu[i] = glm::cross(h[(i + 1) % 3], h[(i + 2) % 3]) / det;
    lines_.assign(mu.begin(), mu.end());
    bool crosses_near = false, crosses_far = false;
    glm::dvec3 near_line(0.0), far_line(0.0);
    for (int i = 0; i < 3; ++i) {
      const double z = clip[i].z, w = clip[i].w;
      crosses_near |= z < -w;
      crosses_far |= z > w;
      near_line += (z + w) * mu[i];
      far_line += (w - z) * mu[i];
    }
    if (crosses_near) lines_.push_back(near_line);
    if (crosses_far) lines_.push_back(far_line);
  }

  // Pixel (x, y)'s centre; Near when within `margin` pixels of a boundary line, except
  // lines listed in `ignored` (indices into lines: edge opposite vertex i, then near, far).
  Cover classify(uint32_t x, uint32_t y, double margin = 1.0, int ignored = -1) const {
    if (lines_.empty()) return Cover::Outside;
    const double px = x + 0.5, py = y + 0.5;
    bool inside = true;
    for (size_t k = 0; k < lines_.size(); ++k) {
      const glm::dvec3& l = lines_[k];
      const double value = l.x * px + l.y * py + l.z;
      if (int(k) != ignored && std::fabs(value) < margin * std::hypot(l.x, l.y)) return Cover::Near;
      if (value < 0.0) inside = false;
    }
    return inside ? Cover::Inside : Cover::Outside;
  }

 private:
  std::vector<glm::dvec3> lines_;
};

}  // namespace shadelab::testing
