// libFuzzer target: the rasterizer fed random triangles, the invariants checked on every
// input. Each input is decoded (FuzzedDataProvider) into:
//   1. a draw of up to 64 clip-space triangles whose coordinates are random floats or
//      special values (NaN, infinities, 0, huge, tiny, w <= 0), random topology, provoking
//      vertex, culling, depth test, threads and tile size, traced over the whole target.
//      Checked: every fragment's pixel lies inside its set-up triangle's snapped bounds and
//      every covered one on the inside of all three edges (the edge functions recomputed
//      here from the snapped vertices, with the tie rule); the statistics add up; the
//      overdraw count is the covered fragments.
//   2. two triangles sharing an edge, on the fixed-point grid, from the generator the
//      coverage tests share (tests/triangle_generator.h: random of any size, axis-aligned,
//      small, slivers, degenerate included), drawn with additive blending. Checked: every
//      pixel is hit as many times as the textbook integer rule (tests/reference_raster.h)
//      says.
// A failed check traps, which libFuzzer reports as a crash with the input.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "reference_raster.h"
#include "shadelab/shadelab.h"
#include "test_support.h"
#include "triangle_generator.h"

namespace shadelab {
namespace {

float coordinate(FuzzedDataProvider& input) {
  constexpr float kInfinity = std::numeric_limits<float>::infinity();
  static constexpr float kSpecial[] = {0.0f,
                                       -0.0f,
                                       1.0f,
                                       -1.0f,
                                       0.5f,
                                       1e-30f,
                                       -1e-30f,
                                       1e30f,
                                       -1e30f,
                                       3e38f,
                                       kInfinity,
                                       -kInfinity,
                                       std::numeric_limits<float>::quiet_NaN(),
                                       1e-6f,
                                       65536.0f};
  switch (input.ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
      return kSpecial[input.ConsumeIntegralInRange<size_t>(0, std::size(kSpecial) - 1)];
    case 1:
      return input.ConsumeFloatingPointInRange<float>(-4.0f, 4.0f);
    default:
      return input.ConsumeFloatingPointInRange<float>(-1.5f, 1.5f);
  }
}

[[noreturn]] void violated() {
  __builtin_trap();
}

void check(bool holds) {
  if (!holds) violated();
}

// 1. Random clip-space triangles, traced, with every fragment checked.
void random_draw(FuzzedDataProvider& input) {
  constexpr uint32_t kWidth = 37, kHeight = 29;  // odd: quads cross the right and top edges
  std::vector<glm::vec4> clip;
  const size_t vertices = input.ConsumeIntegralInRange<size_t>(3, 3 * 64);
  for (size_t i = 0; i < vertices; ++i) {
    const float x = coordinate(input), y = coordinate(input), z = coordinate(input);
    const float w = input.ConsumeBool() ? coordinate(input) : 1.0f;
    clip.push_back({x, y, z, w});
  }
  PipelineState state;
  state.topology = static_cast<Topology>(input.ConsumeIntegralInRange<int>(0, 4));
  state.provoking_vertex = input.ConsumeBool() ? ProvokingVertex::First : ProvokingVertex::Last;
  state.rasterizer.cull = static_cast<CullMode>(input.ConsumeIntegralInRange<int>(0, 3));
  state.depth.test = input.ConsumeBool();
  const uint32_t threads = input.ConsumeIntegralInRange<uint32_t>(1, 2);
  const uint32_t tile_size = 2 * input.ConsumeIntegralInRange<uint32_t>(4, 32);

  testing::ScalarDraw draw(clip);
  // Half the draws are indexed, some restarting at index `vertices` (no vertex).
  std::vector<uint32_t> indices;
  if (input.ConsumeBool()) {
    const bool restarts = input.ConsumeBool();
    if (restarts) state.primitive_restart.index = uint32_t(vertices);
    const size_t count = input.ConsumeIntegralInRange<size_t>(0, 3 * 64);
    const uint32_t largest = restarts ? uint32_t(vertices) : uint32_t(vertices) - 1;
    for (size_t i = 0; i < count; ++i)
      indices.push_back(input.ConsumeIntegralInRange<uint32_t>(0, largest));
    draw.input.indices = std::span<const uint32_t>(indices);
    draw.input.count = uint32_t(indices.size());
  }
  Renderer renderer({.threads = threads, .tile_size = tile_size});
  Framebuffer framebuffer(
      kWidth, kHeight,
      {.color_attachments = 1, .depth = true, .primitive_id = true, .overdraw = true});
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f),
                               .depth = 1.0f,
                               .primitive_id = kNoPrimitive,
                               .fragment_counts = true});
  DrawTrace trace{{{0, 0, int32_t(kWidth) - 1, int32_t(kHeight) - 1}}, {}};
  const DrawStatistics s =
      renderer.draw<testing::ThreeQualifierShader>(framebuffer, state, draw.input, {}, &trace);

  uint64_t covered = 0;
  for (const FragmentTrace& f : trace.fragments) {
    check(f.x >= 0 && f.y >= 0 && f.x < int32_t(kWidth) && f.y < int32_t(kHeight));
    if (!f.covered) continue;
    ++covered;
    // Inside the snapped vertices' bounds, and inside every edge.
    const int64_t px = int64_t(f.x) * 256 + 128, py = int64_t(f.y) * 256 + 128;
    int64_t min_x = f.fixed_x[0], max_x = min_x, min_y = f.fixed_y[0], max_y = min_y;
    for (int v = 1; v < 3; ++v) {
      min_x = std::min<int64_t>(min_x, f.fixed_x[v]);
      max_x = std::max<int64_t>(max_x, f.fixed_x[v]);
      min_y = std::min<int64_t>(min_y, f.fixed_y[v]);
      max_y = std::max<int64_t>(max_y, f.fixed_y[v]);
    }
    check(px >= min_x && px <= max_x && py >= min_y && py <= max_y);
    const testing::FixedPoint a{f.fixed_x[0], f.fixed_y[0]}, b{f.fixed_x[1], f.fixed_y[1]},
        c{f.fixed_x[2], f.fixed_y[2]};
    check(testing::reference_covers(a, b, c, f.x, f.y));
  }
  // The statistics add up.
  check(s.clipping_input_primitives + s.nonfinite_primitives == s.primitives_submitted);
  check(s.rasterized_primitives + s.culled_primitives + s.degenerate_primitives +
            s.outside_viewport_primitives + s.between_pixel_centers_primitives +
            s.outside_scissor_primitives ==
        s.clipping_output_primitives);
  check(s.fragment_shader_invocations + s.early_depth_rejects == covered);
  check(s.samples_passed <= s.fragment_shader_invocations);
  check(s.helper_invocations <= 3 * s.fragment_shader_invocations);
  check(s.multi_triangle_batch_lanes <= s.fragment_shader_invocations + s.helper_invocations);
  check(s.multi_triangle_batch_lanes % 4 == 0);  // whole quads
  uint64_t overdraw = 0;
  for (size_t p = 0; p < framebuffer.pixel_count(); ++p) overdraw += framebuffer.overdraw_data()[p];
  check(overdraw == covered);
}

// The shared generator's randomness, drawn from the fuzzer's input (an exhausted input gives
// the lowest values).
struct FuzzedRandom {
  FuzzedDataProvider& input;
  double range(double lo, double hi) { return input.ConsumeFloatingPointInRange(lo, hi); }
  int irange(int lo, int hi) { return input.ConsumeIntegralInRange(lo, hi); }
  bool coin(double p = 0.5) { return input.ConsumeProbability<double>() < p; }
};

// 2. Two triangles sharing an edge, on the fixed-point grid of a 64x64 target and 4 pixels
// around it, from the shared generator (triangle_generator.h): random ones of any size on the
// grid, on pixel centres or corners, axis-aligned, small or slivers. The first is the
// generator's (a, b, c); the second, (b, a, d), takes d from a second triangle of the same
// kind, or for slivers a point just off a-b too: two slivers along one edge. Coverage as the
// integer rule says: no pixel twice where c and d lie on either side of a-b.
void shared_edge(FuzzedDataProvider& input) {
  constexpr int kSize = 64;  // a power of two: grid points map to clip space exactly
  constexpr testing::WindowSquare kSquare{-4, kSize + 4};
  FuzzedRandom random{input};
  const int kind = input.ConsumeIntegralInRange(0, 5);
  const auto generate = [&] {
    switch (kind) {
      case 0:
        return testing::random_triangle(random, testing::Quantize::Grid, kSquare);
      case 1:
        return testing::random_triangle(random, testing::Quantize::PixelCenter, kSquare);
      case 2:
        return testing::random_triangle(random, testing::Quantize::PixelCorner, kSquare);
      case 3:
        return testing::axis_aligned_triangle(random, kSquare);
      case 4:
        return testing::small_triangle(random, kSquare);
      default:
        return testing::sliver_triangle(random, kSquare);
    }
  };
  const testing::WindowTriangle first = generate();
  const testing::WindowPoint d =
      kind == 5 ? testing::sliver_apex(random, first[0], first[1]) : generate()[2];
  // c and d lie on either side of a-b or not (then they overlap, and the rule still says how
  // many times each pixel is covered).
  std::vector<testing::FixedPoint> triangles;
  for (const testing::WindowPoint& p : {first[0], first[1], first[2], first[1], first[0], d})
    triangles.push_back(testing::snap(p[0], p[1]));
  std::vector<glm::vec4> clip;
  for (const testing::FixedPoint& p : triangles) clip.push_back(testing::clip_from_fixed(p, kSize));
  Renderer renderer({.threads = input.ConsumeIntegralInRange<uint32_t>(1, 2)});
  Framebuffer framebuffer(kSize, kSize);
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f)});
  testing::draw_counting(renderer, framebuffer, clip);
  const std::vector<int> expected = testing::reference_coverage(triangles, kSize, kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      check(int(framebuffer.color(uint32_t(x), uint32_t(y)).r) == expected[size_t(y) * kSize + x]);
}

}  // namespace
}  // namespace shadelab

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider input(data, size);
  if (input.ConsumeBool()) {
    shadelab::shared_edge(input);
  } else {
    try {
      shadelab::random_draw(input);
    } catch (const shadelab::Error&) {
      // A draw may refuse its input with a message (e.g. a viewport); that is no finding.
    }
  }
  return 0;
}
