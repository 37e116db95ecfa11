// Fragment traces, checked against values computed here: a pixel centre on a shared edge
// (which triangle wins, by which edge's tie rule), a helper lane of a partly covered quad, a
// depth-test failure, a triangle cut by the near plane (the varyings at the clipper's new
// vertices, in double) with a flat varying, and the exact reference (integer barycentrics,
// double varyings, float errors in ulps). Snapped positions and edge values are recomputed
// from the window coordinates, not taken from the library.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "shadelab/shadelab.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::clip_from_window;
using testing::flatten;
using testing::ScalarDraw;
using testing::ThreeQualifierShader;

DrawTrace trace_pixel(int32_t x, int32_t y) {
  return DrawTrace{{{x, y, x, y}}, {}};
}

// The fixed-point position of window coordinate v: round to nearest, ties to even.
int64_t snapped(double v) {
  return int64_t(std::nearbyint(v * 256.0));
}

TEST(Trace, SharedEdgeThroughAPixelCentreShowsTheTieRule) {
  // Two triangles sharing the vertical edge x = 4.5, which passes through the centres of
  // column 4. A left edge is inclusive: the right triangle (whose left edge it is) wins.
  const uint32_t width = 8, height = 8;
  auto at = [&](double x, double y) { return clip_from_window(x, y, 0.5, 1.0, width, height); };
  const ScalarDraw draw(
      {at(0.5, 0.5), at(4.5, 0.5), at(4.5, 7.5),   // left: shared edge on its right
       at(4.5, 0.5), at(7.5, 0.5), at(4.5, 7.5)},  // right: shared edge on its left
      {1, 2, 3, 4, 5, 6});
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(width, height);
  DrawTrace trace = trace_pixel(4, 3);
  renderer.draw<ThreeQualifierShader>(framebuffer, PipelineState{}, draw.input, {}, &trace);
  const FragmentTrace* winner = nullptr;
  const FragmentTrace* loser = nullptr;
  for (const FragmentTrace& f : trace.fragments) {
    EXPECT_EQ(f.x, 4);
    EXPECT_EQ(f.y, 3);
    (f.covered ? winner : loser) = &f;
  }
  ASSERT_NE(winner, nullptr);
  EXPECT_EQ(winner->primitive_id, 1u);
  EXPECT_TRUE(winner->written);
  EXPECT_FALSE(winner->helper);
  // For the left triangle x = 4.5 is a right edge (exclusive): it covers no pixel of quad
  // (4..5, 2..3), so it generates nothing there.
  EXPECT_EQ(loser, nullptr);
  // The winner's edge on x = 4.5: E = 0 at the centre, and inclusive.
  int zero_edges = 0;
  for (int e = 0; e < 3; ++e) {
    if (winner->edge[e] != 0) continue;
    ++zero_edges;
    EXPECT_TRUE(winner->edge_inclusive[e]) << "edge " << e;
  }
  EXPECT_EQ(zero_edges, 1);
  // Its vertices, snapped: (4.5, 0.5), (7.5, 0.5), (4.5, 7.5) in some rotation.
  std::vector<std::pair<int64_t, int64_t>> expected{
      {snapped(4.5), snapped(0.5)}, {snapped(7.5), snapped(0.5)}, {snapped(4.5), snapped(7.5)}};
  for (int v = 0; v < 3; ++v)
    EXPECT_NE(std::find(expected.begin(), expected.end(),
                        std::pair<int64_t, int64_t>{winner->fixed_x[v], winner->fixed_y[v]}),
              expected.end());
  EXPECT_EQ(winner->twice_area, snapped(3.0) * snapped(7.0));
}

TEST(Trace, EdgeValuesAndBarycentricsAreExact) {
  // One triangle off the grid; every traced pixel's edge values are recomputed here from
  // the snapped vertices, and the barycentrics from them.
  const uint32_t width = 16, height = 16;
  const std::array<glm::dvec2, 3> window{{{1.3, 2.7}, {14.6, 4.1}, {6.2, 13.9}}};
  const std::array<double, 3> w{1.0, 2.0, 0.5};
  std::vector<glm::vec4> clip;
  for (int i = 0; i < 3; ++i)
    clip.push_back(clip_from_window(window[i].x, window[i].y, 0.3, w[i], width, height));
  const ScalarDraw draw(clip, {10, 20, 40});
  Renderer renderer({.threads = 2, .tile_size = 8});
  Framebuffer framebuffer(width, height);
  DrawTrace trace{{{0, 0, 15, 15}}, {}};
  renderer.draw<ThreeQualifierShader>(framebuffer, PipelineState{}, draw.input, {}, &trace);
  ASSERT_GT(trace.fragments.size(), 40u);
  for (const FragmentTrace& f : trace.fragments) {
    SCOPED_TRACE(std::to_string(f.x) + "," + std::to_string(f.y));
    EXPECT_FALSE(f.clipped);
    EXPECT_EQ(f.vertex_index, (std::array<uint32_t, 3>{0, 1, 2}));
    EXPECT_EQ(f.provoking, 2u);
    const int64_t px = int64_t(f.x) * 256 + 128, py = int64_t(f.y) * 256 + 128;
    int64_t sum = 0;
    for (int e = 0; e < 3; ++e) {
      const int s = (e + 1) % 3, t = (e + 2) % 3;
      const int64_t expected = int64_t(f.fixed_y[s] - f.fixed_y[t]) * (px - f.fixed_x[s]) +
                               int64_t(f.fixed_x[t] - f.fixed_x[s]) * (py - f.fixed_y[s]);
      EXPECT_EQ(f.edge[e], expected) << "edge " << e;
      sum += f.edge[e];
    }
    EXPECT_EQ(sum, f.twice_area);  // the three sub-areas make the whole
    bool inside = true;
    for (int e = 0; e < 3; ++e) inside = inside && f.edge[e] >= (f.edge_inclusive[e] ? 0 : 1);
    EXPECT_EQ(f.covered, inside);
    const ExactReference exact = exact_reference(f);
    EXPECT_EQ(exact.denominator, f.twice_area);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(f.screen_barycentric[i], double(f.edge[i]) / double(f.twice_area), 4e-7);
    if (!f.shaded) continue;
    ASSERT_EQ(exact.error_ulps.size(), 3u);
    // The float path, against its double reference: a few ulps for smooth and
    // noperspective, exact for flat (the provoking value, vertex 2's: 40).
    EXPECT_LE(exact.error_ulps[0], 8);
    EXPECT_LE(exact.error_ulps[1], 8);
    EXPECT_EQ(f.varyings[2], 40.0f);
    EXPECT_EQ(exact.error_ulps[2], 0);
    // Its vertex values, vertex by vertex: the set-up vertex's original value.
    for (int v = 0; v < 3; ++v) {
      ASSERT_GE(f.setup_vertex[v], 0);
      const float original = std::array<float, 3>{10, 20, 40}[size_t(f.setup_vertex[v])];
      EXPECT_EQ(f.vertex_varyings[size_t(v) * 3 + 0], original);
    }
  }
}

TEST(Trace, HelperLaneOfAPartlyCoveredQuad) {
  // A triangle whose hypotenuse x + y = 5.8 leaves only pixel (2, 2) of quad (2..3, 2..3)
  // covered: the quad shades the other three as helpers, with varyings extrapolated from
  // the triangle's plane.
  const uint32_t width = 8, height = 8;
  auto at = [&](double x, double y) { return clip_from_window(x, y, 0.5, 1.0, width, height); };
  const ScalarDraw draw({at(0.0, 0.0), at(5.8, 0.0), at(0.0, 5.8)}, {0.0f, 5.8f, 11.6f});
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(width, height);
  DrawTrace trace{{{2, 2, 3, 3}}, {}};
  renderer.draw<ThreeQualifierShader>(framebuffer, PipelineState{}, draw.input, {}, &trace);
  ASSERT_EQ(trace.fragments.size(), 4u);
  for (const FragmentTrace& f : trace.fragments) {
    const bool covered = f.x + 0.5 + f.y + 0.5 < 5.8;
    EXPECT_EQ(f.covered, covered) << f.x << "," << f.y;
    EXPECT_EQ(f.helper, !covered) << f.x << "," << f.y;
    EXPECT_EQ(f.written, covered);
    // The noperspective value on the snapped triangle (legs 5.8 snapped to 1485 / 256):
    // (x_c + 2 y_c) * 5.8 / leg at the centre (x_c, y_c), extrapolated at the helpers.
    const double leg = double(snapped(5.8)) / 256.0;
    ASSERT_EQ(f.varyings.size(), 3u);
    EXPECT_NEAR(f.varyings[1], ((f.x + 0.5) + 2 * (f.y + 0.5)) * 5.8 / leg, 1e-5)
        << f.x << "," << f.y;
  }
  EXPECT_FALSE(trace.fragments[3].covered);  // (3, 3), last in pixel order
  EXPECT_TRUE(trace.fragments[3].helper);
}

TEST(Trace, DepthTestFailureShowsTheStoredDepth) {
  const uint32_t width = 8, height = 8;
  auto quad = [&](double z) {
    std::vector<glm::vec4> clip;
    for (const auto& [x, y] :
         std::vector<std::pair<double, double>>{{0, 0}, {8, 0}, {8, 8}, {0, 0}, {8, 8}, {0, 8}})
      clip.push_back(clip_from_window(x, y, z, 1.0, width, height));
    return clip;
  };
  const ScalarDraw near(quad(0.25), {1, 1, 1, 1, 1, 1}), far(quad(0.75), {2, 2, 2, 2, 2, 2});
  PipelineState state;
  state.depth.test = true;
  Renderer renderer({.threads = 2});
  Framebuffer framebuffer(width, height);
  renderer.draw<ThreeQualifierShader>(framebuffer, state, near.input, {});
  DrawTrace trace = trace_pixel(5, 6);
  renderer.draw<ThreeQualifierShader>(framebuffer, state, far.input, {}, &trace);
  ASSERT_EQ(trace.fragments.size(), 1u);
  const FragmentTrace& f = trace.fragments[0];
  EXPECT_TRUE(f.covered);
  EXPECT_EQ(f.depth_test, DepthTestResult::FailedEarly);
  EXPECT_EQ(f.stored_depth, 0.25f);
  EXPECT_EQ(f.depth, 0.75f);
  EXPECT_FALSE(f.shaded);  // its quad lost every lane before shading
  EXPECT_FALSE(f.written);
  EXPECT_EQ(framebuffer.color(5, 6).r, 1.0f);
}

TEST(Trace, NearPlaneClippingShowsTheNewVerticesValues) {
  // A triangle with one vertex behind the eye (w = -1): the clipper cuts it at z = -w. The
  // values at the new vertices are the clip-space lerp, computed here in double.
  const uint32_t width = 32, height = 32;
  const std::array<glm::dvec4, 3> clip{
      {{-0.8, -0.8, 0.0, 1.0}, {0.8, -0.8, 0.0, 1.0}, {0.0, 0.4, -1.5, -1.0}}};
  const std::array<float, 3> values{2, 4, 10};
  std::vector<glm::vec4> positions;
  for (const glm::dvec4& c : clip) positions.push_back(glm::vec4(c));
  const ScalarDraw draw(positions, {values[0], values[1], values[2]});
  PipelineState state;
  state.provoking_vertex = ProvokingVertex::First;  // flat = vertex 0's value, 2
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(width, height);
  DrawTrace trace{{{0, 0, 31, 31}}, {}};
  renderer.draw<ThreeQualifierShader>(framebuffer, state, draw.input, {}, &trace);
  // The new vertices, on edges 0-2 and 1-2 at t where z + w = 0.
  auto lerp_value = [&](int from) {
    const glm::dvec4 a = clip[size_t(from)], b = clip[2];
    const double t = (a.z + a.w) / ((a.z + a.w) - (b.z + b.w));
    return values[size_t(from)] + t * (values[2] - values[size_t(from)]);
  };
  const std::array<double, 2> new_values{lerp_value(0), lerp_value(1)};
  int clipped = 0;
  for (const FragmentTrace& f : trace.fragments) {
    ASSERT_TRUE(f.clipped);
    ++clipped;
    EXPECT_EQ(f.convention, ProvokingVertex::First);
    EXPECT_EQ(f.provoking, 0u);
    for (int v = 0; v < 3; ++v) {
      const float smooth = f.vertex_varyings[size_t(v) * 3 + 0];
      if (f.setup_vertex[v] >= 0) {
        EXPECT_EQ(smooth, values[size_t(f.setup_vertex[v])]);
      } else {
        // A new vertex: one of the two lerped values (to float rounding, f0 + d).
        const double nearest = std::abs(smooth - new_values[0]) < std::abs(smooth - new_values[1])
                                   ? new_values[0]
                                   : new_values[1];
        EXPECT_NEAR(smooth, nearest, 2e-6 * nearest);
      }
      // Flat: a primitive's vertex shows its own value; a new vertex carries the
      // provoking vertex's, which is what every piece takes.
      EXPECT_EQ(f.vertex_varyings[size_t(v) * 3 + 2],
                f.setup_vertex[v] >= 0 ? values[size_t(f.setup_vertex[v])] : 2.0f);
    }
    // The flat value is taken at the provoking vertex (element 0) where the piece has it,
    // else at a new vertex; the exact reference takes it there too.
    const int taken = f.setup_vertex[size_t(provoking_setup_vertex(f))];
    EXPECT_TRUE(taken == 0 || taken < 0) << taken;
    EXPECT_EQ(exact_reference(f).varyings[2], 2.0);
    if (f.shaded) {
      EXPECT_EQ(f.varyings[2], 2.0f);
    }
  }
  EXPECT_GT(clipped, 100);
}

TEST(Trace, RecordsAreTheSameForEveryThreadCountAndTileSize) {
  const uint32_t width = 40, height = 30;
  std::vector<glm::vec4> clip;
  std::vector<float> values;
  for (int i = 0; i < 30; ++i) {
    const double x = 2 + (i * 7) % 33, y = 1 + (i * 5) % 26;
    for (const glm::dvec2 d : {glm::dvec2(0, 0), glm::dvec2(6.3, 1.1), glm::dvec2(2.2, 5.7)}) {
      clip.push_back(
          clip_from_window(x + d.x, y + d.y, 0.1 + 0.02 * i, 1.0 + 0.05 * i, width, height));
      values.push_back(float(i));
    }
  }
  const ScalarDraw draw(clip, values);
  // With the depth test on, the later (farther) triangles fail it where they overlap: early
  // rejects share batches with shaded quads on one tile size and not on another.
  PipelineState state;
  state.depth.test = true;
  std::vector<FragmentTrace> reference;
  size_t rejected = 0;
  for (const RendererOptions options :
       {RendererOptions{1, 8}, RendererOptions{2, 16}, RendererOptions{4, 128}}) {
    Renderer renderer(options);
    Framebuffer framebuffer(width, height);
    renderer.clear(framebuffer, {.depth = 1.0f});
    DrawTrace trace{{{5, 5, 30, 22}}, {}};
    renderer.draw<ThreeQualifierShader>(framebuffer, state, draw.input, {}, &trace);
    if (reference.empty()) {
      reference = trace.fragments;
      ASSERT_GT(reference.size(), 100u);
      for (const FragmentTrace& f : reference)
        rejected += f.depth_test == DepthTestResult::FailedEarly ? 1 : 0;
      continue;
    }
    ASSERT_EQ(trace.fragments.size(), reference.size());
    for (size_t i = 0; i < reference.size(); ++i) {
      const FragmentTrace &f = trace.fragments[i], &r = reference[i];
      EXPECT_EQ(f.primitive_id, r.primitive_id) << i;
      EXPECT_EQ(f.x, r.x) << i;
      EXPECT_EQ(f.y, r.y) << i;
      EXPECT_EQ(f.covered, r.covered) << i;
      EXPECT_EQ(f.shaded, r.shaded) << i;
      EXPECT_EQ(f.helper, r.helper) << i;
      EXPECT_EQ(f.edge, r.edge) << i;
      EXPECT_EQ(f.setup_vertex, r.setup_vertex) << i;
      EXPECT_EQ(f.screen_barycentric, r.screen_barycentric) << i;
      EXPECT_EQ(f.interpolated, r.interpolated) << i;
      EXPECT_EQ(f.perspective_barycentric, r.perspective_barycentric) << i;
      EXPECT_EQ(f.frag_w, r.frag_w) << i;
      EXPECT_EQ(f.vertex_varyings, r.vertex_varyings) << i;
      EXPECT_EQ(f.varyings, r.varyings) << i;
      EXPECT_EQ(f.depth, r.depth) << i;
      EXPECT_EQ(f.stored_depth, r.stored_depth) << i;
      EXPECT_EQ(f.depth_test, r.depth_test) << i;
      EXPECT_EQ(f.shader_color, r.shader_color) << i;
      EXPECT_EQ(f.written, r.written) << i;
      EXPECT_EQ(f.written_color, r.written_color) << i;
    }
  }
  EXPECT_GT(rejected, 10u);
}

TEST(Trace, UlpDistance) {
  EXPECT_EQ(ulp_distance(1.0f, 1.0f), 0);
  EXPECT_EQ(ulp_distance(1.0f, std::nextafter(1.0f, 2.0f)), 1);
  EXPECT_EQ(ulp_distance(0.0f, -0.0f), 0);
  EXPECT_EQ(ulp_distance(std::nextafter(0.0f, 1.0f), std::nextafter(0.0f, -1.0f)), 2);
  EXPECT_EQ(ulp_distance(2.0f, 1.0f), int64_t(1) << 23);
}

}  // namespace
}  // namespace shadelab
