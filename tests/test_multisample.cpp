// Multisample rasterization: sample positions, per-sample coverage against an independent
// per-sample integer evaluation (reference_raster.h) with the sample tables written out here,
// per-sample depth against double precision, one shader invocation per covered pixel, the
// resolve, determinism over threads and tiles, and the errors.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <map>

#include "reference_raster.h"
#include "shadelab/crosscheck/ray_cast.h"
#include "shadelab/crosscheck/scene_crosscheck.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/scene/shader_registry.h"
#include "test_support.h"
#include "triangle_generator.h"

namespace shadelab {
namespace {

using testing::FixedPoint;

constexpr int kSize = 64;  // a power of two, so on-grid vertices map to clip space exactly

// Vulkan's standard sample locations (the Vulkan specification's table, in sixteenths of
// a pixel), which llvmpipe's glGetMultisamplefv reports for 4 samples.
const std::map<uint32_t, std::vector<std::array<int, 2>>> kSixteenths = {
    {1, {{8, 8}}},
    {2, {{12, 12}, {4, 4}}},
    {4, {{6, 2}, {14, 6}, {2, 10}, {10, 14}}},
    {8, {{9, 5}, {7, 11}, {13, 9}, {5, 3}, {3, 13}, {1, 7}, {11, 15}, {15, 1}}}};

TEST(SamplePositions, AreTheStandardPatterns) {
  for (const auto& [samples, table] : kSixteenths) {
    const std::span<const SamplePosition> positions = sample_positions(samples);
    ASSERT_EQ(positions.size(), samples);
    for (uint32_t s = 0; s < samples; ++s) {
      EXPECT_EQ(positions[s].x, float(table[s][0]) / 16.0f) << samples << " samples, sample " << s;
      EXPECT_EQ(positions[s].y, float(table[s][1]) / 16.0f) << samples << " samples, sample " << s;
    }
  }
  EXPECT_TRUE(sample_positions(3).empty());
  EXPECT_TRUE(sample_positions(16).empty());
}

TEST(MultisampleFramebuffer, RefusesOtherSampleCounts) {
  for (uint32_t samples : {0u, 3u, 16u}) {
    const std::string message =
        testing::error_message([&] { Framebuffer(8, 8, {.samples = samples}); });
    EXPECT_NE(message.find(std::to_string(samples) + " samples per pixel"), std::string::npos)
        << message;
  }
}

// Each sample's count of the triangles covering it, from the framebuffer's red channel.
std::vector<int> sample_counts(const Framebuffer& framebuffer) {
  std::vector<int> counts;
  for (uint32_t y = 0; y < framebuffer.height(); ++y)
    for (uint32_t x = 0; x < framebuffer.width(); ++x)
      for (uint32_t s = 0; s < framebuffer.samples(); ++s)
        counts.push_back(int(framebuffer.sample_color(x, y, s).r));
  return counts;
}

std::vector<int> reference_sample_counts(const std::vector<FixedPoint>& vertices,
                                         uint32_t samples) {
  const auto& table = kSixteenths.at(samples);
  std::vector<int> counts;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      for (uint32_t s = 0; s < samples; ++s) {
        const FixedPoint p{int64_t(x) * 256 + table[s][0] * 16,
                           int64_t(y) * 256 + table[s][1] * 16};
        int count = 0;
        for (size_t t = 0; t + 2 < vertices.size(); t += 3)
          count +=
              testing::reference_covers_point(vertices[t], vertices[t + 1], vertices[t + 2], p);
        counts.push_back(count);
      }
  return counts;
}

// The fragments a draw of `vertices` generates: per triangle, the pixels where it covers a
// sample.
uint64_t reference_fragments(const std::vector<FixedPoint>& vertices, uint32_t samples) {
  const auto& table = kSixteenths.at(samples);
  uint64_t fragments = 0;
  for (size_t t = 0; t + 2 < vertices.size(); t += 3)
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bool any = false;
        for (const auto& [sx, sy] : table)
          any = any || testing::reference_covers_point(
                           vertices[t], vertices[t + 1], vertices[t + 2],
                           {int64_t(x) * 256 + sx * 16, int64_t(y) * 256 + sy * 16});
        fragments += any ? 1 : 0;
      }
  return fragments;
}

Framebuffer draw_counting_samples(const std::vector<FixedPoint>& vertices, uint32_t samples,
                                  RendererOptions options = {.threads = 1},
                                  DrawStatistics* stats = nullptr) {
  std::vector<glm::vec4> clip;
  for (const FixedPoint& v : vertices) clip.push_back(testing::clip_from_fixed(v, kSize));
  Renderer renderer(options);
  Framebuffer framebuffer(kSize, kSize, {.samples = samples, .primitive_id = true});
  const DrawStatistics drawn = testing::draw_counting(renderer, framebuffer, clip);
  if (stats) *stats = drawn;
  return framebuffer;
}

std::vector<FixedPoint> fixed_vertices(const std::vector<testing::WindowTriangle>& triangles) {
  std::vector<FixedPoint> out;
  for (const auto& t : triangles)
    for (const auto& v : t) out.push_back(testing::snap(v[0], v[1]));
  return out;
}

// Random, on-grid, small, axis-aligned and sliver triangles: samples on edges and vertices.
std::vector<FixedPoint> mixed_triangles(uint64_t seed) {
  testing::Rng rng(seed);
  const testing::WindowSquare square{0, kSize};
  std::vector<testing::WindowTriangle> all;
  for (int i = 0; i < 12; ++i) {
    all.push_back(testing::random_triangle(rng, testing::Quantize::Grid, square, 5.0));
    all.push_back(testing::random_triangle(rng, testing::Quantize::PixelCorner, square, 5.0));
    all.push_back(testing::small_triangle(rng, square));
    all.push_back(testing::axis_aligned_triangle(rng, square));
    all.push_back(testing::sliver_triangle(rng, square));
  }
  testing::shuffle_winding(rng, all);
  return fixed_vertices(all);
}

TEST(MultisampleCoverage, EverySampleMatchesTheReference) {
  for (uint32_t samples : {2u, 4u, 8u}) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const std::vector<FixedPoint> vertices = mixed_triangles(seed);
      const std::vector<int> actual = sample_counts(draw_counting_samples(vertices, samples));
      const std::vector<int> expected = reference_sample_counts(vertices, samples);
      ASSERT_EQ(actual.size(), expected.size());
      int mismatches = 0;
      for (size_t i = 0; i < actual.size(); ++i)
        if (actual[i] != expected[i] && ++mismatches <= 5)
          ADD_FAILURE() << samples << " samples, seed " << seed << ": pixel ("
                        << (i / samples) % kSize << ", " << i / samples / kSize << ") sample "
                        << i % samples << " covered " << actual[i] << " times, reference "
                        << expected[i];
      EXPECT_EQ(mismatches, 0);
    }
  }
}

// A rectangle from window x = 0 to 2.5 over the whole height, as two triangles.
std::vector<FixedPoint> left_rectangle() {
  const FixedPoint a{0, 0}, b{640, 0}, c{640, kSize * 256}, d{0, kSize * 256};
  return {a, b, c, a, c, d};
}

TEST(MultisampleCoverage, HalfCoveredPixelsByHand) {
  // Column 2's samples lie at x = 2 + sample x: with 4 samples, 0 (0.375) and 2 (0.125) are
  // left of 2.5, 1 (0.875) and 3 (0.625) right of it.
  DrawStatistics stats;
  const Framebuffer framebuffer =
      draw_counting_samples(left_rectangle(), 4, {.threads = 1}, &stats);
  for (uint32_t y = 0; y < uint32_t(kSize); ++y) {
    for (uint32_t s = 0; s < 4; ++s) {
      EXPECT_EQ(framebuffer.sample_color(0, y, s).r, 1.0f);
      EXPECT_EQ(framebuffer.sample_color(1, y, s).r, 1.0f);
      EXPECT_EQ(framebuffer.sample_color(2, y, s).r, s == 0 || s == 2 ? 1.0f : 0.0f) << s;
      EXPECT_EQ(framebuffer.sample_color(3, y, s).r, 0.0f);
    }
  }
  // One invocation per triangle and pixel it covers a sample of (the pixels on the shared
  // diagonal have one of each triangle); GL's samples-passed count counts samples.
  EXPECT_EQ(stats.fragment_shader_invocations, reference_fragments(left_rectangle(), 4));
  EXPECT_GT(stats.fragment_shader_invocations, 3u * kSize);
  EXPECT_EQ(stats.samples_passed, (4u + 4u + 2u) * kSize);
  const Framebuffer resolved = framebuffer.resolved();
  EXPECT_EQ(resolved.samples(), 1u);
  EXPECT_EQ(resolved.color(1, 7).r, 1.0f);
  EXPECT_EQ(resolved.color(2, 7).r, 0.5f);
  EXPECT_EQ(resolved.color(2, 7).a, 0.5f);  // the background's alpha is 0
  EXPECT_EQ(resolved.color(3, 7).r, 0.0f);
  EXPECT_EQ(resolved.primitive_id(2, 7), framebuffer.sample_primitive_id(2, 7, 0));
}

TEST(MultisampleCoverage, SameForEveryThreadCountAndTileSize) {
  const std::vector<FixedPoint> vertices = mixed_triangles(9);
  const std::vector<int> one = sample_counts(draw_counting_samples(vertices, 8));
  for (RendererOptions options : {RendererOptions{.threads = 2, .tile_size = 8},
                                  RendererOptions{.threads = 2, .tile_size = 16},
                                  RendererOptions{.threads = 2, .tile_size = 128}})
    EXPECT_EQ(sample_counts(draw_counting_samples(vertices, 8, options)), one) << options.tile_size;
}

// A triangle no pixel centre lies in that covers a sample: drawn at 4 samples, not at 1.
TEST(MultisampleCoverage, TriangleBetweenPixelCentres) {
  // In pixel (10, 10), legs of 154/256 along x and 102/256 along y from its lower-left
  // corner: inside where x / 154 + y / 102 <= 1 (in 1/256 pixel). 4x sample 0 at (96, 32):
  // 0.62 + 0.31 <= 1, covered; the centre (128, 128) and the other samples are not.
  const std::vector<FixedPoint> vertices{
      {10 * 256, 10 * 256}, {10 * 256 + 154, 10 * 256}, {10 * 256, 10 * 256 + 102}};
  DrawStatistics single, multi;
  draw_counting_samples(vertices, 1, {.threads = 1}, &single);
  const Framebuffer framebuffer = draw_counting_samples(vertices, 4, {.threads = 1}, &multi);
  EXPECT_EQ(single.fragment_shader_invocations, 0u);
  EXPECT_EQ(multi.fragment_shader_invocations, 1u);
  EXPECT_EQ(multi.samples_passed, 1u);
  EXPECT_EQ(framebuffer.sample_color(10, 10, 0).r, 1.0f);
  EXPECT_EQ(framebuffer.sample_primitive_id(10, 10, 0), 0u);
  EXPECT_EQ(framebuffer.sample_primitive_id(10, 10, 1), kNoPrimitive);
}

TEST(MultisampleDepth, PerSampleDepthAndTest) {
  // One triangle over the framebuffer with window depth z = x / 128, depth-tested against
  // a cleared 31.5 / 128: pixel 31's samples 0 and 2 (x = 31.375, 31.125) pass and 1 and 3
  // (31.875, 31.625) fail; every sample left of it passes, none right of it.
  std::vector<glm::vec4> clip;
  for (auto [x, y] : {std::pair{0.0, 0.0}, {128.0, 0.0}, {0.0, 128.0}})
    clip.push_back(testing::clip_from_window(x, y, x / 128.0, 1.0, kSize, kSize));
  testing::ScalarDraw draw(clip);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  const float cleared = 31.5f / 128.0f;
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = cleared});
  PipelineState state;
  state.depth.test = true;
  const DrawStatistics stats =
      renderer.draw<testing::FragCoordShader>(framebuffer, state, draw.input, {});
  const auto positions = sample_positions(4);
  uint64_t passed = 0;
  for (uint32_t x = 0; x < uint32_t(kSize); ++x) {
    for (uint32_t s = 0; s < 4; ++s) {
      const double depth = (x + double(positions[s].x)) / 128.0;
      const bool passes = depth < cleared;
      passed += passes ? kSize : 0;
      EXPECT_NEAR(framebuffer.sample_depth(x, 5, s), passes ? depth : cleared, 1e-6)
          << "pixel " << x << " sample " << s;
      const glm::vec4 color = framebuffer.sample_color(x, 5, s);
      EXPECT_EQ(color.x, passes ? float(x) + 0.5f : 0.0f);
      EXPECT_EQ(color.y, passes ? 5.5f : 0.0f);
    }
  }
  EXPECT_EQ(stats.samples_passed, passed);
  EXPECT_EQ(stats.fragment_shader_invocations, 32u * kSize);  // pixels 0 to 31 have a pass
  EXPECT_EQ(framebuffer.sample_depth(31, 5, 0) < cleared, true);
  EXPECT_EQ(framebuffer.sample_depth(31, 5, 1), cleared);
}

// Colour = (x, y) of a noperspective centroid window position, then (x, y) at the centre;
// attribute 1 holds each vertex's window position.
struct CentroidShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"at_centroid", 2, Qualifier::NoPerspectiveCentroid},
                                       Varying{"at_centre", 2, Qualifier::NoPerspective}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<4>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].y, in[1].x, in[1].y};
  }
  static void fragment(const Fragment<4>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), in.varying(1), in.varying(2), in.varying(3));
  }
};

using testing::WindowDraw;

// The right edge at x = 2.5 crosses rows 0 to 63; the others lie far to the left.
const std::vector<std::array<double, 3>> kRightEdgeAt2_5{
    {2.5, -100.0, 1.0}, {2.5, 100.0, 1.0}, {-200.0, 0.0, 1.0}};

TEST(MultisampleCentroid, PartlyCoveredPixelsInterpolateAtTheFirstCoveredSample) {
  WindowDraw draw(kRightEdgeAt2_5, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  renderer.draw<CentroidShader>(framebuffer, PipelineState{}, draw.input, {});
  for (uint32_t y = 0; y < uint32_t(kSize); ++y) {
    for (uint32_t x = 0; x < 3; ++x) {
      // Column 2 covers samples 0 (0.375, 0.125) and 2: its centroid is sample 0.
      const glm::vec4 c = framebuffer.sample_color(x, y, 0);
      const double centroid_x = x + (x == 2 ? 0.375 : 0.5);
      const double centroid_y = y + (x == 2 ? 0.125 : 0.5);
      EXPECT_NEAR(c.x, centroid_x, 1e-4) << x << ", " << y;
      EXPECT_NEAR(c.y, centroid_y, 1e-4) << x << ", " << y;
      EXPECT_NEAR(c.z, x + 0.5, 1e-4) << x << ", " << y;  // the centre, outside at x = 2
      EXPECT_NEAR(c.w, y + 0.5, 1e-4) << x << ", " << y;
    }
  }
}

// Colour.r = a smooth centroid scalar, .g the same scalar smooth at the centre.
struct SmoothCentroidShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"at_centroid", 1, Qualifier::Centroid},
                                       Varying{"at_centre", 1, Qualifier::Smooth}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<2>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].x};
  }
  static void fragment(const Fragment<2>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), in.varying(1), 0.0f, 1.0f);
  }
};

TEST(MultisampleCentroid, SmoothCentroidIsPerspectiveCorrectAtTheSample) {
  const std::vector<std::array<double, 3>> vertices{
      {2.5, -100.0, 1.0}, {2.5, 100.0, 4.0}, {-200.0, 0.0, 2.0}};
  WindowDraw draw(vertices, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  renderer.draw<SmoothCentroidShader>(framebuffer, PipelineState{}, draw.input, {});
  for (uint32_t y = 0; y < uint32_t(kSize); y += 7) {
    const glm::vec4 partial = framebuffer.sample_color(2, y, 0);
    const double expected = testing::perspective_window_x(vertices, 2.375, y + 0.125);
    EXPECT_NEAR(partial.r, expected, 1e-4 * std::abs(expected) + 1e-5) << y;
    EXPECT_NEAR(partial.g, testing::perspective_window_x(vertices, 2.5, y + 0.5), 1e-4) << y;
    const glm::vec4 whole = framebuffer.sample_color(1, y, 0);
    EXPECT_EQ(whole.r, whole.g) << y;  // every sample covered: the centre, bit for bit
  }
}

TEST(MultisampleCentroid, IsTheCentreInASingleSampleFramebuffer) {
  WindowDraw draw(kRightEdgeAt2_5, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  renderer.draw<CentroidShader>(framebuffer, PipelineState{}, draw.input, {});
  for (uint32_t y = 0; y < uint32_t(kSize); ++y)
    for (uint32_t x = 0; x < 2; ++x) {
      const glm::vec4 c = framebuffer.color(x, y);
      EXPECT_EQ(c.x, c.z);
      EXPECT_EQ(c.y, c.w);
    }
}

// Pixel (2, 10) of the right edge at x = 2.5: samples 0 and 2 covered, 1 and 3 not; the
// centroid is sample 0; the traced values match the framebuffer and the exact reference.
TEST(MultisampleTrace, RecordsEverySample) {
  WindowDraw draw(kRightEdgeAt2_5, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
  PipelineState state;
  state.depth.test = true;
  DrawTrace trace{TraceRequest{{2, 10, 2, 10}}, {}};
  renderer.draw<CentroidShader>(framebuffer, state, draw.input, {}, &trace);
  ASSERT_EQ(trace.fragments.size(), 1u);
  const FragmentTrace& f = trace.fragments[0];
  ASSERT_EQ(f.samples.size(), 4u);
  EXPECT_EQ(f.centroid_sample, 0);
  const auto positions = sample_positions(4);
  for (uint32_t s = 0; s < 4; ++s) {
    const SampleTrace& sample = f.samples[s];
    const bool covered = s == 0 || s == 2;
    EXPECT_EQ(sample.x, 2.0f + positions[s].x);
    EXPECT_EQ(sample.y, 10.0f + positions[s].y);
    EXPECT_EQ(sample.covered, covered) << s;
    // Every edge value at a covered sample passes the tie rule; an uncovered one fails one.
    bool inside = true;
    for (int e = 0; e < 3; ++e)
      inside = inside && (sample.edge[e] > 0 || (sample.edge[e] == 0 && f.edge_inclusive[e]));
    EXPECT_EQ(inside, covered) << s;
    EXPECT_EQ(sample.depth_test, covered ? DepthTestResult::Passed : DepthTestResult::NotTested);
    EXPECT_EQ(sample.stored_depth, covered ? 1.0f : 0.0f);
    EXPECT_EQ(sample.written, covered) << s;
    EXPECT_EQ(sample.written_color, framebuffer.sample_color(2, 10, s)) << s;
    // The triangle lies at depth 1/2: every sample interpolates exactly that.
    EXPECT_EQ(sample.depth, 0.5f) << s;
    if (covered) {
      EXPECT_EQ(framebuffer.sample_depth(2, 10, s), 0.5f) << s;
    }
  }
  // The centroid varyings against the exact reference at sample 0, the others at the centre.
  const ExactReference exact = exact_reference(f);
  ASSERT_EQ(exact.varyings.size(), 4u);
  EXPECT_NEAR(exact.varyings[0], 2.375, 1e-9);
  EXPECT_NEAR(exact.varyings[1], 10.125, 1e-9);
  EXPECT_NEAR(exact.varyings[2], 2.5, 1e-9);
  EXPECT_NEAR(exact.varyings[3], 10.5, 1e-9);
  for (int64_t ulps : exact.error_ulps) EXPECT_LE(ulps, 64);
}

// Shaded per pixel, each sample's plane holds the fragment of the primitive its ray finds,
// shaded at the centre or the centroid: the cast agrees for every qualifier, and on the
// centroid artefact's magenta (a centre outside its triangle).
TEST(MultisampleScene, TheCrosscheckCastsScenesShadedPerPixel) {
  struct Case {
    const char* shader;
    const char* qualifier;
  };
  for (const Case& c :
       {Case{"phong", "smooth"}, Case{"phong", "centroid"}, Case{"phong", "noperspective centroid"},
        Case{"phong", "sample"}, Case{"phong", "flat"}, Case{"barycentric-sqrt", "smooth"},
        Case{"barycentric-sqrt", "centroid"}}) {
    const std::string varying = std::string(c.shader) == "phong" ? "eye_normal" : "barycentric";
    scene::Scene scene = scene::parse_scene(std::string(R"({"resolution": [48, 40], "samples": 4,
            "camera": {"eye": [0.4, 0.6, 3.2], "target": [0, 0, 0], "fovy": 40},
            "pipeline": {"qualifiers": {")") + varying +
                                                R"(": ")" + c.qualifier + R"("}},
            "objects": [{"mesh": {"procedural": "sphere", "stacks": 8, "slices": 12},
                         "shader": {"name": ")" +
                                                c.shader + R"("}}]})",
                                            "sphere.json", ".");
    Renderer renderer({.threads = 2});
    scene::SceneMeshes meshes = scene::build_meshes(scene);
    const crosscheck::SceneCrosscheck result =
        crosscheck::crosscheck_scene(scene, renderer, meshes, crosscheck::Tolerance{});
    ASSERT_EQ(result.per_sample.size(), 4u);
    for (uint32_t s = 0; s < 4; ++s)
      EXPECT_TRUE(result.per_sample[s].passed())
          << c.shader << ", " << c.qualifier << ", sample " << s;
    EXPECT_GT(result.comparison.report.compared_pixels, 4 * 600u);
  }
}

// Shaded at every sample, a multisample scene is cast through each sample and each
// sample's plane agrees with the rays through it: every shader of a lit scene, 4 and 8
// samples. Cast through the neighbouring sample instead, the planes disagree.
TEST(MultisampleScene, TheCrosscheckCastsThroughEverySample) {
  for (const uint32_t samples : {4u, 8u}) {
    scene::Scene scene = scene::parse_scene(
        R"({"resolution": [48, 40], "pipeline": {"min_sample_shading": 1},
            "camera": {"eye": [0.4, 0.6, 3.2], "target": [0, 0, 0], "fovy": 40},
            "objects": [{"mesh": {"procedural": "torus"},
                         "transform": {"rotate": {"angle": 35, "axis": [1, 0.3, 0]}},
                         "shader": {"name": "phong"}}]})",
        "torus.json", ".");
    scene.samples = samples;
    Renderer renderer({.threads = 2});
    scene::SceneMeshes meshes = scene::build_meshes(scene);
    const crosscheck::SceneCrosscheck result =
        crosscheck::crosscheck_scene(scene, renderer, meshes, crosscheck::Tolerance{});
    ASSERT_EQ(result.per_sample.size(), samples);
    for (uint32_t s = 0; s < samples; ++s) {
      EXPECT_TRUE(result.per_sample[s].passed()) << samples << " samples, sample " << s;
      EXPECT_GT(result.per_sample[s].compared_pixels, 400u);
    }
    EXPECT_TRUE(result.comparison.report.passed());
    EXPECT_EQ(result.ray_statistics.rays, uint64_t(samples) * 48 * 40);
    EXPECT_EQ(result.raster.framebuffer.samples(), 1u);  // resolved, as a render's
  }
}

// Whether sample `plane` of `raster`'s frame passes the comparison with `ray`'s objects cast
// through sample `cast` (the two scenes draw the same mesh, their states may differ).
bool plane_passes(const scene::Scene& raster, const scene::Scene& ray, uint32_t plane,
                  int32_t cast) {
  Renderer renderer({.threads = 2});
  scene::SceneMeshes meshes = scene::build_meshes(raster);
  const scene::RenderResult frame = scene::render_scene(
      raster, renderer, meshes, scene::ShaderRegistry::built_in(), {}, {}, nullptr, false);
  const scene::ShaderProgram& program =
      scene::ShaderRegistry::built_in().get(scene::registry_name(ray.objects[0].shader));
  const Mesh& mesh = scene::object_mesh(meshes, 0, program);
  const std::vector<VertexAttribute> attributes = mesh.attributes();
  crosscheck::RayCaster caster(renderer);
  crosscheck::RayCastTarget target(raster.width, raster.height);
  target.framebuffer.clear_color(ray.background);
  target.framebuffer.clear_depth(1.0f);
  target.framebuffer.clear_primitive_id(kNoPrimitive);
  target.framebuffer.clear_draw_id(kNoDraw);
  std::vector<crosscheck::DrawGeometry> geometry(1);
  crosscheck::RayCastDrawSettings settings{glm::inverse(glm::dmat4(ray.camera.projection)),
                                           uint32_t(frame.per_object[0].draw_id)};
  settings.sample = cast;
  settings.samples = raster.samples;
  const shaders::ShadingUniforms uniforms = scene::object_uniforms(ray, ray.objects[0]);
  caster.draw(target, scene::object_state(ray, ray.objects[0], program),
              indexed_draw(attributes, mesh.indices), program.kernel(), UniformBlock::of(uniforms),
              settings, &geometry[0]);
  Framebuffer sample(raster.width, raster.height, {.primitive_id = true, .draw_id = true});
  for (uint32_t y = 0; y < raster.height; ++y)
    for (uint32_t x = 0; x < raster.width; ++x) {
      const size_t i = sample.index(x, y), from = frame.framebuffer.sample_index(x, y, plane);
      sample.color_data()[i] = frame.framebuffer.color_data()[from];
      sample.depth_data()[i] = frame.framebuffer.depth_data()[from];
      sample.primitive_id_data()[i] = frame.framebuffer.primitive_id_data()[from];
      sample.draw_id_data()[i] = frame.framebuffer.draw_id_data()[from];
    }
  return crosscheck::compare_frames(sample, target, geometry, crosscheck::Tolerance{})
      .report.passed();
}

// The cast can fail: rays through another sample than the plane's, and centroid varyings
// cast where the rasterizer interpolated them at the centre.
TEST(MultisampleScene, TheCrosscheckFailsWhatDiffers) {
  const auto parse = [](const char* pipeline, const char* shader) {
    return scene::parse_scene(std::string(R"({"resolution": [48, 40], "samples": 4,
        "camera": {"eye": [0.4, 0.6, 3.2], "target": [0, 0, 0], "fovy": 40},
        "pipeline": )") + pipeline +
                                  R"(, "objects": [{"mesh": {"procedural": "sphere",
        "stacks": 8, "slices": 12}, "shader": {"name": ")" +
                                  shader + R"("}}]})",
                              "sphere.json", ".");
  };
  const scene::Scene per_sample = parse(R"({"min_sample_shading": 1})", "phong");
  EXPECT_TRUE(plane_passes(per_sample, per_sample, 0, 0));
  EXPECT_FALSE(plane_passes(per_sample, per_sample, 0, 1));
  const scene::Scene centre =
      parse(R"({"qualifiers": {"barycentric": "smooth"}})", "barycentric-sqrt");
  const scene::Scene centroid =
      parse(R"({"qualifiers": {"barycentric": "centroid"}})", "barycentric-sqrt");
  EXPECT_TRUE(plane_passes(centre, centre, 2, 2));
  EXPECT_TRUE(plane_passes(centroid, centroid, 2, 2));
  EXPECT_FALSE(plane_passes(centre, centroid, 2, 2));
}

// A triangle over the whole framebuffer: every sample covered.
const std::vector<FixedPoint> kWholeFramebuffer{{0, 0}, {2 * kSize * 256, 0}, {0, 2 * kSize * 256}};

TEST(MultisampleSampleMask, RemovesSamplesFromEveryFragment) {
  for (const uint32_t mask : {0b0101u, 0b1000u, 0u}) {
    std::vector<glm::vec4> clip;
    for (const FixedPoint& v : kWholeFramebuffer)
      clip.push_back(testing::clip_from_fixed(v, kSize));
    Renderer renderer({.threads = 2});
    Framebuffer framebuffer(kSize, kSize, {.samples = 4});
    PipelineState state;
    state.multisample.sample_mask = mask;
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, clip, state);
    for (uint32_t s = 0; s < 4; ++s)
      EXPECT_EQ(framebuffer.sample_color(9, 13, s).r, (mask >> s) & 1u ? 1.0f : 0.0f) << mask;
    const uint64_t pixels = uint64_t(kSize) * kSize;
    EXPECT_EQ(stats.samples_passed, pixels * uint64_t(std::popcount(mask)));
    EXPECT_EQ(stats.fragment_shader_invocations, mask ? pixels : 0u);
  }
}

TEST(MultisampleSampleMask, ASingleSampleFramebufferIgnoresIt) {
  std::vector<glm::vec4> clip;
  for (const FixedPoint& v : kWholeFramebuffer) clip.push_back(testing::clip_from_fixed(v, kSize));
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  PipelineState state;
  state.multisample.sample_mask = 0u;
  testing::draw_counting(renderer, framebuffer, clip, state);
  EXPECT_EQ(framebuffer.color(9, 13).r, 1.0f);
}

TEST(MultisampleScene, SamplesAreReadAndChecked) {
  const auto parse = [](const std::string& text) {
    return scene::parse_scene(text, "inline.json", ".");
  };
  EXPECT_EQ(parse(R"({"samples": 4, "objects": [{"mesh": {"procedural": "cube"}}]})").samples, 4u);
  EXPECT_EQ(parse(R"({"objects": [{"mesh": {"procedural": "cube"}}]})").samples, 1u);
  for (const char* bad : {R"({"samples": 3})", R"({"samples": 16})", R"({"samples": 0})"}) {
    const std::string message = testing::error_message([&] { parse(bad); });
    EXPECT_NE(message.find("inline.json: samples: expected"), std::string::npos) << message;
  }
  EXPECT_EQ(
      parse(R"({"pipeline": {"sample_mask": 5}, "objects": [{"mesh": {"procedural": "cube"}}]})")
          .pipeline.multisample.sample_mask,
      5u);
  const std::string message =
      testing::error_message([&] { parse(R"({"pipeline": {"sample_mask": 256}})"); });
  EXPECT_NE(message.find("pipeline.sample_mask: expected an integer from 0 to 255"),
            std::string::npos)
      << message;
}

TEST(MultisampleScene, CentroidQualifiersInGlslsWords) {
  const auto qualifier = [](const char* word) {
    const std::string text = std::string(R"({"pipeline": {"qualifiers": {"v": ")") + word +
                             R"("}}, "objects": [{"mesh": {"procedural": "cube"}}]})";
    return scene::parse_scene(text, "inline.json", ".").qualifiers.at(0).second;
  };
  EXPECT_EQ(qualifier("centroid"), Qualifier::Centroid);
  EXPECT_EQ(qualifier("smooth centroid"), Qualifier::Centroid);
  EXPECT_EQ(qualifier("noperspective centroid"), Qualifier::NoPerspectiveCentroid);
  const std::string message = testing::error_message([&] { qualifier("flat centroid"); });
  EXPECT_NE(message.find("pipeline.qualifiers.v: centroid together with flat"), std::string::npos)
      << message;
}

TEST(MultisampleScene, RendersTheResolvedImage) {
  scene::Scene four = scene::parse_scene(
      R"({"resolution": [32, 32], "samples": 4,
          "objects": [{"mesh": {"procedural": "sphere"}}]})",
      "four.json", ".");
  scene::Scene one = four;
  one.samples = 1;
  const scene::ShaderRegistry& registry = scene::ShaderRegistry::built_in();
  Renderer renderer({.threads = 2});
  scene::SceneMeshes meshes = scene::build_meshes(four);
  const scene::RenderResult multi = scene::render_scene(four, renderer, meshes, registry);
  const scene::RenderResult single = scene::render_scene(one, renderer, meshes, registry);
  ASSERT_EQ(multi.framebuffer.samples(), 1u);
  // The sphere's silhouette has pixels between the background and the single-sample colour;
  // inside it every sample is covered (the same colour, shaded at the same centre).
  int partial = 0, interior = 0;
  for (uint32_t y = 0; y < 32; ++y)
    for (uint32_t x = 0; x < 32; ++x) {
      const glm::vec4 a = multi.framebuffer.color(x, y), b = single.framebuffer.color(x, y);
      if (a == b)
        ++interior;
      else
        ++partial;
    }
  EXPECT_GT(partial, 10);
  EXPECT_GT(interior, 500);
  EXPECT_GT(multi.statistics.samples_passed, 3 * single.statistics.samples_passed);
}

}  // namespace
}  // namespace shadelab
