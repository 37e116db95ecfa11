// The triangles the coverage tests draw, in one place for the fill-rule tests, the rasterizer
// fuzzer and the llvmpipe conformance suite: random ones from half a pixel to 180 pixels with
// vertices on the 1/256 grid, on pixel centres, on pixel corners or anywhere; right triangles
// with axis-aligned legs through pixel centres; small ones in a 3x3-pixel box; slivers. The
// last three put pixel centres exactly on edges and vertices, where the tie rule decides.
// Vertices are window coordinates in pixels (y up) inside a square, which may reach past the
// viewport. The randomness is a parameter: Rng for seeded tests (the same sequence on every
// platform, so a seed names the same triangles everywhere), or a fuzzer's input.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <utility>
#include <vector>

namespace shadelab::testing {

// What the generators draw: reals in [lo, hi), integers in [lo, hi], coins true with
// probability p.
template <class R>
concept TriangleRandom = requires(R& r, double d, int i) {
  { r.range(d, d) } -> std::convertible_to<double>;
  { r.irange(i, i) } -> std::convertible_to<int>;
  { r.coin(d) } -> std::convertible_to<bool>;
};

// splitmix64: deterministic on every platform and standard library, unlike the
// distributions of <random>.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int irange(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }
  bool coin(double p = 0.5) { return uniform() < p; }

 private:
  uint64_t state_;
};

using WindowPoint = std::array<double, 2>;
using WindowTriangle = std::array<WindowPoint, 3>;

// The square [lo, hi]^2 (pixels) the vertices lie in. Its size must leave room for a small
// triangle's box (more than 7 pixels).
struct WindowSquare {
  int lo = 0, hi = 256;
};

enum class Quantize { Grid, PixelCenter, PixelCorner, None };

inline double quantize(double v, Quantize q) {
  switch (q) {
    case Quantize::Grid:
      return std::round(v * 256.0) / 256.0;
    case Quantize::PixelCenter:
      return std::floor(v) + 0.5;
    case Quantize::PixelCorner:
      return std::round(v);
    case Quantize::None:
      return v;
  }
  return v;
}

// A triangle of random size (2^-1 to 2^max_log2_size pixels) about a random point of the
// square, clamped to it.
template <TriangleRandom R>
WindowTriangle random_triangle(R& rng, Quantize q, WindowSquare s = {},
                               double max_log2_size = 7.5) {
  const double cx = rng.range(s.lo, s.hi), cy = rng.range(s.lo, s.hi);
  const double size = std::exp2(rng.range(-1.0, max_log2_size));
  WindowTriangle t;
  for (WindowPoint& v : t) {
    v[0] = std::clamp(quantize(cx + size * rng.range(-1, 1), q), double(s.lo), double(s.hi));
    v[1] = std::clamp(quantize(cy + size * rng.range(-1, 1), q), double(s.lo), double(s.hi));
  }
  return t;
}

// Draws that the shape rejects are drawn again, up to this many times; then a fixed shape
// stands in, so that a source which repeats itself (an exhausted fuzzer input) still ends.
constexpr int kMaxRedraws = 64;

// A right triangle with axis-aligned legs (1 to 40 pixels) from a vertex on a pixel centre
// (70 %) or on the grid; the legs' ends are clamped to the square.
template <TriangleRandom R>
WindowTriangle axis_aligned_triangle(R& rng, WindowSquare s = {}) {
  for (int attempt = 0; attempt < kMaxRedraws; ++attempt) {
    const bool centers = rng.coin(0.7);
    const double cx = centers ? rng.irange(s.lo + 2, s.hi - 3) + 0.5
                              : rng.irange((s.lo + 2) * 256, (s.hi - 2) * 256) / 256.0;
    const double cy = centers ? rng.irange(s.lo + 2, s.hi - 3) + 0.5
                              : rng.irange((s.lo + 2) * 256, (s.hi - 2) * 256) / 256.0;
    const double lx = centers ? rng.irange(1, 40) : rng.irange(64, 10240) / 256.0;
    const double x1 = std::clamp(cx + (rng.coin() ? lx : -lx), double(s.lo), double(s.hi));
    const double ly = centers ? rng.irange(1, 40) : rng.irange(64, 10240) / 256.0;
    const double y1 = std::clamp(cy + (rng.coin() ? ly : -ly), double(s.lo), double(s.hi));
    if (x1 != cx && y1 != cy) return {{{cx, cy}, {x1, cy}, {cx, y1}}};
  }
  const double c = s.lo + 2.5;
  return {{{c, c}, {c + 1, c}, {c, c + 1}}};
}

// A small triangle inside a 3x3-pixel box, its vertices on pixel centres (40 %) or the grid.
template <TriangleRandom R>
WindowTriangle small_triangle(R& rng, WindowSquare s = {}) {
  const double bx = rng.irange(s.lo + 1, s.hi - 6), by = rng.irange(s.lo + 1, s.hi - 6);
  WindowTriangle t;
  for (WindowPoint& v : t) {
    if (rng.coin(0.4)) {
      v[0] = bx + rng.irange(0, 2) + 0.5;
      v[1] = by + rng.irange(0, 2) + 0.5;
    } else {
      v[0] = bx + rng.irange(0, 3 * 256) / 256.0;
      v[1] = by + rng.irange(0, 3 * 256) / 256.0;
    }
  }
  return t;
}

// A grid point up to 4/256 pixel off the line from a to b (or on it), at one of its
// sixteenths: with a and b, a sliver.
template <TriangleRandom R>
WindowPoint sliver_apex(R& rng, const WindowPoint& a, const WindowPoint& b) {
  const double f = rng.irange(1, 15) / 16.0;
  const int off = rng.irange(-4, 4);
  const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
  const double nx = -(b[1] - a[1]) / len, ny = (b[0] - a[0]) / len;
  return {quantize(a[0] + f * (b[0] - a[0]) + nx * off / 256.0, Quantize::Grid),
          quantize(a[1] + f * (b[1] - a[1]) + ny * off / 256.0, Quantize::Grid)};
}

// A sliver: two distinct pixel centres and a sliver_apex between them (zero area when it is
// on the line, which must draw nothing).
template <TriangleRandom R>
WindowTriangle sliver_triangle(R& rng, WindowSquare s = {}) {
  for (int attempt = 0; attempt < kMaxRedraws; ++attempt) {
    const WindowPoint a{rng.irange(s.lo + 1, s.hi - 2) + 0.5, rng.irange(s.lo + 1, s.hi - 2) + 0.5};
    const WindowPoint b{rng.irange(s.lo + 1, s.hi - 2) + 0.5, rng.irange(s.lo + 1, s.hi - 2) + 0.5};
    if (a != b) return {a, b, sliver_apex(rng, a, b)};
  }
  const WindowPoint a{s.lo + 1.5, s.lo + 1.5}, b{s.lo + 5.5, s.lo + 2.5};
  return {a, b, sliver_apex(rng, a, b)};
}

// `count` triangles of one generator, e.g. triangles(count, [&] { return small_triangle(rng); }).
template <class Generate>
std::vector<WindowTriangle> triangles(int count, Generate generate) {
  std::vector<WindowTriangle> out;
  out.reserve(size_t(count));
  while (int(out.size()) < count) out.push_back(generate());
  return out;
}

// Reverses the winding of each triangle with probability 1/2.
template <TriangleRandom R>
void shuffle_winding(R& rng, std::vector<WindowTriangle>& triangles) {
  for (WindowTriangle& t : triangles)
    if (rng.coin()) std::swap(t[1], t[2]);
}

}  // namespace shadelab::testing
