// The fixed-point budget of the rasterizer, written next to the constants it constrains.
//
// Window coordinates are snapped to 1/256 pixel (8 sub-pixel bits, llvmpipe's FIXED_ORDER)
// by rounding to nearest, ties to even. Every coverage decision after that is exact
// integer arithmetic:
//   - the guard band keeps snapped coordinates within +-2^21 pixels = +-2^29 fixed units;
//   - differences of two coordinates stay below 2^30 (the edge coefficients, int32);
//   - an edge function a (px - x0) + b (py - y0) is a sum of two products below 2^60,
//     so below 2^61: exact in int64, with two bits to spare;
//   - framebuffers (16384 = 2^14 pixels) lie well inside the guard band.
#pragma once

#include <cmath>
#include <cstdint>

namespace shadelab {

inline constexpr int kSubpixelBits = 8;
inline constexpr int32_t kSubpixelOne = 1 << kSubpixelBits;  // one pixel in fixed units
inline constexpr int32_t kSubpixelHalf = kSubpixelOne / 2;   // pixel centres lie at +0.5

// Window coordinates a vertex may have before the rasterizer needs the clipper to cut the
// triangle at x/y: +-2^21 pixels.
inline constexpr float kGuardBandPixels = float(1 << 21);
// What setup still accepts past the guard band, for the rounding of clipped vertices: with
// it, coordinate differences stay below 2^30 + 2^19 fixed units, inside int32.
inline constexpr float kGuardBandSlackPixels = 1024.0f;

// Window coordinate -> fixed point, rounding to nearest with ties to even (the rounding
// llvmpipe's SSE conversion uses). Callers pass values inside the guard band.
inline int32_t snap_to_subpixel(float window_coordinate) {
  return int32_t(std::nearbyint(double(window_coordinate) * kSubpixelOne));
}

// The fixed-point position of pixel index i's centre (sample position).
constexpr int64_t pixel_center_fixed(int32_t pixel) {
  return int64_t(pixel) * kSubpixelOne + kSubpixelHalf;
}

}  // namespace shadelab
