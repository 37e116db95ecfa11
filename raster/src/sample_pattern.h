// The draw's sample positions in the rasterizer's fixed point (geometry/src/fixed_point.h):
// what setup bounds a triangle by and what the tile rasterizer tests per sample.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "fixed_point.h"
#include "shadelab/core/framebuffer.h"

namespace shadelab {

struct SamplePattern {
  uint32_t count = 1;
  // Sample s at (x[s], y[s]) fixed units from its pixel's lower-left corner.
  std::array<int32_t, kMaxSamples> x{kSubpixelHalf}, y{kSubpixelHalf};
  // The smallest and largest offsets each way: a pixel can hold a covered sample only where
  // its samples' box meets the triangle's.
  int32_t min_x = kSubpixelHalf, max_x = kSubpixelHalf;
  int32_t min_y = kSubpixelHalf, max_y = kSubpixelHalf;

  bool multisample() const { return count > 1; }
};

// The pattern of sample_positions(samples); samples is 1, 2, 4 or 8 (the framebuffer's).
inline SamplePattern make_sample_pattern(uint32_t samples) {
  SamplePattern pattern;
  pattern.count = samples;
  const auto positions = sample_positions(samples);
  for (uint32_t s = 0; s < samples; ++s) {
    // Multiples of 1/16 pixel: exact in fixed point.
    pattern.x[s] = int32_t(std::lround(positions[s].x * kSubpixelOne));
    pattern.y[s] = int32_t(std::lround(positions[s].y * kSubpixelOne));
    pattern.min_x = s == 0 ? pattern.x[s] : std::min(pattern.min_x, pattern.x[s]);
    pattern.max_x = s == 0 ? pattern.x[s] : std::max(pattern.max_x, pattern.x[s]);
    pattern.min_y = s == 0 ? pattern.y[s] : std::min(pattern.min_y, pattern.y[s]);
    pattern.max_y = s == 0 ? pattern.y[s] : std::max(pattern.max_y, pattern.y[s]);
  }
  return pattern;
}

}  // namespace shadelab
