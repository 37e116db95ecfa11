// DrawStatistics on scenes small enough to count by hand: every counter against the
// count worked out here (in the comments, or by a small exact coverage oracle for
// vertices on the pixel grid), and the identities the counters obey.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>

#include "fragment_stage.h"
#include "shadelab/mesh/procedural.h"
#include "test_support.h"
#include "tile_bins.h"
#include "vertex_stage.h"

namespace shadelab {
namespace {

using testing::clip_from_window;
using testing::flatten;

// Counts, per vertex id, how often the vertex shader ran.
struct CountingShader {
  struct Uniforms {
    std::atomic<uint32_t>* shaded = nullptr;
  };
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms& uniforms, VertexOutput<0>& out) {
    uniforms.shaded[in.vertex_id()].fetch_add(1, std::memory_order_relaxed);
    out.position = in[0];
  }
  static void fragment(const Fragment<0>&, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f);
  }
};

// CountingShader with `vertex_batch`: counts each lane below `count` as an invocation of
// its vertex, and counts the batches that break VertexBatch's promises (a count outside
// 1 to kVertexBatchSize, a padding lane that is not lane 0's vertex).
struct BatchCountingShader {
  struct Uniforms {
    std::atomic<uint32_t>* shaded = nullptr;
    std::atomic<uint32_t>* broken_batches = nullptr;
  };
  static constexpr std::array varyings{Varying{"id", 1, Qualifier::Flat}};
  static void vertex_batch(const VertexBatch& in, const Uniforms& uniforms,
                           VertexBatchOutput<1>& out) {
    bool broken = in.count == 0 || in.count > kVertexBatchSize;
    for (uint32_t lane = 0; lane < kVertexBatchSize; ++lane) {
      if (lane < in.count)
        uniforms.shaded[in.vertex_ids[lane]].fetch_add(1, std::memory_order_relaxed);
      else
        broken = broken || in.vertex_ids[lane] != in.vertex_ids[0];
      out[lane].position = in.lane(lane)[0];
      out[lane].write(0, float(in.lane(lane).vertex_id()));
    }
    if (broken) uniforms.broken_batches->fetch_add(1, std::memory_order_relaxed);
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), 0.0f, 0.0f, 1.0f);
  }
};

// Both entry points, which disagree: the pipeline must run vertex_batch.
struct BothEntryPointsShader : BatchCountingShader {
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, -1.0f);
  }
};

// The same shader one vertex at a time.
struct PerVertexIdShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"id", 1, Qualifier::Flat}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, float(in.vertex_id()));
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), 0.0f, 0.0f, 1.0f);
  }
};

// ---- An exact coverage oracle, written from docs/gl-rules.md rather than from the rasterizer ----

// Pixels whose centre the window-space triangle covers. The vertices must lie on the
// 1/256 grid (no snapping needed) and the values are small, so double arithmetic is exact.
// Tie rule: a centre on an edge counts when the edge is a left edge or a horizontal edge
// with the interior above it.
std::vector<std::pair<int, int>> covered_pixels(std::array<glm::dvec2, 3> v, int width,
                                                int height) {
  auto cross = [](glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; };
  const double area = cross(v[1] - v[0], v[2] - v[0]);
  std::vector<std::pair<int, int>> pixels;
  if (area == 0) return pixels;
  if (area < 0) std::swap(v[1], v[2]);  // counter-clockwise: interior on each edge's left
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const glm::dvec2 p(x + 0.5, y + 0.5);
      bool inside = true;
      for (int e = 0; e < 3 && inside; ++e) {
        const glm::dvec2 a = v[e], b = v[(e + 1) % 3];
        const double side = cross(b - a, p - a);
        // Interior on the left of a -> b: a left edge runs down, a "top-left" horizontal
        // edge with the interior above runs right.
        const bool inclusive = b.y < a.y || (b.y == a.y && b.x > a.x);
        inside = side > 0 || (side == 0 && inclusive);
      }
      if (inside) pixels.emplace_back(x, y);
    }
  }
  return pixels;
}

// Fragment counts of one triangle drawn without depth test or discard: every covered
// pixel is an invocation, every other lane of a 2x2 quad with a covered pixel a helper.
struct QuadCounts {
  uint64_t invocations = 0;
  uint64_t helpers = 0;
};
QuadCounts quad_counts(const std::vector<std::pair<int, int>>& pixels) {
  std::set<std::pair<int, int>> quads;
  for (const auto& [x, y] : pixels) quads.insert({x / 2, y / 2});
  return {pixels.size(), 4 * quads.size() - pixels.size()};
}

glm::vec4 clip_of(glm::dvec2 window, uint32_t width, uint32_t height, double z = 0.5) {
  return clip_from_window(window.x, window.y, z, 1.0, width, height);
}

std::vector<glm::vec4> full_screen_quad() {
  return {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
}

// The counters that must not depend on threads or tiles (all but tiles_touched,
// multi_triangle_batch_lanes and the times).
std::vector<uint64_t> exact_counters(const DrawStatistics& s) {
  return {s.vertices_submitted,
          s.primitives_submitted,
          s.vertex_shader_invocations,
          s.clipping_input_primitives,
          s.clipping_output_primitives,
          s.fragment_shader_invocations,
          s.clipped_primitives,
          s.nonfinite_primitives,
          s.culled_primitives,
          s.degenerate_primitives,
          s.outside_viewport_primitives,
          s.between_pixel_centers_primitives,
          s.outside_scissor_primitives,
          s.rasterized_primitives,
          s.helper_invocations,
          s.early_depth_rejects,
          s.late_depth_rejects,
          s.discarded_fragments,
          s.samples_passed};
}

// Where primitives go: every primitive that leaves the clipper is accounted for once.
void expect_primitives_add_up(const DrawStatistics& s) {
  EXPECT_EQ(s.clipping_output_primitives,
            s.culled_primitives + s.degenerate_primitives + s.outside_viewport_primitives +
                s.between_pixel_centers_primitives + s.outside_scissor_primitives +
                s.rasterized_primitives);
  EXPECT_EQ(s.primitives_submitted, s.clipping_input_primitives + s.nonfinite_primitives);
}

// ---- Vertices and primitives ----

TEST(Statistics, PrimitivesSubmittedPerTopologyIgnoreLeftoverVertices) {
  // GL: a list makes n / 3 triangles, a strip or fan n - 2; leftovers make nothing.
  const uint64_t list[9] = {0, 0, 0, 1, 1, 1, 2, 2, 2};
  const uint64_t strip_or_fan[9] = {0, 0, 0, 1, 2, 3, 4, 5, 6};
  std::vector<glm::vec4> positions;
  for (int i = 0; i < 12; ++i)  // a zig-zag: every triangle of any topology has area
    positions.push_back({-0.9f + 0.15f * float(i), i % 2 ? 0.5f : -0.5f, 0.0f, 1.0f});
  const std::vector<float> data = flatten(positions);
  const VertexAttribute attribute{data, 4};
  Renderer renderer({.threads = 1});
  for (Topology topology :
       {Topology::TriangleList, Topology::TriangleStrip, Topology::TriangleFan}) {
    for (uint32_t n = 0; n <= 8; ++n) {
      for (uint32_t first : {0u, 3u}) {
        Framebuffer framebuffer(8, 8);
        PipelineState state;
        state.topology = topology;
        DrawInput input;
        input.attributes = std::span(&attribute, 1);
        input.first = first;
        input.count = n;
        const DrawStatistics stats =
            renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
        const uint64_t expected = topology == Topology::TriangleList ? list[n] : strip_or_fan[n];
        EXPECT_EQ(stats.vertices_submitted, n) << to_string(topology);
        EXPECT_EQ(stats.primitives_submitted, expected) << to_string(topology) << " n " << n;
        // A non-indexed draw references every vertex of its range, leftovers included.
        EXPECT_EQ(stats.vertex_shader_invocations, n) << to_string(topology) << " n " << n;
        EXPECT_EQ(stats.clipping_input_primitives, expected);
        EXPECT_EQ(stats.clipping_output_primitives, expected);
        expect_primitives_add_up(stats);
      }
    }
  }
}

TEST(Statistics, IndexedDrawsShadeEachReferencedVertexOnce) {
  // Ten vertices; the counting shader records which ids ran and how often.
  std::vector<glm::vec4> positions;
  for (int i = 0; i < 10; ++i)
    positions.push_back({-0.9f + 0.2f * float(i), i % 2 ? 0.8f : -0.8f, 0.0f, 1.0f});
  positions[3] = {0.9f, 0.8f, 0.0f, 1.0f};  // vertices 0, 1, 2, 3 make a quad with 0-2-3
  const std::vector<float> data = flatten(positions);
  const VertexAttribute attribute{data, 4};
  Renderer renderer({.threads = 1});

  struct Case {
    const char* name;
    std::vector<uint32_t> indices;
    uint32_t first, count;
    std::set<uint32_t> expected;  // vertex ids shaded, each exactly once
    uint64_t primitives;
  };
  const Case cases[] = {
      {"quad of 4 vertices and 6 indices", {0, 1, 2, 0, 2, 3}, 0, 6, {0, 1, 2, 3}, 2},
      {"subset of the vertex buffer", {2, 5, 7, 5, 7, 9}, 0, 6, {2, 5, 7, 9}, 2},
      {"from index 3", {2, 5, 7, 5, 7, 9}, 3, 3, {5, 7, 9}, 1},
      {"one vertex repeated", {4, 4, 4, 4, 4, 4}, 0, 6, {4}, 2},
      {"an index past the drawn range is not referenced", {1, 2, 3, 8}, 0, 3, {1, 2, 3}, 1},
  };
  for (const Case& c : cases) {
    for (bool wide : {false, true}) {
      std::vector<std::atomic<uint32_t>> shaded(positions.size());
      const std::vector<uint16_t> u16(c.indices.begin(), c.indices.end());
      DrawInput input;
      input.attributes = std::span(&attribute, 1);
      if (wide)
        input.indices = std::span<const uint32_t>(c.indices);
      else
        input.indices = std::span<const uint16_t>(u16);
      input.first = c.first;
      input.count = c.count;
      Framebuffer framebuffer(8, 8);
      const DrawStatistics stats =
          renderer.draw<CountingShader>(framebuffer, PipelineState{}, input, {shaded.data()});
      EXPECT_EQ(stats.vertex_shader_invocations, c.expected.size()) << c.name;
      EXPECT_EQ(stats.vertices_submitted, c.count) << c.name;
      EXPECT_EQ(stats.primitives_submitted, c.primitives) << c.name;
      for (uint32_t v = 0; v < shaded.size(); ++v)
        EXPECT_EQ(shaded[v].load(), c.expected.count(v) ? 1u : 0u) << c.name << ": vertex " << v;
    }
  }

  // Non-indexed: exactly the vertices first .. first + count - 1.
  std::vector<std::atomic<uint32_t>> shaded(positions.size());
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.first = 4;
  input.count = 3;
  Framebuffer framebuffer(8, 8);
  const DrawStatistics stats =
      renderer.draw<CountingShader>(framebuffer, PipelineState{}, input, {shaded.data()});
  EXPECT_EQ(stats.vertex_shader_invocations, 3u);
  for (uint32_t v = 0; v < shaded.size(); ++v)
    EXPECT_EQ(shaded[v].load(), v >= 4 && v < 7 ? 1u : 0u) << "vertex " << v;
}

TEST(Statistics, BatchVertexShadersShadeEachReferencedVertexOnce) {
  // A 60 x 60 grid of vertices (3600: two vertex-stage tasks), drawn as the triangles of
  // the cells in every third column, so that each row's referenced vertices come in runs
  // of two with gaps between, and each task's last batch is part full (checked below).
  constexpr uint32_t kSide = 60;
  std::vector<glm::vec4> positions;
  for (uint32_t y = 0; y < kSide; ++y)
    for (uint32_t x = 0; x < kSide; ++x)
      positions.push_back({-0.95f + 1.9f * float(x) / float(kSide - 1),
                           -0.95f + 1.9f * float(y) / float(kSide - 1), 0.0f, 1.0f});
  std::vector<uint32_t> indices;
  std::set<uint32_t> referenced;
  for (uint32_t y = 0; y + 1 < kSide; ++y) {
    for (uint32_t x = 0; x + 1 < kSide; ++x) {
      if (x % 3 != 0) continue;
      const uint32_t v = y * kSide + x;
      for (uint32_t corner : {v, v + 1, v + kSide + 1, v, v + kSide + 1, v + kSide}) {
        indices.push_back(corner);
        referenced.insert(corner);
      }
    }
  }
  ASSERT_LT(referenced.size(), positions.size());
  ASSERT_GT(positions.size(), kVerticesPerTask);
  const size_t in_first_task =
      size_t(std::distance(referenced.begin(), referenced.lower_bound(uint32_t(kVerticesPerTask))));
  ASSERT_NE(in_first_task % kVertexBatchSize, 0u);
  ASSERT_NE((referenced.size() - in_first_task) % kVertexBatchSize, 0u);
  const std::vector<float> data = flatten(positions);
  const VertexAttribute attribute{data, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.indices = std::span<const uint32_t>(indices);
  input.count = uint32_t(indices.size());
  for (uint32_t threads : {1u, 2u}) {
    Renderer renderer({.threads = threads});
    std::vector<std::atomic<uint32_t>> shaded(positions.size());
    std::atomic<uint32_t> broken_batches = 0;
    Framebuffer batched(96, 96), single(96, 96);
    const DrawStatistics stats = renderer.draw<BatchCountingShader>(
        batched, PipelineState{}, input, {shaded.data(), &broken_batches});
    EXPECT_EQ(stats.vertex_shader_invocations, referenced.size()) << threads << " threads";
    EXPECT_EQ(broken_batches.load(), 0u) << threads << " threads";
    for (uint32_t v = 0; v < shaded.size(); ++v)
      EXPECT_EQ(shaded[v].load(), referenced.count(v) ? 1u : 0u) << "vertex " << v;
    // Each lane's output reaches its own vertex: the flat ids match the per-vertex shader's,
    // over the pixels the cells cover (about 30 %: a third of the columns, 95 % of the
    // width and height).
    size_t covered = 0;
    for (size_t p = 0; p < batched.pixel_count(); ++p)
      covered += batched.color_data()[p].a == 1.0f;  // cleared to alpha 0
    EXPECT_GT(covered, batched.pixel_count() / 5);
    renderer.draw<PerVertexIdShader>(single, PipelineState{}, input, {});
    EXPECT_EQ(std::memcmp(batched.color_data(0), single.color_data(0),
                          batched.pixel_count() * sizeof(glm::vec4)),
              0)
        << threads << " threads";
    // With both entry points, vertex_batch runs (vertex would write -1).
    Framebuffer both(96, 96);
    std::vector<std::atomic<uint32_t>> shaded_again(positions.size());
    renderer.draw<BothEntryPointsShader>(both, PipelineState{}, input,
                                         {shaded_again.data(), &broken_batches});
    EXPECT_EQ(broken_batches.load(), 0u) << threads << " threads";
    EXPECT_EQ(std::memcmp(both.color_data(0), single.color_data(0),
                          both.pixel_count() * sizeof(glm::vec4)),
              0)
        << threads << " threads";
  }
}

TEST(Statistics, UvSphereDrawnIndexedShadesEachMeshVertexOnce) {
  // 8 stacks, 12 slices: 7 rings of 12 plus 2 poles = 86 vertices, 2 * 12 * 7 = 168
  // triangles. Seen along z with the identity transform, a triangle between slices s and
  // s + 1 faces the viewer exactly when cos of its middle longitude (s + 0.5) * 30 degrees
  // is positive: slices 0-2 and 9-11, half of them, 14 triangles per slice.
  const Mesh mesh = make_uv_sphere(0.8f, 8, 12);
  ASSERT_EQ(mesh.vertex_count(), 86u);
  ASSERT_EQ(mesh.triangle_count(), 168u);
  const std::vector<VertexAttribute> attributes = mesh.attributes();
  const std::vector<uint16_t> u16(mesh.indices.begin(), mesh.indices.end());
  Renderer renderer({.threads = 1});
  for (bool wide : {false, true}) {
    for (CullMode cull : {CullMode::None, CullMode::Back, CullMode::Front}) {
      DrawInput input;
      input.attributes = attributes;
      if (wide)
        input.indices = std::span<const uint32_t>(mesh.indices);
      else
        input.indices = std::span<const uint16_t>(u16);
      input.count = uint32_t(mesh.indices.size());
      PipelineState state;
      state.rasterizer.cull = cull;
      state.depth.test = true;
      Framebuffer framebuffer(64, 64);
      const DrawStatistics stats =
          renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
      EXPECT_EQ(stats.vertex_shader_invocations, mesh.vertex_count());
      EXPECT_EQ(stats.vertices_submitted, 504u);
      EXPECT_EQ(stats.primitives_submitted, 168u);
      EXPECT_EQ(stats.clipped_primitives, 0u);  // radius 0.8: inside the view volume
      EXPECT_EQ(stats.degenerate_primitives, 0u);
      EXPECT_EQ(stats.culled_primitives, cull == CullMode::None ? 0u : 84u);
      EXPECT_EQ(stats.rasterized_primitives, cull == CullMode::None ? 168u : 84u);
      expect_primitives_add_up(stats);
    }
  }
  {
    // Skipping the north cap (the first 12 triangles) leaves the north pole unreferenced.
    DrawInput input;
    input.attributes = attributes;
    input.indices = std::span<const uint32_t>(mesh.indices);
    input.first = 3 * 12;
    input.count = uint32_t(mesh.indices.size()) - 3 * 12;
    Framebuffer framebuffer(64, 64);
    const DrawStatistics stats =
        renderer.draw<shaders::ConstantColorShader>(framebuffer, PipelineState{}, input, {});
    EXPECT_EQ(stats.vertex_shader_invocations, mesh.vertex_count() - 1);
    EXPECT_EQ(stats.primitives_submitted, 156u);
  }
}

// ---- Clipping and where primitives go ----

TEST(Statistics, ClippingCountsAndTheStatsAddUp) {
  // One draw of seven triangles on 16x16 with back faces culled, one of each fate:
  //   T0 visible (window (0,12), (4,12), (0,16))     -> rasterized
  //   T1 clockwise                                   -> culled
  //   T2 collinear                                   -> degenerate
  //   T3 at NDC x 2..3: off screen, inside the guard band -> outside the viewport
  //   T4 a NaN coordinate                            -> non-finite, not even clipped
  //   T5 wholly in front of the near plane (z < -w)  -> clipped to nothing
  //   T6 one vertex past the near plane              -> clipped into two triangles
  // T6 = (-1,-1,0,1), (1,-1,0,1), (0,1,-2,1): its edges to vertex 2 cross z = -w at t = 1/2,
  // at (-0.5, 0) and (0.5, 0) NDC, window (4, 8) and (12, 8); the clipper fans the
  // quadrilateral from vertex 0.
  const uint32_t size = 16;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<glm::vec4> scene = {clip_of({0, 12}, size, size),
                                        clip_of({4, 12}, size, size),
                                        clip_of({0, 16}, size, size),
                                        clip_of({8, 12}, size, size),
                                        clip_of({8, 16}, size, size),
                                        clip_of({12, 12}, size, size),
                                        clip_of({0, 0}, size, size),
                                        clip_of({8, 8}, size, size),
                                        clip_of({16, 16}, size, size),
                                        {2, 0, 0, 1},
                                        {3, 0, 0, 1},
                                        {2, 1, 0, 1},
                                        {-1, -1, 0, 1},
                                        {nan, -1, 0, 1},
                                        {0, 1, 0, 1},
                                        {-1, -1, -2, 1},
                                        {1, -1, -2, 1},
                                        {0, 1, -2, 1},
                                        {-1, -1, 0, 1},
                                        {1, -1, 0, 1},
                                        {0, 1, -2, 1}};
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(size, size);
  PipelineState state;
  state.rasterizer.cull = CullMode::Back;
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, scene, state);

  EXPECT_EQ(stats.vertices_submitted, 21u);
  EXPECT_EQ(stats.vertex_shader_invocations, 21u);
  EXPECT_EQ(stats.primitives_submitted, 7u);
  EXPECT_EQ(stats.nonfinite_primitives, 1u);
  EXPECT_EQ(stats.clipping_input_primitives, 6u);
  EXPECT_EQ(stats.clipped_primitives, 2u);
  EXPECT_EQ(stats.clipping_output_primitives, 6u);  // T0-T3, and T6's two pieces
  EXPECT_EQ(stats.culled_primitives, 1u);
  EXPECT_EQ(stats.degenerate_primitives, 1u);
  EXPECT_EQ(stats.outside_viewport_primitives, 1u);
  EXPECT_EQ(stats.between_pixel_centers_primitives, 0u);
  EXPECT_EQ(stats.outside_scissor_primitives, 0u);
  EXPECT_EQ(stats.rasterized_primitives, 3u);
  expect_primitives_add_up(stats);

  // Fragments: T0 and T6's two pieces, by the oracle.
  const std::array<std::array<glm::dvec2, 3>, 3> drawn = {{
      {{{0, 12}, {4, 12}, {0, 16}}},
      {{{0, 0}, {16, 0}, {12, 8}}},
      {{{0, 0}, {12, 8}, {4, 8}}},
  }};
  std::vector<int> expected(size * size, 0);
  QuadCounts total;
  for (const auto& triangle : drawn) {
    const auto pixels = covered_pixels(triangle, size, size);
    const QuadCounts counts = quad_counts(pixels);
    total.invocations += counts.invocations;
    total.helpers += counts.helpers;
    for (const auto& [x, y] : pixels) ++expected[y * size + x];
  }
  EXPECT_EQ(stats.fragment_shader_invocations, total.invocations);
  EXPECT_EQ(stats.helper_invocations, total.helpers);
  EXPECT_EQ(stats.samples_passed, total.invocations);
  for (uint32_t y = 0; y < size; ++y)
    for (uint32_t x = 0; x < size; ++x)
      EXPECT_EQ(framebuffer.color(x, y).r, float(expected[y * size + x])) << x << "," << y;
  // Hand count for T0: pixels with x + y <= 2 above row 12 (the hypotenuse is exclusive),
  // 6 of them in three quads (4 + 1 + 1 covered): 6 helpers.
  const QuadCounts t0 = quad_counts(covered_pixels(drawn[0], size, size));
  EXPECT_EQ(t0.invocations, 6u);
  EXPECT_EQ(t0.helpers, 6u);
}

TEST(Statistics, ClippingOutputForEachNumberOfOutsideVertices) {
  // Against the near plane alone: one vertex out leaves a quadrilateral (2 triangles), two
  // out a triangle (1), three out nothing (0). One vertex past the near and one past the
  // far plane leaves a pentagon (3).
  struct Case {
    std::vector<glm::vec4> triangle;
    uint64_t output;
  };
  const Case cases[] = {
      {{{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 1, -2, 1}}, 2},
      {{{-1, -1, -2, 1}, {1, -1, 0, 1}, {0, 1, -2, 1}}, 1},
      {{{-1, -1, -2, 1}, {1, -1, -2, 1}, {0, 1, -2, 1}}, 0},
      {{{0, 0.8f, 0, 1}, {-0.8f, -0.8f, 3, 1}, {0.8f, -0.8f, -3, 1}}, 3},
  };
  Renderer renderer({.threads = 1});
  for (const Case& c : cases) {
    Framebuffer framebuffer(16, 16);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, c.triangle);
    EXPECT_EQ(stats.clipping_input_primitives, 1u);
    EXPECT_EQ(stats.clipped_primitives, 1u);
    EXPECT_EQ(stats.clipping_output_primitives, c.output);
    expect_primitives_add_up(stats);
  }
}

TEST(Statistics, OutsideScissorPrimitivesAreCounted) {
  // 16x16 with the scissor (0, 0, 8, 8).
  const uint32_t size = 16;
  Renderer renderer({.threads = 1});
  PipelineState state;
  state.scissor = ScissorRect{0, 0, 8, 8};
  {
    // A full-screen quad: both triangles reach the scissor, 64 fragments.
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer, full_screen_quad(), state);
    EXPECT_EQ(stats.rasterized_primitives, 2u);
    EXPECT_EQ(stats.outside_scissor_primitives, 0u);
    EXPECT_EQ(stats.fragment_shader_invocations, 64u);
    for (uint32_t y = 0; y < size; ++y)
      for (uint32_t x = 0; x < size; ++x)
        EXPECT_EQ(framebuffer.color(x, y).r, x < 8 && y < 8 ? 1.0f : 0.0f) << x << "," << y;
  }
  {
    // On screen but outside the scissor, and off screen: each counted for its reason,
    // nothing shaded.
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer,
                                                        {clip_of({10, 10}, size, size),
                                                         clip_of({14, 10}, size, size),
                                                         clip_of({10, 14}, size, size),
                                                         {2, 0, 0, 1},
                                                         {3, 0, 0, 1},
                                                         {2, 1, 0, 1}},
                                                        state);
    EXPECT_EQ(stats.outside_scissor_primitives, 1u);
    EXPECT_EQ(stats.outside_viewport_primitives, 1u);
    EXPECT_EQ(stats.between_pixel_centers_primitives, 0u);
    EXPECT_EQ(stats.rasterized_primitives, 0u);
    EXPECT_EQ(stats.clipped_primitives, 0u);  // inside the guard band: no clipping needed
    EXPECT_EQ(stats.fragment_shader_invocations, 0u);
    EXPECT_EQ(stats.tiles_touched, 0u);
  }
  {
    // An empty scissor leaves nothing to draw into.
    PipelineState empty;
    empty.scissor = ScissorRect{4, 4, 0, 8};
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer, full_screen_quad(), empty);
    EXPECT_EQ(stats.outside_scissor_primitives, 2u);
    EXPECT_EQ(stats.outside_viewport_primitives, 0u);
    EXPECT_EQ(stats.samples_passed, 0u);
  }
  {
    // The viewport bounds the drawable area the same way: viewport (0, 0, 8, 8), and a
    // triangle at NDC x 1.5..2.5 lands at window x 14..18, past the viewport.
    PipelineState small;
    small.viewport = {0, 0, 8, 8};
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer, {{1.5f, -1, 0, 1}, {2.5f, -1, 0, 1}, {1.5f, 1, 0, 1}}, small);
    EXPECT_EQ(stats.outside_viewport_primitives, 1u);
    EXPECT_EQ(stats.outside_scissor_primitives, 0u);
    EXPECT_EQ(stats.samples_passed, 0u);
  }
}

// Triangles whose bounds hold no pixel centre are counted as such, not as outside a
// scissor: 16x16, centres at k + 0.5.
//   A (3.6, 3.6) (3.9, 3.6) (3.6, 3.9): x and y within 3.6..3.9, between the centres 3.5
//     and 4.5 both ways;
//   B a sliver from x 1 to 10 at y 5.6..5.9: x centres, no y centre;
//   C (6.4, 6.4) (6.8, 6.4) (6.4, 6.8): holds the centre (6.5, 6.5), which it covers;
//   D like A at (10.6, 10.6): between centres, and outside the scissor (0, 0, 8, 8) too,
//     where the first reason (GL rasterizes before it scissors) is the one counted.
TEST(Statistics, PrimitivesBetweenPixelCentresAreNotOutsideTheScissor) {
  const uint32_t size = 16;
  const auto at = [&](double x, double y) { return clip_of({x, y}, size, size); };
  const std::vector<glm::vec4> triangles = {
      at(3.6, 3.6), at(3.9, 3.6), at(3.6, 3.9), at(1.0, 5.6),   at(10.0, 5.6),  at(1.0, 5.9),
      at(6.4, 6.4), at(6.8, 6.4), at(6.4, 6.8), at(10.6, 10.6), at(10.9, 10.6), at(10.6, 10.9)};
  Renderer renderer({.threads = 1});
  for (const bool scissor : {false, true}) {
    PipelineState state;
    if (scissor) state.scissor = ScissorRect{0, 0, 8, 8};
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, triangles, state);
    EXPECT_EQ(stats.between_pixel_centers_primitives, 3u) << scissor;  // A, B and D
    EXPECT_EQ(stats.outside_scissor_primitives, 0u) << scissor;
    EXPECT_EQ(stats.outside_viewport_primitives, 0u) << scissor;
    EXPECT_EQ(stats.rasterized_primitives, 1u) << scissor;  // C
    EXPECT_EQ(stats.fragment_shader_invocations, 1u) << scissor;
    EXPECT_EQ(framebuffer.color(6, 6).r, 1.0f);
    expect_primitives_add_up(stats);
  }
}

// The --stats report of a sphere in the middle of a 512x512 frame without a scissor said
// "outside-scissor primitives 18": they were its slivers between pixel centres.
TEST(Statistics, ASphereWithoutAScissorHasNothingOutsideIt) {
  const Mesh sphere = make_uv_sphere(0.5f, 64, 128);
  std::vector<glm::vec4> triangles;
  for (uint32_t index : sphere.indices) {
    const float* p = &sphere.positions[3 * size_t(index)];
    triangles.push_back(glm::vec4(p[0], p[1], 0.5f * p[2], 1.0f));
  }
  Renderer renderer({.threads = 2});
  Framebuffer framebuffer(512, 512);
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, triangles);
  EXPECT_EQ(stats.outside_scissor_primitives, 0u);
  EXPECT_EQ(stats.outside_viewport_primitives, 0u);
  EXPECT_GT(stats.between_pixel_centers_primitives, 0u);
  expect_primitives_add_up(stats);
}

// ---- Fragments ----

TEST(Statistics, FullScreenQuadShadesEveryPixelOnce) {
  // W x H invocations and samples; helpers by hand for squares (an N x N quad split on its
  // diagonal shades 2N helpers: on each of the N/2 diagonal quads, 1 for the lower
  // triangle and 3 for the upper), by the oracle otherwise.
  struct Case {
    uint32_t width, height;
    int64_t helpers;  // -1: from the oracle
  };
  const Case cases[] = {{4, 4, 8},  {8, 8, 16},  {64, 64, 128}, {1, 1, 3},
                        {3, 5, -1}, {13, 7, -1}, {2, 1, -1}};
  Renderer renderer({.threads = 1});
  for (const Case& c : cases) {
    Framebuffer framebuffer(c.width, c.height);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, full_screen_quad());
    const uint64_t pixels = uint64_t(c.width) * c.height;
    uint64_t helpers = uint64_t(c.helpers);
    if (c.helpers < 0) {
      const glm::dvec2 a(0, 0), b(c.width, 0), d(c.width, c.height), e(0, c.height);
      const int w = int(c.width), h = int(c.height);
      helpers = quad_counts(covered_pixels({a, b, d}, w, h)).helpers +
                quad_counts(covered_pixels({a, d, e}, w, h)).helpers;
    }
    EXPECT_EQ(stats.fragment_shader_invocations, pixels) << c.width << "x" << c.height;
    EXPECT_EQ(stats.samples_passed, pixels) << c.width << "x" << c.height;
    EXPECT_EQ(stats.helper_invocations, helpers) << c.width << "x" << c.height;
    EXPECT_EQ(stats.early_depth_rejects + stats.late_depth_rejects + stats.discarded_fragments, 0u);
  }
}

TEST(Statistics, HelperInvocationsOfPartlyCoveredQuads) {
  // Window (0,0), (2,0), (0,2): the centres (1.5, 0.5) and (0.5, 1.5) lie on the
  // hypotenuse, a right edge, so only (0.5, 0.5) is covered: 1 invocation, 3 helpers.
  // (0,0), (3,0), (0,3): (0,0), (1,0), (0,1) covered in quad (0,0): 3 and 1.
  // (1,1), (3,1), (1,3): only pixel (1,1), lane 3 of quad (0,0): 1 and 3.
  // (1,1), (6,1), (1,6): by the oracle, across four quads.
  struct Case {
    std::array<glm::dvec2, 3> window;
    int64_t invocations, helpers;  // -1: from the oracle
  };
  const Case cases[] = {
      {{{{0, 0}, {2, 0}, {0, 2}}}, 1, 3},
      {{{{0, 0}, {3, 0}, {0, 3}}}, 3, 1},
      {{{{1, 1}, {3, 1}, {1, 3}}}, 1, 3},
      {{{{1, 1}, {6, 1}, {1, 6}}}, -1, -1},
      {{{{0.5, 0.25}, {7.75, 3.5}, {2.25, 7.125}}}, -1, -1},
      // Edges through pixel centres, where the tie rule decides: the bottom edge y = 0.5
      // (interior above) and the left edge x = 0.5 are inclusive, the hypotenuse
      // x + y = 7 exclusive: the pixels with x + y <= 5, 21 of them.
      {{{{0.5, 0.5}, {6.5, 0.5}, {0.5, 6.5}}}, 21, -1},
      // The top edge y = 6.5 (interior below) and the diagonal x = y (running up-right, a
      // right edge) are exclusive, the left edge x = 0.5 inclusive: y < 6.5 and y > x,
      // 1 + 2 + 3 + 4 + 5 = 15 pixels.
      {{{{0.5, 0.5}, {6.5, 6.5}, {0.5, 6.5}}}, 15, -1},
  };
  const uint32_t size = 8;
  Renderer renderer({.threads = 1});
  for (const Case& c : cases) {
    const QuadCounts oracle = quad_counts(covered_pixels(c.window, size, size));
    QuadCounts expected = oracle;
    if (c.invocations >= 0) {
      expected.invocations = uint64_t(c.invocations);
      EXPECT_EQ(oracle.invocations, expected.invocations);  // the oracle agrees with the hand count
    }
    if (c.helpers >= 0) {
      expected.helpers = uint64_t(c.helpers);
      EXPECT_EQ(oracle.helpers, expected.helpers);
    }
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer,
                               {clip_of(c.window[0], size, size), clip_of(c.window[1], size, size),
                                clip_of(c.window[2], size, size)});
    EXPECT_EQ(stats.fragment_shader_invocations, expected.invocations) << c.window[1].x;
    EXPECT_EQ(stats.helper_invocations, expected.helpers) << c.window[1].x;
    EXPECT_EQ(stats.samples_passed, expected.invocations) << c.window[1].x;
  }
}

TEST(Statistics, DepthRejectsAndSamplesPassedAccountForEveryCoveredSample) {
  // A depth-tested sphere: every covered sample is either rejected early or passes,
  // and the covered samples are those of the same draw without the depth test.
  const Mesh mesh = make_uv_sphere(0.8f, 10, 16);
  const std::vector<VertexAttribute> attributes = mesh.attributes();
  const DrawInput input = indexed_draw(attributes, mesh.indices);
  Renderer renderer({.threads = 1});
  Framebuffer plain_framebuffer(48, 48);
  const DrawStatistics plain =
      renderer.draw<shaders::ConstantColorShader>(plain_framebuffer, PipelineState{}, input, {});
  PipelineState state;
  state.depth.test = true;
  Framebuffer framebuffer(48, 48);
  const DrawStatistics tested =
      renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
  EXPECT_GT(tested.early_depth_rejects, 0u);
  EXPECT_EQ(tested.samples_passed + tested.early_depth_rejects, plain.samples_passed);
  EXPECT_EQ(tested.fragment_shader_invocations, tested.samples_passed);
  EXPECT_EQ(tested.late_depth_rejects, 0u);
}

// ---- Tiles ----

TEST(Statistics, TilesTouchedByAFullScreenQuad) {
  // 128x128 split into k x k tiles (k = 128 / tile size). The lower-right triangle (x >= y)
  // meets the tiles on and below the diagonal, k (k + 1) / 2; the upper-left one those on
  // and above it: k (k + 1) in all. The tile just above a diagonal tile is missed by the
  // lower triangle: its best sample (64 t - 0.5, 64 t + 0.5) lies above x = y.
  struct Case {
    uint32_t tile_size;
    uint64_t tiles;
  };
  const Case cases[] = {{8, 16 * 17}, {16, 8 * 9}, {32, 4 * 5}, {64, 2 * 3}, {128, 2}, {1024, 2}};
  for (const Case& c : cases) {
    Renderer renderer({.threads = 1, .tile_size = c.tile_size});
    Framebuffer framebuffer(128, 128);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, full_screen_quad());
    EXPECT_EQ(stats.tiles_touched, c.tiles) << "tile size " << c.tile_size;
    // Everything else is independent of the tile size.
    EXPECT_EQ(stats.rasterized_primitives, 2u);
    EXPECT_EQ(stats.fragment_shader_invocations, 128u * 128u);
    EXPECT_EQ(stats.helper_invocations, 2u * 128u);
    for (uint32_t y = 0; y < 128; y += 9)
      for (uint32_t x = 0; x < 128; x += 7) ASSERT_EQ(framebuffer.color(x, y).r, 1.0f);
  }
}

TEST(Statistics, TilesTouchedBySmallTriangles) {
  // 128x128 with 64-pixel tiles.
  //   (10,10), (20,10), (10,20): inside tile 0                          -> 1
  //   (60,10), (70,10), (60,20): covers (64.5, 10.5), crosses x = 64    -> 2
  //   (60,60), (68,60), (60,68): its bounds meet 4 tiles but the best sample of the
  //   top-right one, (64.5, 64.5), is past the hypotenuse x + y = 128   -> 3
  //   (60,60), (70,60), (60,70): now (64.5, 64.5) is inside             -> 4
  struct Case {
    std::array<glm::dvec2, 3> window;
    uint64_t tiles;
  };
  const Case cases[] = {
      {{{{10, 10}, {20, 10}, {10, 20}}}, 1},
      {{{{60, 10}, {70, 10}, {60, 20}}}, 2},
      {{{{60, 60}, {68, 60}, {60, 68}}}, 3},
      {{{{60, 60}, {70, 60}, {60, 70}}}, 4},
  };
  Renderer renderer({.threads = 1, .tile_size = 64});
  for (const Case& c : cases) {
    Framebuffer framebuffer(128, 128);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer,
                               {clip_of(c.window[0], 128, 128), clip_of(c.window[1], 128, 128),
                                clip_of(c.window[2], 128, 128)});
    EXPECT_EQ(stats.tiles_touched, c.tiles) << c.window[1].x << "," << c.window[2].y;
    EXPECT_EQ(stats.fragment_shader_invocations, covered_pixels(c.window, 128, 128).size());
  }
}

TEST(Statistics, MultiTriangleBatchLanesAreThoseOfBatchesOfSeveralTriangles) {
  // A batch takes up to 4 quads in primitive order; when they come from more than one
  // triangle, each lane is shaded with its own quad's triangle data. One 16x16 tile.
  Renderer renderer({.threads = 1, .tile_size = 16});
  {
    // One triangle over the lower-right half: every batch is of its quads alone.
    Framebuffer framebuffer(16, 16);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer,
        {clip_of({0, 0}, 16, 16), clip_of({16, 0}, 16, 16), clip_of({16, 16}, 16, 16)});
    EXPECT_GT(stats.fragment_shader_invocations, 0u);
    EXPECT_EQ(stats.multi_triangle_batch_lanes, 0u);
  }
  // Then small triangles, each around the lower-left pixel centre of a quad (quad q at
  // (2 (q % 8), 2 (q / 8))): one fragment and three helpers each. Quads 0 to count - 1:
  // no two on one pixel, so the batches are the quads four at a time, of four triangles
  // each, but for the last one when count % 4 == 1: a batch of one quad is one triangle's.
  // A triangle on a pixel the batch already covers ships the batch first: {0, 0} is two
  // batches of one triangle; {0, 1, 0} is {0, 1}, of two, then {0}.
  const auto first_quads = [](uint32_t count) {
    std::vector<uint32_t> quads(count);
    for (uint32_t q = 0; q < count; ++q) quads[q] = q;
    return quads;
  };
  const struct {
    std::vector<uint32_t> quads;
    uint64_t multi_lanes;
  } cases[] = {{first_quads(64), 256},
               {first_quads(63), 252},
               {first_quads(62), 248},
               {first_quads(61), 240},
               {{0}, 0},
               {{0, 0}, 0},
               {{0, 1, 0}, 8}};
  for (const auto& c : cases) {
    std::vector<glm::vec4> triangles;
    for (const uint32_t quad : c.quads) {
      const glm::dvec2 centre(2 * (quad % 8) + 0.5, 2 * (quad / 8) + 0.5);
      for (const glm::dvec2 offset :
           {glm::dvec2(-0.25, -0.25), glm::dvec2(0.5, -0.25), glm::dvec2(-0.25, 0.5)})
        triangles.push_back(clip_of(centre + offset, 16, 16));
    }
    Framebuffer framebuffer(16, 16);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, triangles);
    const uint64_t count = c.quads.size();
    EXPECT_EQ(stats.fragment_shader_invocations, count) << count << " triangles";
    EXPECT_EQ(stats.helper_invocations, 3 * count) << count << " triangles";
    EXPECT_EQ(stats.multi_triangle_batch_lanes, c.multi_lanes) << count << " triangles";
  }
}

TEST(Statistics, SliversBetweenPixelCentresAreRasterizedButNotBinned) {
  // Random triangles with vertices on a quarter-pixel grid spanning at most 2x2 pixels, in
  // one 64-pixel tile: their samples often lie exactly on an edge or a vertex. Setup tests
  // the samples of such small bounds itself (raster/src/triangle_setup.h): one that covers none
  // still counts as rasterized but is binned into no tile; one that covers a sample is
  // binned into its one tile and shades exactly the pixels the reference covers.
  std::mt19937 random(20261214);
  std::uniform_int_distribution<int> base(8, 55), quarter(0, 8);
  Renderer renderer({.threads = 1, .tile_size = 64});
  uint32_t uncovered = 0, covered = 0;
  for (int draw = 0; draw < 2000; ++draw) {
    const glm::dvec2 origin(base(random), base(random));
    std::array<glm::dvec2, 3> window;
    for (glm::dvec2& v : window) v = origin + glm::dvec2(quarter(random), quarter(random)) / 4.0;
    const glm::dvec2 low = glm::min(window[0], glm::min(window[1], window[2]));
    const glm::dvec2 high = glm::max(window[0], glm::max(window[1], window[2]));
    // The bounds hold a pixel centre (x + 0.5, y + 0.5) in both directions.
    const bool centre_inside = std::ceil(low.x - 0.5) <= std::floor(high.x - 0.5) &&
                               std::ceil(low.y - 0.5) <= std::floor(high.y - 0.5);
    const glm::dvec2 a = window[1] - window[0], b = window[2] - window[0];
    const bool has_area = a.x * b.y - a.y * b.x != 0;
    const std::vector<std::pair<int, int>> pixels = covered_pixels(window, 64, 64);
    Framebuffer framebuffer(64, 64);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer,
        {clip_of(window[0], 64, 64), clip_of(window[1], 64, 64), clip_of(window[2], 64, 64)});
    const auto where = ::testing::Message() << "triangle (" << window[0].x << ", " << window[0].y
                                            << "), (" << window[1].x << ", " << window[1].y
                                            << "), (" << window[2].x << ", " << window[2].y << ")";
    ASSERT_EQ(stats.rasterized_primitives, has_area && centre_inside ? 1u : 0u) << where;
    ASSERT_EQ(stats.fragment_shader_invocations, pixels.size()) << where;
    ASSERT_EQ(stats.tiles_touched, pixels.empty() ? 0u : 1u) << where;
    if (stats.rasterized_primitives == 1) ++(pixels.empty() ? uncovered : covered);
  }
  // Both kinds occur often enough for the test to mean something.
  EXPECT_GT(uncovered, 100u);
  EXPECT_GT(covered, 100u);
}

TEST(Statistics, ASliverWhoseOnlySampleIsPastTheFramebufferIsNotBinned) {
  // Thin triangles over the right (top) edge of a 10x10 framebuffer: their pixel bounds
  // are two pixels wide (high) and clamp to one, the last column (row). The only sample
  // they cover is the clamped-off pixel's, so setup's quad test must leave that lane out
  // and find them covering nothing: rasterized, binned nowhere, no fragment.
  const std::array<glm::dvec2, 3> right{{{9.25, 5.0}, {10.75, 5.25}, {10.75, 6.0}}};
  const std::array<glm::dvec2, 3> top{{{5.0, 9.25}, {5.25, 10.75}, {6.0, 10.75}}};
  ASSERT_EQ(covered_pixels(right, 16, 16), (std::vector<std::pair<int, int>>{{10, 5}}));
  ASSERT_EQ(covered_pixels(top, 16, 16), (std::vector<std::pair<int, int>>{{5, 10}}));
  Renderer renderer({.threads = 1, .tile_size = 64});
  for (const auto& window : {right, top}) {
    Framebuffer framebuffer(10, 10);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer,
        {clip_of(window[0], 10, 10), clip_of(window[1], 10, 10), clip_of(window[2], 10, 10)});
    EXPECT_EQ(stats.rasterized_primitives, 1u) << window[0].x;
    EXPECT_EQ(stats.tiles_touched, 0u) << window[0].x;
    EXPECT_EQ(stats.fragment_shader_invocations, 0u) << window[0].x;
  }
}

TEST(Statistics, BinningFindsEveryPixelsTileByIntegerDivision) {
  // Binning places bounds in tiles with TileGrid::tile_of (a reciprocal multiply); it must
  // agree with integer division for every pixel of the largest framebuffer and every tile
  // size the renderer allows.
  for (uint32_t size = kMinTileSize; size <= kMaxTileSize; size += 2) {
    const TileGrid grid = make_tile_grid(kMaxFramebufferSize, 1, size);
    for (int32_t pixel = 0; pixel < int32_t(kMaxFramebufferSize); ++pixel)
      ASSERT_EQ(grid.tile_of(pixel), uint32_t(pixel) / size)
          << "pixel " << pixel << ", tile size " << size;
  }
}

TEST(Statistics, CountsDoNotDependOnThreadsOrTileSize) {
  const Mesh mesh = make_uv_sphere(0.9f, 12, 20);
  const std::vector<VertexAttribute> attributes = mesh.attributes();
  const DrawInput input = indexed_draw(attributes, mesh.indices);
  PipelineState state;
  state.depth.test = true;
  state.rasterizer.cull = CullMode::Back;
  std::vector<uint64_t> reference;
  for (const RendererOptions options : {RendererOptions{1, 64}, RendererOptions{2, 8},
                                        RendererOptions{2, 16}, RendererOptions{1, 1024}}) {
    Renderer renderer(options);
    Framebuffer framebuffer(70, 50);
    const DrawStatistics stats =
        renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
    EXPECT_EQ(stats.vertex_shader_invocations, mesh.vertex_count());
    EXPECT_GT(stats.samples_passed, 0u);
    if (reference.empty())
      reference = exact_counters(stats);
    else
      EXPECT_EQ(exact_counters(stats), reference)
          << options.threads << " threads, tile " << options.tile_size;
  }
}

TEST(Statistics, StageTimesSplitTheRasterTimeWithoutLosingAny) {
  // The estimated split (rasterization, fragment shading, output, idle) adds up to the
  // measured raster-and-fragment time exactly, for a draw of many batches, a draw of one,
  // and a draw that makes no fragment at all (none of it is then shading or output).
  Renderer renderer({.threads = 2, .tile_size = 16});
  for (const uint32_t size : {256u, 2u}) {
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, full_screen_quad());
    EXPECT_GT(stats.fragment_shader_invocations, 0u);
    EXPECT_EQ(
        stats.rasterization_ns + stats.fragment_shading_ns + stats.output_ns + stats.raster_idle_ns,
        stats.raster_and_fragment_ns)
        << size;
  }
  Framebuffer framebuffer(64, 64);
  const std::vector<glm::vec4> off_screen{{3, 3, 0, 1}, {4, 3, 0, 1}, {3, 4, 0, 1}};
  const DrawStatistics empty = testing::draw_counting(renderer, framebuffer, off_screen);
  EXPECT_EQ(empty.fragment_shader_invocations, 0u);
  EXPECT_EQ(empty.fragment_shading_ns + empty.output_ns, 0u);
  EXPECT_EQ(empty.rasterization_ns + empty.raster_idle_ns, empty.raster_and_fragment_ns);
}

TEST(Statistics, StageSplitGivesTheThreadsIdleTimeItsOwnPart) {
  // split_raster_time's arithmetic, on counters written by hand. A pass of 500 cycles on 2
  // threads could have held 1000 cycles of tiles; its tiles took 600, so 40 % of it was
  // idle. Of the tiles' 600 cycles, the sampled batches (2 of 8, so each stands for 4)
  // spent 30 shading and 15 on output: 120 and 60 cycles, a fifth and a tenth of 600.
  FragmentCounters counters;
  counters.tile_cycles = 600;
  counters.batches = 8;
  counters.timed_batches = 2;
  counters.shading_cycles = 30;
  counters.output_cycles = 15;
  DrawStatistics stats;
  stats.raster_and_fragment_ns = 10000;
  split_raster_time(counters, 500, 2, stats);
  EXPECT_EQ(stats.raster_idle_ns, 4000u);
  EXPECT_EQ(stats.fragment_shading_ns, 1200u);  // 6000 ns of work, a fifth of it
  EXPECT_EQ(stats.output_ns, 600u);
  EXPECT_EQ(stats.rasterization_ns, 4200u);

  // On 1 thread the same tiles in a pass of 600 cycles leave nothing idle.
  split_raster_time(counters, 600, 1, stats);
  EXPECT_EQ(stats.raster_idle_ns, 0u);
  EXPECT_EQ(stats.fragment_shading_ns, 2000u);
  EXPECT_EQ(stats.output_ns, 1000u);
  EXPECT_EQ(stats.rasterization_ns, 7000u);

  // A pass timed as shorter than its tiles counts as all busy; with no sampled batch the
  // busy time is all rasterization.
  counters.timed_batches = 0;
  split_raster_time(counters, 250, 2, stats);
  EXPECT_EQ(stats.raster_idle_ns, 0u);
  EXPECT_EQ(stats.fragment_shading_ns + stats.output_ns, 0u);
  EXPECT_EQ(stats.rasterization_ns, 10000u);
}

TEST(Statistics, TilePassThreadsAreThoseThatCouldTakeATile) {
  // The pool's threads, at most one per tile; a single tile runs on the calling thread.
  EXPECT_EQ(tile_pass_threads(2, 1), 1u);
  EXPECT_EQ(tile_pass_threads(2, 0), 1u);
  EXPECT_EQ(tile_pass_threads(2, 4), 2u);
  EXPECT_EQ(tile_pass_threads(8, 3), 3u);
  EXPECT_EQ(tile_pass_threads(1, 135), 1u);
  EXPECT_EQ(tile_pass_threads(16, 135), 16u);
}

TEST(Statistics, StatisticsAddUpAcrossDraws) {
  // operator+= sums every field (a frame's total is the sum of its draws).
  using Field = uint64_t DrawStatistics::*;
  constexpr Field kFields[] = {&DrawStatistics::vertices_submitted,
                               &DrawStatistics::primitives_submitted,
                               &DrawStatistics::vertex_shader_invocations,
                               &DrawStatistics::clipping_input_primitives,
                               &DrawStatistics::clipping_output_primitives,
                               &DrawStatistics::fragment_shader_invocations,
                               &DrawStatistics::clipped_primitives,
                               &DrawStatistics::nonfinite_primitives,
                               &DrawStatistics::culled_primitives,
                               &DrawStatistics::degenerate_primitives,
                               &DrawStatistics::outside_viewport_primitives,
                               &DrawStatistics::between_pixel_centers_primitives,
                               &DrawStatistics::outside_scissor_primitives,
                               &DrawStatistics::rasterized_primitives,
                               &DrawStatistics::tiles_touched,
                               &DrawStatistics::helper_invocations,
                               &DrawStatistics::early_depth_rejects,
                               &DrawStatistics::late_depth_rejects,
                               &DrawStatistics::discarded_fragments,
                               &DrawStatistics::samples_passed,
                               &DrawStatistics::multi_triangle_batch_lanes,
                               &DrawStatistics::vertex_stage_ns,
                               &DrawStatistics::setup_and_binning_ns,
                               &DrawStatistics::raster_and_fragment_ns,
                               &DrawStatistics::rasterization_ns,
                               &DrawStatistics::fragment_shading_ns,
                               &DrawStatistics::output_ns,
                               &DrawStatistics::raster_idle_ns};
  // ... and draw_id, which names a draw rather than counting: a sum keeps the left side's.
  static_assert(sizeof(DrawStatistics) == (std::size(kFields) + 1) * sizeof(uint64_t),
                "a counter was added: list it here");
  DrawStatistics a, b;
  for (size_t i = 0; i < std::size(kFields); ++i) {
    a.*kFields[i] = 1000 + i;
    b.*kFields[i] = 7 * i + 1;
  }
  a.draw_id = 5;
  b.draw_id = 9;
  a += b;
  for (size_t i = 0; i < std::size(kFields); ++i)
    EXPECT_EQ(a.*kFields[i], 1000 + i + 7 * i + 1) << "field " << i;
  EXPECT_EQ(a.draw_id, 5u);
}

}  // namespace
}  // namespace shadelab
