#include "shadelab/crosscheck/compare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include <glm/geometric.hpp>

#include "shadelab/core/types.h"

namespace shadelab::crosscheck {

const char* to_string(PixelClass value) {
  switch (value) {
    case PixelClass::Background:
      return "background";
    case PixelClass::Agree:
      return "agree";
    case PixelClass::ShadingDiffers:
      return "shading_differs";
    case PixelClass::OtherPrimitiveNearEdge:
      return "other_primitive_near_edge";
    case PixelClass::OtherPrimitiveDepthTie:
      return "other_primitive_depth_tie";
    case PixelClass::OtherPrimitiveInterior:
      return "other_primitive_interior";
    case PixelClass::OneMethodNearEdge:
      return "one_method_near_edge";
    case PixelClass::OneMethodInterior:
      return "one_method_interior";
    case PixelClass::LayerNearEdge:
      return "layer_near_edge";
  }
  return "unknown";
}

namespace {

class GeometryIndex {
 public:
  explicit GeometryIndex(std::span<const DrawGeometry> geometry) {
    for (const DrawGeometry& draw : geometry) by_id_[draw.draw_id] = &draw;
  }
  const DrawGeometry& draw(uint32_t draw_id, uint32_t primitive, uint32_t x, uint32_t y,
                           const char* side) const {
    const auto found = by_id_.find(draw_id);
    if (found == by_id_.end() || primitive >= found->second->triangles.size()) {
      std::ostringstream message;
      message << "cross-check: the " << side << " image's pixel (" << x << ", " << y
              << ") names draw " << draw_id << " primitive " << primitive
              << ", which no cast draw has";
      throw Error(message.str());
    }
    return *found->second;
  }

 private:
  std::map<uint32_t, const DrawGeometry*> by_id_;
};

// The signed distance in pixels from the pixel centre (or the sample the rays went
// through) to the boundary of the part of the
// triangle the view volume keeps: positive inside, negative outside, the smallest over its
// three edges and the lines where the near and far planes cut its plane (window_geometry.h:
// each constraint l . p >= 0 is a line in the window, for any w).
double boundary_distance(const DrawGeometry& draw, uint32_t primitive, uint32_t x, uint32_t y) {
  const WindowTriangle triangle = window_triangle(draw, primitive);
  if (triangle.det == 0 || !std::isfinite(triangle.det)) return 0.0;  // no area: all edge
  const double orientation = triangle.det > 0 ? 1.0 : -1.0;
  const glm::dvec3 p(x + draw.ray_x, y + draw.ray_y, 1.0);
  double nearest = std::numeric_limits<double>::infinity();
  auto constrain = [&](const glm::dvec3& l) {
    const double length = std::hypot(l.x, l.y);
    if (length == 0 || !std::isfinite(length)) return;
    nearest = std::min(nearest, orientation * glm::dot(l, p) / length);
  };
  glm::dvec3 near_plane(0.0), far_plane(0.0);
  for (int i = 0; i < 3; ++i) {
    constrain(triangle.line[i]);
    const glm::dvec4& c = draw.clip[draw.triangles[primitive][i]];
    near_plane += (c.w + c.z) * triangle.line[i];  // z >= -w
    far_plane += (c.w - c.z) * triangle.line[i];   // z <= w
  }
  constrain(near_plane);
  constrain(far_plane);
  return nearest;
}

// The window depth of the triangle's plane at window position (x, y), exactly.
double plane_depth(const DrawGeometry& draw, uint32_t primitive, double x, double y) {
  const glm::dvec3 l = window_triangle(draw, primitive).barycentrics(x, y);
  double z = 0, w = 0;
  for (int i = 0; i < 3; ++i) {
    const glm::dvec4& c = draw.clip[draw.triangles[primitive][i]];
    z += l[i] * c.z;
    w += l[i] * c.w;
  }
  return (draw.depth_far - draw.depth_near) / 2 * (z / w) + (draw.depth_near + draw.depth_far) / 2;
}

// Two triangles' depths at the pixel are a tie when they differ by no more than the float
// depth buffer resolves (four ulps) plus how far snapping can move each one's depth there.
bool depth_tie(const DrawGeometry& a, uint32_t a_primitive, const DrawGeometry& b,
               uint32_t b_primitive, uint32_t x, uint32_t y) {
  const double px = x + a.ray_x, py = y + a.ray_y;
  const double za = plane_depth(a, a_primitive, px, py), zb = plane_depth(b, b_primitive, px, py);
  double allowed = 4.0 * double(std::nextafter(float(za), 2.0f) - float(za));
  for (const auto& [draw, primitive, z] :
       {std::tuple{&a, a_primitive, za}, std::tuple{&b, b_primitive, zb}}) {
    const double h = draw->sample_shift;
    double moved = 0;
    for (const auto& [dx, dy] : {std::pair{h, h}, std::pair{h, -h}})
      moved = std::max(moved, std::abs(plane_depth(*draw, primitive, px + dx, py + dy) - z));
    allowed += moved;
  }
  return std::abs(za - zb) <= allowed;
}

bool near_edge(const DrawGeometry& draw, uint32_t primitive, uint32_t x, uint32_t y) {
  return std::abs(boundary_distance(draw, primitive, x, y)) <= kEdgeTolerancePixels;
}

}  // namespace

Comparison compare_frames(const Framebuffer& raster, const RayCastTarget& ray_target,
                          std::span<const DrawGeometry> geometry, const Tolerance& tolerance) {
  const Framebuffer& ray = ray_target.framebuffer;
  if (raster.width() != ray.width() || raster.height() != ray.height()) {
    std::ostringstream message;
    message << "cross-check: the rasterized image is " << raster.width() << "x" << raster.height()
            << " but the ray-cast one is " << ray.width() << "x" << ray.height();
    throw Error(message.str());
  }
  for (const Framebuffer* framebuffer : {&raster, &ray})
    if (!framebuffer->has_color(0) || !framebuffer->has_primitive_id() ||
        !framebuffer->has_draw_id())
      throw Error(std::string("cross-check: the ") +
                  (framebuffer == &raster ? "rasterized" : "ray-cast") +
                  " framebuffer needs colour 0, a primitive-id and a draw-id attachment");
  if (ray_target.snap_sensitivity.size() != ray.pixel_count() ||
      ray_target.layer_edge.size() != ray.pixel_count())
    throw Error("cross-check: the ray cast's per-pixel data does not match its framebuffer");

  const GeometryIndex index(geometry);
  Comparison result;
  ComparisonReport& report = result.report;
  report.width = raster.width();
  report.height = raster.height();
  result.classes.assign(raster.pixel_count(), PixelClass::Background);
  result.difference.assign(raster.pixel_count(), 0.0f);
  double sum_difference = 0, sum_squares = 0;
  bool has_worst = false;
  report.identical = true;

  for (uint32_t y = 0; y < raster.height(); ++y) {
    for (uint32_t x = 0; x < raster.width(); ++x) {
      const size_t i = raster.index(x, y);
      const uint32_t raster_draw = raster.draw_id_data()[i], ray_draw = ray.draw_id_data()[i];
      const uint32_t raster_primitive = raster.primitive_id_data()[i];
      const uint32_t ray_primitive = ray.primitive_id_data()[i];
      const bool raster_covers = raster_draw != kNoDraw, ray_covers = ray_draw != kNoDraw;
      PixelClass& pixel_class = result.classes[i];
      if (!raster_covers && !ray_covers) {
        pixel_class = PixelClass::Background;
      } else if (raster_covers && ray_covers && raster_draw == ray_draw &&
                 raster_primitive == ray_primitive) {
        const glm::vec4 a = raster.color_data()[i], b = ray.color_data()[i];
        const double sensitivity = ray_target.snap_sensitivity[i];
        double largest = 0, ratio = 0, allowed_there = 0;
        for (int c = 0; c < 4; ++c) {
          const double difference = std::abs(double(a[c]) - double(b[c]));
          const double allowed = tolerance.relative * std::max(std::abs(a[c]), std::abs(b[c])) +
                                 tolerance.absolute + sensitivity;
          largest = std::max(largest, difference);
          if (difference / allowed > ratio) {
            ratio = difference / allowed;
            allowed_there = allowed;
          }
          if (c < 3) sum_squares += difference * difference;
          if (a[c] != b[c]) report.identical = false;
        }
        ++report.compared_pixels;
        sum_difference += largest;
        report.max_difference = std::max(report.max_difference, largest);
        result.difference[i] = float(ratio);
        pixel_class = ratio <= 1.0               ? PixelClass::Agree
                      : ray_target.layer_edge[i] ? PixelClass::LayerNearEdge
                                                 : PixelClass::ShadingDiffers;
        // The worst pixel is the worst the tolerance must explain: a layer edge explains
        // its own difference.
        if (pixel_class != PixelClass::LayerNearEdge &&
            (ratio > report.worst_ratio || !has_worst)) {
          has_worst = true;
          report.worst_ratio = ratio;
          report.worst = {x,
                          y,
                          largest,
                          allowed_there,
                          {a.r, a.g, a.b, a.a},
                          {b.r, b.g, b.b, b.a},
                          raster_draw,
                          raster_primitive,
                          raster.has_depth() ? raster.depth_data()[i] : 0.0f,
                          ray.depth_data()[i],
                          float(sensitivity)};
        }
      } else if (raster_covers && ray_covers) {
        const DrawGeometry& raster_geometry =
            index.draw(raster_draw, raster_primitive, x, y, "rasterized");
        const DrawGeometry& ray_geometry = index.draw(ray_draw, ray_primitive, x, y, "ray-cast");
        if (near_edge(raster_geometry, raster_primitive, x, y) ||
            near_edge(ray_geometry, ray_primitive, x, y))
          pixel_class = PixelClass::OtherPrimitiveNearEdge;
        else if (depth_tie(raster_geometry, raster_primitive, ray_geometry, ray_primitive, x, y))
          pixel_class = PixelClass::OtherPrimitiveDepthTie;
        else
          pixel_class = PixelClass::OtherPrimitiveInterior;
      } else {
        const bool near =
            raster_covers ? near_edge(index.draw(raster_draw, raster_primitive, x, y, "rasterized"),
                                      raster_primitive, x, y)
                          : near_edge(index.draw(ray_draw, ray_primitive, x, y, "ray-cast"),
                                      ray_primitive, x, y);
        pixel_class = near ? PixelClass::OneMethodNearEdge : PixelClass::OneMethodInterior;
      }
      ++report.counts[size_t(pixel_class)];
      const bool failure = pixel_class == PixelClass::ShadingDiffers ||
                           pixel_class == PixelClass::OtherPrimitiveInterior ||
                           pixel_class == PixelClass::OneMethodInterior;
      if (failure && !report.has_failure_example) {
        report.has_failure_example = true;
        report.failure_x = x;
        report.failure_y = y;
        report.failure_class = pixel_class;
      }
    }
  }
  if (report.compared_pixels > 0) {
    report.mean_difference = sum_difference / double(report.compared_pixels);
    const double mse = sum_squares / (3.0 * double(report.compared_pixels));
    report.psnr_db =
        mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  } else {
    report.identical = false;
  }
  return result;
}

}  // namespace shadelab::crosscheck
