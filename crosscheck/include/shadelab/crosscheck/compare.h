// The comparison of a rasterized frame with its ray-cast twin.
// Takes: the two framebuffers (colour 0, depth, primitive id, draw id), the ray cast's
// per-pixel colour slope, and the cast draws' geometry.
// Produces: every pixel's class, counts per class, colour error statistics over the pixels
// both methods give to the same primitive, and the worst pixel (heat_map.h draws the classes).
// Guarantees: a pixel is "near an edge" only when its centre lies within kEdgeTolerancePixels
// of an edge of one of the two triangles involved (or of where the near or far plane cuts
// it), measured in double precision on the unsnapped geometry; everything else that differs
// is "interior", which the rasterizer's rules cannot explain.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/crosscheck/ray_cast.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

// One sub-pixel unit (1/256 pixel): snapping moves a vertex by at most half a unit in x and
// in y, so an edge moves by at most 0.71 units, and Embree's float ray test decides edges to
// within about 1e-4 pixel at these image sizes; either explains a pixel this close.
inline constexpr double kEdgeTolerancePixels = 1.0 / 256.0;

enum class PixelClass : uint8_t {
  Background,              // neither method covers the pixel
  Agree,                   // same draw and primitive, colour within tolerance
  ShadingDiffers,          // same draw and primitive, colour beyond tolerance
  OtherPrimitiveNearEdge,  // different primitives, the pixel on an edge of one of them
  // Different primitives, both covering the pixel at depths a float depth buffer cannot tell
  // apart (overlapping, nearly coplanar triangles): which one wins is float rounding.
  OtherPrimitiveDepthTie,
  OtherPrimitiveInterior,  // different primitives, away from their edges: a bug
  OneMethodNearEdge,       // covered by one method only, on an edge of its triangle
  OneMethodInterior,       // covered by one method only, away from its edges: a bug
  // Same primitive on top, colour beyond tolerance, and a blended layer's edge passes
  // within a sub-pixel unit: the methods blended different layers, as the tie rules allow.
  LayerNearEdge,
};
inline constexpr size_t kPixelClassCount = 9;
const char* to_string(PixelClass value);

struct Tolerance {
  // |raster - ray| per channel may reach relative * max(|raster|, |ray|) + absolute +
  // the snap sensitivity there (RayCastTarget::snap_sensitivity: how much the colour changes
  // when the sample moves as far as snapping can move it). The rest is the float path's
  // error: the rasterizer's float interpolation is good to a few ulps (~2e-7 relative, so
  // ~1e-6 for a varying, measured in tests/), and shading can multiply it: Phong raises
  // r.v to the shininess s, which turns a relative error e into s e, 2e-5 at s = 100 (the
  // gallery's cube highlight measures 2.9e-5). 1e-4 leaves a margin of three over that; a
  // broken interpolation rule is off by 1e-3 to 1e-1.
  double relative = 1e-4;
  double absolute = 1e-6;
};

struct WorstPixel {
  uint32_t x = 0, y = 0;  // window coordinates (y up)
  double difference = 0;  // largest channel difference
  double allowed = 0;     // the tolerance there
  std::array<float, 4> raster{}, ray{};
  uint32_t draw_id = 0, primitive = 0;
  float raster_depth = 0, ray_depth = 0;
  float snap_sensitivity = 0;  // the ray cast's, there
};

struct ComparisonReport {
  uint32_t width = 0, height = 0;
  std::array<uint64_t, kPixelClassCount> counts{};
  // Over the pixels both methods give to the same primitive (Agree, ShadingDiffers and
  // LayerNearEdge):
  uint64_t compared_pixels = 0;
  double max_difference = 0;   // largest channel difference (RGBA)
  double mean_difference = 0;  // mean of the per-pixel largest channel difference
  double psnr_db = 0;          // over RGB, peak 1; infinite when identical
  bool identical = false;      // every compared pixel bit-identical
  // The compared pixel with the largest difference / tolerance, LayerNearEdge pixels aside,
  // and that ratio (> 1: it fails).
  WorstPixel worst;
  double worst_ratio = 0;
  // Where the first bug-class pixel (interior, or shading) is, for a message.
  bool has_failure_example = false;
  uint32_t failure_x = 0, failure_y = 0;
  PixelClass failure_class = PixelClass::Agree;

  uint64_t count(PixelClass c) const { return counts[size_t(c)]; }
  // Passed: nothing interior disagrees and every compared pixel is within tolerance.
  bool passed() const {
    return count(PixelClass::OtherPrimitiveInterior) == 0 &&
           count(PixelClass::OneMethodInterior) == 0 && count(PixelClass::ShadingDiffers) == 0;
  }
};

struct Comparison {
  ComparisonReport report;
  std::vector<PixelClass> classes;  // per pixel, window order (row 0 at the bottom)
  std::vector<float> difference;    // per pixel: largest channel difference / tolerance
};

// Compares two frames of one scene. `geometry` holds every cast draw, found by draw id.
// Throws shadelab::Error when the framebuffers differ in size or lack an attachment, or
// when a pixel names a draw or primitive `geometry` does not have.
Comparison compare_frames(const Framebuffer& raster, const RayCastTarget& ray,
                          std::span<const DrawGeometry> geometry, const Tolerance& tolerance);

}  // namespace shadelab::crosscheck

SHADELAB_API_END
