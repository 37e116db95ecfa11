// The ray-cast mode and the comparison, checked against values computed here: the ray cast's
// coverage, barycentrics and depth against a double-precision evaluation on the 2D
// projected triangle (a different derivation from the library's homogeneous one), culling
// and facing against hand counts, the every-hit mode's blending and depth functions
// against GL's formulas, the comparison's classes, distances and error figures on
// hand-made frames, and the heat map's colours and legend on a hand-made comparison.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/crosscheck/compare.h"
#include "shadelab/crosscheck/heat_map.h"
#include "shadelab/crosscheck/ray_cast.h"
#include "shadelab/shadelab.h"
#include "test_support.h"

namespace shadelab::crosscheck {
namespace {

using testing::clip_from_window;
using testing::error_message;
using testing::FacingShader;
using testing::flatten;
using testing::ScalarDraw;
using testing::ThreeQualifierShader;

// 2D screen-space barycentrics of window point p in the projected triangle, from signed
// areas in double.
std::array<double, 3> screen_barycentrics(const std::array<glm::dvec2, 3>& v, glm::dvec2 p) {
  auto area = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
    return (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
  };
  const double total = area(v[0], v[1], v[2]);
  return {area(p, v[1], v[2]) / total, area(v[0], p, v[2]) / total, area(v[0], v[1], p) / total};
}

TEST(RayCast, BarycentricsAndDepthMatchTheProjectedTriangleInDouble) {
  // One triangle with w from 0.5 to 3, cast twice: through the identity (ray space = NDC,
  // where Embree's barycentrics are screen-space and the w correction makes them
  // perspective-correct) and through the inverse of a real projection (eye space).
  const uint32_t width = 96, height = 80;
  const std::array<glm::dvec2, 3> window{{{6.3, 4.7}, {90.2, 20.1}, {30.6, 75.4}}};
  const std::array<double, 3> w{0.5, 3.0, 1.25}, z{0.2, 0.9, 0.55};
  const std::vector<float> values{1.0f, 5.0f, -2.0f};
  std::vector<glm::vec4> clip;
  for (int i = 0; i < 3; ++i)
    clip.push_back(clip_from_window(window[i].x, window[i].y, z[i], w[i], width, height));
  const ScalarDraw draw(clip, values);

  for (const bool through_projection : {false, true}) {
    SCOPED_TRACE(through_projection ? "through a projection" : "through the identity");
    // With a projection P the vertex shader's clip positions are P e for eye points e; the
    // test keeps the same clip positions and hands the ray cast P's inverse.
    const glm::dmat4 projection =
        through_projection ? glm::dmat4(glm::perspective(glm::radians(50.0), 1.2, 0.5, 20.0))
                           : glm::dmat4(1.0);
    Renderer renderer({.threads = 2});
    RayCaster caster(renderer);
    RayCastTarget target(width, height);
    PipelineState state;
    state.depth.test = true;  // GL writes depth only with the test on
    const RayCastStatistics stats = caster.draw<ThreeQualifierShader>(
        target, state, draw.input, {}, {glm::inverse(projection), 0});
    EXPECT_EQ(stats.primitives, 1u);
    EXPECT_EQ(stats.rays, uint64_t(width) * height);
    uint64_t covered = 0, hits = 0;
    for (uint32_t y = 0; y < height; ++y) {
      for (uint32_t x = 0; x < width; ++x) {
        const glm::dvec2 p(x + 0.5, y + 0.5);
        const std::array<double, 3> b = screen_barycentrics(window, p);
        const double inside = std::min({b[0], b[1], b[2]});
        const bool hit = target.framebuffer.primitive_id(x, y) == 0;
        hits += hit ? 1 : 0;
        // Pixels within 1e-6 of an edge may go either way; no such pixel here decides.
        if (std::abs(inside) < 1e-6) continue;
        ASSERT_EQ(hit, inside > 0) << x << "," << y;
        if (!hit) continue;
        ++covered;
        double sum = 0;
        for (int i = 0; i < 3; ++i) sum += b[i] / w[i];
        double smooth = 0, linear = 0, depth_ndc_times_w = 0, one_over_w = 0;
        for (int i = 0; i < 3; ++i) {
          const double perspective = b[i] / w[i] / sum;
          smooth += perspective * values[i];
          linear += b[i] * values[i];
          one_over_w += b[i] / w[i];
          depth_ndc_times_w += perspective * (2 * z[i] - 1) * w[i];
        }
        const double depth = 0.5 * depth_ndc_times_w * one_over_w + 0.5;
        const glm::vec4 color = target.framebuffer.color(x, y);
        EXPECT_NEAR(color.r, smooth, 2e-6 * std::max(1.0, std::abs(smooth))) << x << "," << y;
        EXPECT_NEAR(color.g, linear, 2e-6 * std::max(1.0, std::abs(linear))) << x << "," << y;
        EXPECT_EQ(color.b, values[2]) << "flat: the last vertex, bit for bit";
        EXPECT_NEAR(target.framebuffer.depth(x, y), depth, 1e-6) << x << "," << y;
      }
    }
    EXPECT_GT(covered, 2000u);
    EXPECT_EQ(stats.fragment_shader_invocations, hits);
  }
}

TEST(RayCast, CullingAndFacingFollowTheWindingOnScreen) {
  // Left half: a counter-clockwise rectangle; right half: a clockwise one. Their edges lie
  // on pixel boundaries, so every pixel centre is decided and the counts are exact.
  const uint32_t width = 64, height = 32;
  auto rect = [&](double x0, double x1, bool clockwise) {
    const glm::vec4 a = clip_from_window(x0, 0, 0.5, 1, width, height),
                    b = clip_from_window(x1, 0, 0.5, 1, width, height),
                    c = clip_from_window(x1, height, 0.5, 1, width, height),
                    d = clip_from_window(x0, height, 0.5, 1, width, height);
    return clockwise ? std::vector<glm::vec4>{a, c, b, a, d, c}
                     : std::vector<glm::vec4>{a, b, c, a, c, d};
  };
  std::vector<glm::vec4> clip = rect(0, 32, false);
  const std::vector<glm::vec4> right = rect(32, 64, true);
  clip.insert(clip.end(), right.begin(), right.end());
  const ScalarDraw draw(clip);
  Renderer renderer({.threads = 1});
  RayCaster caster(renderer);
  struct Case {
    CullMode cull;
    FrontFace front;
    uint64_t left_front, left_back, right_front, right_back;
  };
  const uint64_t half = 32 * 32;
  for (const Case c : {Case{CullMode::None, FrontFace::CounterClockwise, half, 0, 0, half},
                       Case{CullMode::Back, FrontFace::CounterClockwise, half, 0, 0, 0},
                       Case{CullMode::Front, FrontFace::CounterClockwise, 0, 0, 0, half},
                       Case{CullMode::Back, FrontFace::Clockwise, 0, 0, half, 0},
                       Case{CullMode::FrontAndBack, FrontFace::CounterClockwise, 0, 0, 0, 0}}) {
    PipelineState state;
    state.rasterizer.cull = c.cull;
    state.rasterizer.front_face = c.front;
    RayCastTarget target(width, height);
    caster.draw<FacingShader>(target, state, draw.input, {}, {});
    uint64_t counts[2][2] = {};  // [right half][front facing]
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x) {
        if (target.framebuffer.primitive_id(x, y) != kNoPrimitive)
          ++counts[x >= 32][target.framebuffer.color(x, y).r == 1.0f];
      }
    EXPECT_EQ(counts[0][1], c.left_front) << int(c.cull) << " " << int(c.front);
    EXPECT_EQ(counts[0][0], c.left_back) << int(c.cull) << " " << int(c.front);
    EXPECT_EQ(counts[1][1], c.right_front) << int(c.cull) << " " << int(c.front);
    EXPECT_EQ(counts[1][0], c.right_back) << int(c.cull) << " " << int(c.front);
  }
}

TEST(RayCast, EveryHitModeAppliesDepthFunctionsAndBlendingInPrimitiveOrder) {
  // Three screen-filling triangles with red values 1, 2, 4 at window depths 0.5, 0.25,
  // 0.75, drawn in that order over a buffer cleared to depth 0.6 and colour 0. (One triangle
  // per layer: a quad's diagonal through pixel centres would be hit by both of its
  // triangles, the tie GL's rule decides and Embree's watertight test does not.)
  const uint32_t width = 16, height = 16;
  const std::array<float, 3> red{1.0f, 2.0f, 4.0f}, depth{0.5f, 0.25f, 0.75f};
  std::vector<glm::vec4> clip;
  std::vector<float> values;
  for (int layer = 0; layer < 3; ++layer) {
    for (const glm::dvec2 corner :
         {glm::dvec2(0, 0), glm::dvec2(2 * width, 0), glm::dvec2(0, 2 * height)}) {
      clip.push_back(clip_from_window(corner.x, corner.y, depth[layer], 1, width, height));
      values.push_back(red[layer]);
    }
  }
  const ScalarDraw draw(clip, values);
  struct Case {
    const char* what;
    bool test, blend;
    CompareFunc func;
    float expected_red, expected_depth;
  };
  for (const Case c : {
           // Without the depth test the last quad wins and depth is not written.
           Case{"no test", false, false, CompareFunc::Less, 4.0f, 0.6f},
           // Additive blending, no test: every layer adds.
           Case{"additive", false, true, CompareFunc::Less, 7.0f, 0.6f},
           // GREATER against 0.6: only the 0.75 quad passes.
           Case{"greater", true, false, CompareFunc::Greater, 4.0f, 0.75f},
           // LESS with blending: 0.5 passes (writes 0.5), then 0.25 passes and adds; 0.75
           // fails against 0.25.
           Case{"less, blending", true, true, CompareFunc::Less, 3.0f, 0.25f},
           // ALWAYS, no blending: the last one, and its depth.
           Case{"always", true, false, CompareFunc::Always, 4.0f, 0.75f},
       }) {
    SCOPED_TRACE(c.what);
    PipelineState state;
    state.depth.test = c.test;
    state.depth.func = c.func;
    state.blend.enabled = c.blend;
    state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
    Renderer renderer({.threads = 2});
    RayCaster caster(renderer);
    RayCastTarget target(width, height);
    target.framebuffer.clear_color(glm::vec4(0.0f));
    target.framebuffer.clear_depth(0.6f);
    const RayCastStatistics stats =
        caster.draw<ThreeQualifierShader>(target, state, draw.input, {}, {});
    EXPECT_TRUE(stats.every_hit);
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x) {
        ASSERT_EQ(target.framebuffer.color(x, y).r, c.expected_red) << x << "," << y;
        ASSERT_EQ(target.framebuffer.depth(x, y), c.expected_depth) << x << "," << y;
      }
  }
}

TEST(RayCast, NearestHitModeIsChosenOnlyWhenOnlyTheNearestCanShow) {
  const ScalarDraw draw({clip_from_window(0, 0, 0.5, 1, 8, 8), clip_from_window(8, 0, 0.5, 1, 8, 8),
                         clip_from_window(0, 8, 0.5, 1, 8, 8)});
  Renderer renderer({.threads = 1});
  RayCaster caster(renderer);
  auto every_hit = [&](PipelineState state) {
    RayCastTarget target(8, 8);
    return caster.draw<FacingShader>(target, state, draw.input, {}, {}).every_hit;
  };
  PipelineState state;
  state.depth.test = true;
  EXPECT_FALSE(every_hit(state));
  state.depth.func = CompareFunc::LessEqual;
  EXPECT_FALSE(every_hit(state));
  state.depth.func = CompareFunc::GreaterEqual;
  EXPECT_TRUE(every_hit(state));
  state.depth.func = CompareFunc::Less;
  state.depth.write = false;
  EXPECT_TRUE(every_hit(state));
  state.depth.write = true;
  state.blend.enabled = true;
  EXPECT_TRUE(every_hit(state));
}

TEST(RayCast, ImagesAreBitIdenticalForEveryThreadCount) {
  // A fan of 40 thin triangles around a centre, with perspective.
  const uint32_t width = 123, height = 77;
  std::vector<glm::vec4> clip;
  std::vector<float> values;
  for (int i = 0; i < 40; ++i) {
    const double a0 = i * 2 * std::numbers::pi / 40, a1 = (i + 1) * 2 * std::numbers::pi / 40;
    clip.push_back(clip_from_window(61.3, 38.2, 0.3, 1.0, width, height));
    clip.push_back(clip_from_window(61.3 + 70 * std::cos(a0), 38.2 + 50 * std::sin(a0), 0.6,
                                    0.5 + i * 0.05, width, height));
    clip.push_back(clip_from_window(61.3 + 70 * std::cos(a1), 38.2 + 50 * std::sin(a1), 0.6,
                                    0.5 + (i + 1) * 0.05, width, height));
    values.insert(values.end(), {0.0f, float(i), float(i + 1)});
  }
  const ScalarDraw draw(clip, values);
  std::vector<glm::vec4> reference;
  for (const uint32_t threads : {1u, 2u, 4u}) {
    Renderer renderer({.threads = threads});
    RayCaster caster(renderer);
    RayCastTarget target(width, height);
    caster.draw<ThreeQualifierShader>(target, PipelineState{}, draw.input, {}, {});
    const std::vector<glm::vec4> pixels(target.framebuffer.color_data(),
                                        target.framebuffer.color_data() + width * height);
    if (reference.empty())
      reference = pixels;
    else
      EXPECT_TRUE(pixels == reference) << threads << " threads";
  }
}

TEST(RayCast, BadInputIsAClearError) {
  Renderer renderer({.threads = 1});
  // A device Embree refuses.
  EXPECT_NE(error_message([&] {
              RayCaster caster(renderer, {.embree_config = "threads=abc"});
            }).find("Embree: cannot create a device"),
            std::string::npos);

  RayCaster caster(renderer);
  RayCastTarget target(8, 8);
  // An index past the vertices.
  {
    const ScalarDraw draw({glm::vec4(0, 0, 0, 1), glm::vec4(1, 0, 0, 1), glm::vec4(0, 1, 0, 1)});
    const std::vector<uint32_t> indices{0, 1, 7};
    const DrawInput input = indexed_draw(draw.attributes, indices);
    const std::string message = error_message(
        [&] { caster.draw<ThreeQualifierShader>(target, PipelineState{}, input, {}, {}); });
    EXPECT_NE(message.find("element 2 names vertex 7"), std::string::npos) << message;
  }
  // A NaN vertex drops its triangle, counted, and the other triangle is still cast.
  {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const ScalarDraw draw({glm::vec4(-1, -1, 0, 1), glm::vec4(1, -1, 0, 1), glm::vec4(nan, 1, 0, 1),
                           glm::vec4(-1, -1, 0, 1), glm::vec4(3, -1, 0, 1),
                           glm::vec4(-1, 3, 0, 1)});
    const RayCastStatistics stats =
        caster.draw<ThreeQualifierShader>(target, PipelineState{}, draw.input, {}, {});
    EXPECT_EQ(stats.nonfinite_primitives, 1u);
    EXPECT_EQ(stats.fragment_shader_invocations, 64u);  // the second covers all 8 x 8
  }
  // An inverse projection that puts a visible vertex behind w = 0.
  {
    const ScalarDraw draw(
        {glm::vec4(-0.5, -0.5, 0, 1), glm::vec4(0.5, -0.5, 0, 1), glm::vec4(0, 0.5, 0, 1)});
    glm::dmat4 flip(1.0);
    flip[3][3] = -1.0;  // w -> -w
    const std::string message = error_message([&] {
      caster.draw<ThreeQualifierShader>(target, PipelineState{}, draw.input, {}, {flip, 0});
    });
    EXPECT_NE(message.find("primitive 0"), std::string::npos) << message;
    EXPECT_NE(message.find("inverse projection"), std::string::npos) << message;
  }
  // An empty draw casts nothing.
  {
    ScalarDraw draw({});
    const RayCastStatistics stats =
        caster.draw<ThreeQualifierShader>(target, PipelineState{}, draw.input, {}, {});
    EXPECT_EQ(stats.rays, 0u);
    EXPECT_EQ(stats.primitives, 0u);
  }
}

// ---- The comparison on hand-made frames ----

// A geometry of triangles given in window coordinates (w = 1, z from depth) on a
// width x height viewport, draw id 0.
DrawGeometry window_geometry(const std::vector<std::array<glm::dvec3, 3>>& triangles,
                             uint32_t width, uint32_t height) {
  DrawGeometry geometry;
  geometry.window = {width / 2.0, height / 2.0, width / 2.0, height / 2.0};
  geometry.sample_shift = sample_shift_pixels(std::max(width, height));
  for (const auto& triangle : triangles) {
    std::array<uint32_t, 3> ids;
    for (int i = 0; i < 3; ++i) {
      ids[i] = uint32_t(geometry.clip.size());
      geometry.clip.push_back(
          glm::dvec4((triangle[i].x - geometry.window.offset_x) / geometry.window.scale_x,
                     (triangle[i].y - geometry.window.offset_y) / geometry.window.scale_y,
                     2 * triangle[i].z - 1, 1.0));
    }
    geometry.triangles.push_back(ids);
  }
  return geometry;
}

struct HandFrames {
  Framebuffer raster;
  RayCastTarget ray;
  HandFrames(uint32_t width, uint32_t height)
      : raster(width, height,
               {.color_attachments = 1, .depth = true, .primitive_id = true, .draw_id = true}),
        ray(width, height) {}
  void set(bool raster_side, uint32_t x, uint32_t y, uint32_t primitive, glm::vec4 color) {
    Framebuffer& framebuffer = raster_side ? raster : ray.framebuffer;
    const size_t i = framebuffer.index(x, y);
    framebuffer.primitive_id_data()[i] = primitive;
    framebuffer.draw_id_data()[i] = 0;
    framebuffer.color_data()[i] = color;
  }
};

TEST(Compare, ClassifiesEachPixelAndMeasuresTheErrors) {
  // Triangle 0: (0,0), (8,0), (0,8), whose hypotenuse x + y = 8 passes through the centres
  // of the pixels with x + y = 7. Triangle 1: a second one far to the right, and deeper.
  const uint32_t width = 16, height = 8;
  const std::vector<DrawGeometry> geometry{window_geometry(
      {{{{0, 0, 0.5}, {8, 0, 0.5}, {0, 8, 0.5}}}, {{{9, 0, 0.7}, {16, 0, 0.7}, {16, 8, 0.7}}}},
      width, height)};
  HandFrames frames(width, height);
  const glm::vec4 grey(0.5f, 0.5f, 0.5f, 1.0f);
  frames.set(true, 1, 1, 0, grey);  // agree, identical
  frames.set(false, 1, 1, 0, grey);
  frames.set(true, 2, 1, 0, grey);  // agree within tolerance: 1e-5 relative
  frames.set(false, 2, 1, 0, grey * glm::vec4(1.00001f, 1, 1, 1));
  frames.set(true, 3, 1, 0, grey);  // shading differs: 0.1 in red
  frames.set(false, 3, 1, 0, grey + glm::vec4(0.1f, 0, 0, 0));
  frames.set(false, 3, 4, 0, grey);  // ray only, on the hypotenuse: near edge
  frames.set(true, 1, 2, 0, grey);   // raster only, interior
  frames.set(true, 2, 2, 0, grey);   // other primitive, interior of triangle 0
  frames.set(false, 2, 2, 1, grey);
  frames.set(true, 4, 3, 0, grey);  // other primitive, on the hypotenuse
  frames.set(false, 4, 3, 1, grey);

  const Comparison comparison = compare_frames(frames.raster, frames.ray, geometry, Tolerance{});
  const ComparisonReport& report = comparison.report;
  EXPECT_EQ(report.count(PixelClass::Agree), 2u);
  EXPECT_EQ(report.count(PixelClass::ShadingDiffers), 1u);
  EXPECT_EQ(report.count(PixelClass::OneMethodNearEdge), 1u);
  EXPECT_EQ(report.count(PixelClass::OneMethodInterior), 1u);
  EXPECT_EQ(report.count(PixelClass::OtherPrimitiveInterior), 1u);
  EXPECT_EQ(report.count(PixelClass::OtherPrimitiveNearEdge), 1u);
  EXPECT_EQ(report.count(PixelClass::Background), width * height - 7u);
  EXPECT_FALSE(report.passed());
  EXPECT_EQ(comparison.classes[frames.raster.index(3, 1)], PixelClass::ShadingDiffers);
  // The first failing pixel in row order: (3, 1).
  EXPECT_TRUE(report.has_failure_example);
  EXPECT_EQ(report.failure_x, 3u);
  EXPECT_EQ(report.failure_y, 1u);
  // Over the three same-primitive pixels: differences 0, 0.5 * 1e-5 (in float), 0.1.
  const double small = double(0.5f * 1.00001f) - 0.5;
  const double large = double(0.5f + 0.1f) - 0.5;
  EXPECT_EQ(report.compared_pixels, 3u);
  EXPECT_DOUBLE_EQ(report.max_difference, large);
  EXPECT_DOUBLE_EQ(report.mean_difference, (small + large) / 3);
  EXPECT_NEAR(report.psnr_db, 10 * std::log10(9.0 / (small * small + large * large)), 1e-9);
  EXPECT_EQ(report.worst.x, 3u);
  EXPECT_EQ(report.worst.y, 1u);
  EXPECT_FALSE(report.identical);
}

TEST(Compare, NearMeansWithinOneSubpixelUnitOfAnEdge) {
  // Pixel (1, 0)'s centre is (1.5, 0.5). Triangle 0's left edge is the vertical line
  // x = 1.5 + 0.9 / 256 (the centre is outside by 0.9 units: near); triangle 1's is at
  // 1.5 + 1.1 / 256 (outside by 1.1 units: not near).
  const uint32_t width = 4, height = 4;
  const double inside = 1.5 + 0.9 / 256, outside = 1.5 + 1.1 / 256;
  const std::vector<DrawGeometry> geometry{
      window_geometry({{{{inside, -4, 0.5}, {4, -4, 0.5}, {inside, 8, 0.5}}},
                       {{{outside, -4, 0.5}, {4, -4, 0.5}, {outside, 8, 0.5}}}},
                      width, height)};
  for (const uint32_t primitive : {0u, 1u}) {
    HandFrames frames(width, height);
    frames.set(true, 1, 0, primitive, glm::vec4(1.0f));
    const Comparison comparison = compare_frames(frames.raster, frames.ray, geometry, Tolerance{});
    EXPECT_EQ(comparison.classes[frames.raster.index(1, 0)],
              primitive == 0 ? PixelClass::OneMethodNearEdge : PixelClass::OneMethodInterior);
  }
}

TEST(Compare, OverlappingSurfacesAtTheSameDepthAreATieNotABug) {
  // Two large triangles covering pixel (2, 2), at depths 0.5 and 0.5 + d.
  const uint32_t width = 8, height = 8;
  for (const double d : {1e-8, 1e-4}) {
    const std::vector<DrawGeometry> geometry{
        window_geometry({{{{-8, -8, 0.5}, {16, -8, 0.5}, {-8, 16, 0.5}}},
                         {{{-8, -8, 0.5 + d}, {16, -8, 0.5 + d}, {-8, 16, 0.5 + d}}}},
                        width, height)};
    HandFrames frames(width, height);
    frames.set(true, 2, 2, 0, glm::vec4(1.0f));
    frames.set(false, 2, 2, 1, glm::vec4(1.0f));
    const Comparison comparison = compare_frames(frames.raster, frames.ray, geometry, Tolerance{});
    EXPECT_EQ(comparison.classes[frames.raster.index(2, 2)],
              d < 1e-6 ? PixelClass::OtherPrimitiveDepthTie : PixelClass::OtherPrimitiveInterior)
        << d;
  }
}

TEST(Compare, MismatchedFramesAreAClearError) {
  const std::vector<DrawGeometry> geometry{window_geometry({}, 8, 8)};
  HandFrames small(8, 8), large(8, 9);
  std::string message =
      error_message([&] { compare_frames(small.raster, large.ray, geometry, Tolerance{}); });
  EXPECT_NE(message.find("8x8"), std::string::npos) << message;
  EXPECT_NE(message.find("8x9"), std::string::npos) << message;
  // A pixel naming a primitive no cast draw has.
  small.set(true, 1, 1, 5, glm::vec4(1.0f));
  message = error_message([&] { compare_frames(small.raster, small.ray, geometry, Tolerance{}); });
  EXPECT_NE(message.find("primitive 5"), std::string::npos) << message;
  // A raster framebuffer without a draw-id attachment.
  Framebuffer plain(8, 8, {.color_attachments = 1, .depth = true, .primitive_id = true});
  message = error_message([&] { compare_frames(plain, small.ray, geometry, Tolerance{}); });
  EXPECT_NE(message.find("draw-id"), std::string::npos) << message;
}

// docs/crosscheck.md's colour of each class but agree, which takes the ramp's.
glm::vec3 documented_color(PixelClass pixel_class) {
  switch (pixel_class) {
    case PixelClass::Background:
      return glm::vec3(0.08f);  // dark grey
    case PixelClass::ShadingDiffers:
      return {1.0f, 0.0f, 1.0f};  // magenta
    case PixelClass::OtherPrimitiveInterior:
      return {1.0f, 0.0f, 0.0f};  // red
    case PixelClass::OneMethodInterior:
      return {1.0f, 0.5f, 0.0f};  // orange
    case PixelClass::OtherPrimitiveNearEdge:
      return {0.5f, 0.45f, 0.0f};  // dark yellow
    case PixelClass::OneMethodNearEdge:
      return {0.45f, 0.25f, 0.0f};  // brown
    case PixelClass::LayerNearEdge:
      return {0.3f, 0.3f, 0.0f};  // olive
    case PixelClass::OtherPrimitiveDepthTie:
      return {0.0f, 0.5f, 0.5f};  // teal
    case PixelClass::Agree:
      break;
  }
  ADD_FAILURE() << "agree has no single colour";
  return {};
}

// The ramp at `t` in [0, 1]: black, blue at the middle, white.
glm::dvec3 documented_ramp(double t) {
  return t < 0.5 ? glm::dvec3(0, 0, 2 * t) : glm::dvec3(2 * t - 1, 2 * t - 1, 1);
}

// A pixel in image coordinates (row 0 the top, as the file is written).
glm::vec4 image_pixel(const Framebuffer& image, int x, int y) {
  return image.color(uint32_t(x), image.height() - 1 - uint32_t(y));
}

bool overlap(const ImageBox& a, const ImageBox& b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
}

TEST(HeatMap, MapsEachClassToItsColourAndAgreementAlongTheRamp) {
  // Window row 0: every class but agree; row 1: agreeing pixels at differences over
  // tolerance from 0 to 1, at known places on the six-decade log scale.
  const std::array<PixelClass, 8> others = {PixelClass::Background,
                                            PixelClass::ShadingDiffers,
                                            PixelClass::OtherPrimitiveNearEdge,
                                            PixelClass::OtherPrimitiveDepthTie,
                                            PixelClass::OtherPrimitiveInterior,
                                            PixelClass::OneMethodNearEdge,
                                            PixelClass::OneMethodInterior,
                                            PixelClass::LayerNearEdge};
  const std::array<double, 8> ratios = {
      0, 1e-9, 1e-6, std::pow(10.0, -4.5), 1e-3, std::pow(10.0, -1.5), 0.1, 1};
  const std::array<double, 8> places = {0, 0, 0, 0.25, 0.5, 0.75, 5.0 / 6, 1};
  Comparison comparison;
  comparison.report.width = 8;
  comparison.report.height = 2;
  for (const PixelClass c : others) comparison.classes.push_back(c);
  comparison.difference.assign(8, 0.0f);
  for (const double ratio : ratios) {
    comparison.classes.push_back(PixelClass::Agree);
    comparison.difference.push_back(float(ratio));
  }

  const Framebuffer map = heat_map(comparison);
  ASSERT_EQ(map.width(), 8u);
  ASSERT_EQ(map.height(), 2u);
  for (uint32_t x = 0; x < 8; ++x) {
    EXPECT_EQ(map.color(x, 0), glm::vec4(documented_color(others[x]), 1.0f))
        << to_string(others[x]);
    const glm::dvec3 expected = documented_ramp(places[x]);
    const glm::vec4 got = map.color(x, 1);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], 1e-6) << ratios[x];
    EXPECT_EQ(got.a, 1.0f);
  }
}

TEST(HeatMap, LegendBandBelowTheMapShowsEveryClassAndTheRamp) {
  // A map of each class, and agreement at a few differences.
  const uint32_t width = 9, height = 3;
  Comparison comparison;
  comparison.report.width = width;
  comparison.report.height = height;
  for (uint32_t i = 0; i < width * height; ++i) {
    comparison.classes.push_back(PixelClass(i % kPixelClassCount));
    comparison.difference.push_back(float(i) / float(width * height));
  }
  const Framebuffer map = heat_map(comparison);
  const Framebuffer image = heat_map_with_legend(comparison);
  const HeatMapLegendLayout layout = heat_map_legend_layout(width, height);
  ASSERT_EQ(image.width(), layout.width);
  ASSERT_EQ(image.height(), layout.height);
  ASSERT_GT(layout.width, width);  // widened: the legend needs more room than 9 pixels
  ASSERT_GT(layout.height, height + 60);

  // The map keeps the top left, bit for bit.
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x)
      ASSERT_EQ(image_pixel(image, int(x), int(height - 1 - y)), map.color(x, y)) << x << "," << y;

  // Every box lies in the band, and none overlaps another.
  std::vector<ImageBox> boxes = {layout.ramp, layout.ramp_title.box, layout.ramp_low.box,
                                 layout.ramp_high.box};
  for (const HeatMapLegendLayout::Entry& entry : layout.entries) {
    boxes.push_back(entry.swatch);
    boxes.push_back(entry.label.box);
  }
  for (size_t i = 0; i < boxes.size(); ++i) {
    EXPECT_GE(boxes[i].x, 0) << i;
    EXPECT_GE(boxes[i].y, int(height)) << i;
    EXPECT_GT(boxes[i].width, 0) << i;
    EXPECT_GT(boxes[i].height, 0) << i;
    EXPECT_LE(boxes[i].x + boxes[i].width, int(layout.width)) << i;
    EXPECT_LE(boxes[i].y + boxes[i].height, int(layout.height)) << i;
    for (size_t j = 0; j < i; ++j) EXPECT_FALSE(overlap(boxes[i], boxes[j])) << i << " " << j;
  }

  // Text is light on the band: some pixel of each label's box is nearly the text colour.
  const auto has_ink = [&](const ImageBox& box) {
    for (int y = box.y; y < box.y + box.height; ++y)
      for (int x = box.x; x < box.x + box.width; ++x) {
        const glm::vec4 p = image_pixel(image, x, y);
        if (std::min({p.r, p.g, p.b}) >= 0.75f) return true;
      }
    return false;
  };

  // One swatch per class but agree, exactly its colour, named by its report name.
  std::vector<PixelClass> named;
  for (const HeatMapLegendLayout::Entry& entry : layout.entries) {
    named.push_back(entry.pixel_class);
    EXPECT_EQ(entry.label.text, to_string(entry.pixel_class));
    EXPECT_TRUE(has_ink(entry.label.box)) << entry.label.text;
    const glm::vec4 expected(documented_color(entry.pixel_class), 1.0f);
    for (int y = entry.swatch.y; y < entry.swatch.y + entry.swatch.height; ++y)
      for (int x = entry.swatch.x; x < entry.swatch.x + entry.swatch.width; ++x)
        ASSERT_EQ(image_pixel(image, x, y), expected) << entry.label.text << " " << x << "," << y;
  }
  std::sort(named.begin(), named.end());
  std::vector<PixelClass> every_but_agree;
  for (size_t c = 0; c < kPixelClassCount; ++c)
    if (PixelClass(c) != PixelClass::Agree) every_but_agree.push_back(PixelClass(c));
  EXPECT_EQ(named, every_but_agree);

  // The ramp: black at its left column, white at its right, the ramp's colour between,
  // with its title above and the ends' values (difference over tolerance) below them.
  const ImageBox& ramp = layout.ramp;
  ASSERT_GE(ramp.width, 64);
  for (int y = ramp.y; y < ramp.y + ramp.height; ++y)
    for (int x = ramp.x; x < ramp.x + ramp.width; ++x) {
      const glm::vec4 got = image_pixel(image, x, y);
      const glm::dvec3 expected = documented_ramp(double(x - ramp.x) / (ramp.width - 1));
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[c], expected[c], 1e-6) << x - ramp.x;
    }
  EXPECT_EQ(image_pixel(image, ramp.x, ramp.y), glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(image_pixel(image, ramp.x + ramp.width - 1, ramp.y), glm::vec4(1, 1, 1, 1));
  EXPECT_EQ(layout.ramp_low.text, "<= 1e-6");
  EXPECT_EQ(layout.ramp_high.text, "1");
  EXPECT_NE(layout.ramp_title.text.find("agree"), std::string::npos);
  for (const HeatMapLegendLayout::Text* text :
       {&layout.ramp_title, &layout.ramp_low, &layout.ramp_high})
    EXPECT_TRUE(has_ink(text->box)) << text->text;
  EXPECT_LT(layout.ramp_title.box.y, ramp.y);
  EXPECT_GE(layout.ramp_low.box.y, ramp.y + ramp.height);
  EXPECT_GE(layout.ramp_high.box.y, ramp.y + ramp.height);
  EXPECT_LE(std::abs(layout.ramp_low.box.x - ramp.x), 2);
  EXPECT_LE(std::abs(layout.ramp_high.box.x + layout.ramp_high.box.width - (ramp.x + ramp.width)),
            2);
}

TEST(HeatMap, LegendWidensOnlyMapsNarrowerThanItself) {
  const uint32_t narrow = heat_map_legend_layout(1, 1).width;
  EXPECT_GT(narrow, 200u);  // every name fits, beside its swatch
  for (const uint32_t width : {64u, 512u, 1920u}) {
    const HeatMapLegendLayout layout = heat_map_legend_layout(width, 100);
    EXPECT_EQ(layout.width, std::max(width, narrow)) << width;
    for (const HeatMapLegendLayout::Entry& entry : layout.entries)
      EXPECT_LE(entry.label.box.x + entry.label.box.width, int(layout.width)) << width;
  }
  // A wide map lays the classes out side by side: a shorter band.
  EXPECT_LT(heat_map_legend_layout(1920, 100).height, heat_map_legend_layout(64, 100).height);
}

}  // namespace
}  // namespace shadelab::crosscheck
