// Per-fragment operations, checked against GL's formulas evaluated here: window depth and
// the depth range, the depth test and depth mask, face culling and gl_FrontFacing,
// zero-area triangles, blending, the colour mask, the primitive-id and extra colour
// attachments, discard, gl_FragDepth with the late depth test, early depth rejection, and
// framebuffers of extreme sizes. Expected values never come from the library's helpers
// (shadelab::compare, blend_colors): a bug there must not cancel out.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "reference_raster.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::clip_from_window;
using testing::FacingShader;
using testing::flatten;

// ---- Shaders used only here ----

// Two colour outputs; it also fills output 2, which the pipeline must ignore because the
// shader declares only two.
struct TwoOutputShader {
  struct Uniforms {
    glm::vec4 first{1.0f};
    glm::vec4 second{1.0f};
  };
  static constexpr std::array<Varying, 0> varyings{};
  static constexpr uint32_t color_outputs = 2;
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>&, const Uniforms& uniforms, FragmentOutput& out) {
    out.color[0] = uniforms.first;
    out.color[1] = uniforms.second;
    out.color[2] = glm::vec4(9.0f);
  }
};

// Discards the pixels whose x + y is odd (a checkerboard), from gl_FragCoord.
struct CheckerDiscardShader {
  struct Uniforms {
    glm::vec4 color{1.0f};
  };
  static constexpr std::array<Varying, 0> varyings{};
  static constexpr bool discards = true;
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms& uniforms, FragmentOutput& out) {
    const int x = int(std::floor(in.frag_coord().x));
    const int y = int(std::floor(in.frag_coord().y));
    if ((x + y) % 2 != 0) {
      out.discard();
      return;
    }
    out.color[0] = uniforms.color;
  }
};

// gl_FragDepth = base + slope * pixel x, whatever the geometry's depth.
struct FragDepthShader {
  struct Uniforms {
    float base = 0.0f;
    float slope = 0.0f;
    glm::vec4 color{1.0f};
  };
  static constexpr std::array<Varying, 0> varyings{};
  static constexpr bool writes_depth = true;
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms& uniforms, FragmentOutput& out) {
    out.depth = uniforms.base + uniforms.slope * std::floor(in.frag_coord().x);
    out.color[0] = uniforms.color;
  }
};

// ---- Helpers ----

// Draws clip-space positions (attribute 0 only) as the state's topology with shader S.
template <class S>
DrawStatistics draw_positions(Renderer& renderer, Framebuffer& framebuffer,
                              const std::vector<glm::vec4>& positions, const PipelineState& state,
                              const typename S::Uniforms& uniforms = {}) {
  const std::vector<float> data = flatten(positions);
  const VertexAttribute attribute{data, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = uint32_t(positions.size());
  return renderer.draw<S>(framebuffer, state, input, uniforms);
}

DrawStatistics draw_constant(Renderer& renderer, Framebuffer& framebuffer,
                             const std::vector<glm::vec4>& positions, const PipelineState& state,
                             glm::vec4 color) {
  shaders::ConstantColorShader::Uniforms uniforms;
  uniforms.color = color;
  return draw_positions<shaders::ConstantColorShader>(renderer, framebuffer, positions, state,
                                                      uniforms);
}

// The window rectangle [x0, x1] x [y0, y1] at window depth z (depth range [0, 1]) as two
// counter-clockwise triangles. With integer bounds it covers exactly the pixels
// x0 <= x < x1, y0 <= y < y1: no pixel centre lies on its boundary.
std::vector<glm::vec4> window_rect(double x0, double y0, double x1, double y1, double z,
                                   uint32_t width, uint32_t height, double w = 1.0) {
  auto p = [&](double x, double y) { return clip_from_window(x, y, z, w, width, height); };
  return {p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y0), p(x1, y1), p(x0, y1)};
}

// The same rectangle wound clockwise (each triangle's last two vertices swapped).
std::vector<glm::vec4> window_rect_cw(double x0, double y0, double x1, double y1, double z,
                                      uint32_t width, uint32_t height) {
  std::vector<glm::vec4> rect = window_rect(x0, y0, x1, y1, z, width, height);
  std::swap(rect[1], rect[2]);
  std::swap(rect[4], rect[5]);
  return rect;
}

std::vector<glm::vec4> full_screen_quad(float z_ndc = 0.0f, float w = 1.0f) {
  return {{-w, -w, z_ndc * w, w}, {w, -w, z_ndc * w, w}, {w, w, z_ndc * w, w},
          {-w, -w, z_ndc * w, w}, {w, w, z_ndc * w, w},  {-w, w, z_ndc * w, w}};
}

void append(std::vector<glm::vec4>& to, const std::vector<glm::vec4>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

size_t count_pixels(const Framebuffer& framebuffer, glm::vec4 value, uint32_t attachment = 0) {
  size_t count = 0;
  for (uint32_t y = 0; y < framebuffer.height(); ++y)
    for (uint32_t x = 0; x < framebuffer.width(); ++x)
      if (framebuffer.color(x, y, attachment) == value) ++count;
  return count;
}

const glm::vec4 kRed(1, 0, 0, 1), kGreen(0, 1, 0, 1), kBlue(0, 0, 1, 1), kClear(0, 0, 0, 0);

// ---- Window depth ----

TEST(FragmentOps, WindowDepthFollowsTheDepthRangeFormula) {
  // z_w = (f - n) / 2 * z_ndc + (n + f) / 2, evaluated in double; reversed and empty
  // ranges included. The draw uses w = 1 and w = 3 so that the division by w is part of it.
  struct Range {
    float near_value, far_value;
  };
  const Range ranges[] = {{0.0f, 1.0f}, {1.0f, 0.0f}, {0.25f, 0.75f},
                          {0.9f, 0.1f}, {0.3f, 0.3f}, {0.0f, 0.5f}};
  const float z_ndc_values[] = {-1.0f, -0.6f, -0.25f, 0.0f, 0.3f, 0.7f, 1.0f};
  Renderer renderer({.threads = 1});
  for (const Range& range : ranges) {
    for (float z_ndc : z_ndc_values) {
      for (float w : {1.0f, 3.0f}) {
        Framebuffer framebuffer(2, 2);
        framebuffer.clear_depth(0.5f);
        PipelineState state;
        state.depth_range = {range.near_value, range.far_value};
        state.depth.test = true;  // depth is only written with the test enabled
        state.depth.func = CompareFunc::Always;
        draw_constant(renderer, framebuffer, full_screen_quad(z_ndc, w), state, kRed);
        const double n = range.near_value, f = range.far_value;
        const double expected = (f - n) / 2 * double(z_ndc) + (n + f) / 2;
        for (uint32_t y = 0; y < 2; ++y)
          for (uint32_t x = 0; x < 2; ++x)
            EXPECT_NEAR(framebuffer.depth(x, y), expected, 1e-6)
                << "range [" << n << ", " << f << "] z_ndc " << z_ndc << " w " << w;
      }
    }
  }
}

TEST(FragmentOps, DepthRangeValuesAreClampedToZeroOne) {
  // glDepthRangef clamps both arguments to [0, 1]: [-0.5, 2] behaves as [0, 1].
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(2, 2);
  PipelineState state;
  state.depth_range = {-0.5f, 2.0f};
  state.depth.test = true;
  state.depth.func = CompareFunc::Always;
  draw_constant(renderer, framebuffer, full_screen_quad(0.5f), state, kRed);
  EXPECT_FLOAT_EQ(framebuffer.depth(0, 0), 0.75f);
  draw_constant(renderer, framebuffer, full_screen_quad(-1.0f), state, kRed);
  EXPECT_FLOAT_EQ(framebuffer.depth(1, 1), 0.0f);
}

TEST(FragmentOps, DepthIsLinearInScreenSpaceWhateverW) {
  // Window z interpolates with screen-space barycentrics (noperspective), even when the
  // vertices' w differ: window vertices (0,0), (8,0), (0,8) give b1 = x/8, b2 = y/8.
  const uint32_t size = 8;
  const double z[3] = {0.1, 0.5, 0.9};
  const std::vector<glm::vec4> triangle = {clip_from_window(0, 0, z[0], 1.0, size, size),
                                           clip_from_window(8, 0, z[1], 2.0, size, size),
                                           clip_from_window(0, 8, z[2], 4.0, size, size)};
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(size, size);
  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::Always;
  draw_constant(renderer, framebuffer, triangle, state, kRed);
  int covered = 0;
  for (uint32_t y = 0; y < size; ++y) {
    for (uint32_t x = 0; x < size; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      // x + y = 8 lies on the hypotenuse, which runs down-left: a right edge, exclusive.
      const bool inside = px + py < 8.0;
      ASSERT_EQ(framebuffer.color(x, y) == kRed, inside) << x << "," << y;
      if (!inside) {
        EXPECT_EQ(framebuffer.depth(x, y), 1.0f);
        continue;
      }
      ++covered;
      const double b1 = px / 8, b2 = py / 8, b0 = 1 - b1 - b2;
      EXPECT_NEAR(framebuffer.depth(x, y), b0 * z[0] + b1 * z[1] + b2 * z[2], 2e-6)
          << x << "," << y;
    }
  }
  EXPECT_EQ(covered, 28);  // 7 + 6 + ... + 1 pixels below the hypotenuse
}

// ---- The depth test ----

// Which regions each function passes, by hand from GL's table: the incoming depth is
// lower than, equal to, or greater than the stored one.
struct DepthCase {
  CompareFunc func;
  bool lower, equal, greater;
};
constexpr DepthCase kDepthCases[] = {
    {CompareFunc::Never, false, false, false},      {CompareFunc::Less, true, false, false},
    {CompareFunc::Equal, false, true, false},       {CompareFunc::LessEqual, true, true, false},
    {CompareFunc::Greater, false, false, true},     {CompareFunc::NotEqual, true, false, true},
    {CompareFunc::GreaterEqual, false, true, true}, {CompareFunc::Always, true, true, true},
};

TEST(FragmentOps, EveryDepthFunctionWritesExactlyThePixelsItPasses) {
  // A 16x4 framebuffer whose depth holds, by 4-column band: 0.75, 0.5, 0.25, 1.0 (cleared).
  // A full-screen quad at 0.5 then meets a stored depth above, equal to, below, and above
  // it. Depths 0.25, 0.5, 0.75 come from z_ndc -0.5, 0, 0.5: exact in float, so Equal is
  // a fair test.
  const uint32_t width = 16, height = 4;
  const float stored[4] = {0.75f, 0.5f, 0.25f, 1.0f};
  for (const DepthCase& c : kDepthCases) {
    for (bool write : {true, false}) {
      Renderer renderer({.threads = 1});
      Framebuffer framebuffer(width, height);
      framebuffer.clear_color(kClear);
      PipelineState reference;
      reference.depth.test = true;
      reference.depth.func = CompareFunc::Always;
      std::vector<glm::vec4> bands;
      for (int band = 0; band < 3; ++band)
        append(bands, window_rect(4 * band, 0, 4 * band + 4, height, stored[band], width, height));
      draw_constant(renderer, framebuffer, bands, reference, kBlue);
      for (uint32_t x = 0; x < width; ++x)
        ASSERT_EQ(framebuffer.depth(x, 0), stored[x / 4]) << "reference depth at column " << x;

      PipelineState state;
      state.depth.test = true;
      state.depth.func = c.func;
      state.depth.write = write;
      const DrawStatistics stats = draw_constant(
          renderer, framebuffer, window_rect(0, 0, width, height, 0.5, width, height), state, kRed);

      uint64_t passed = 0;
      for (uint32_t y = 0; y < height; ++y) {
        for (uint32_t x = 0; x < width; ++x) {
          const uint32_t band = x / 4;
          const bool pass = band == 1 ? c.equal : band == 2 ? c.greater : c.lower;
          passed += pass;
          const glm::vec4 before = band == 3 ? kClear : kBlue;
          EXPECT_EQ(framebuffer.color(x, y), pass ? kRed : before)
              << to_string(c.func) << " write " << write << " at " << x << "," << y;
          EXPECT_EQ(framebuffer.depth(x, y), pass && write ? 0.5f : stored[band])
              << to_string(c.func) << " write " << write << " at " << x << "," << y;
        }
      }
      EXPECT_EQ(stats.samples_passed, passed) << to_string(c.func);
      // The constant-colour shader neither discards nor writes depth: the test runs early.
      EXPECT_EQ(stats.early_depth_rejects, width * height - passed) << to_string(c.func);
      EXPECT_EQ(stats.late_depth_rejects, 0u);
      EXPECT_EQ(stats.fragment_shader_invocations, passed) << to_string(c.func);
    }
  }
}

TEST(FragmentOps, DisabledDepthTestPassesEverythingAndWritesNoDepth) {
  // GL: with GL_DEPTH_TEST disabled the depth buffer is not updated, whatever glDepthMask
  // and glDepthFunc say.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(4, 4);
  framebuffer.clear_depth(0.125f);
  PipelineState state;
  state.depth.test = false;
  state.depth.write = true;
  state.depth.func = CompareFunc::Never;
  const DrawStatistics stats =
      draw_constant(renderer, framebuffer, full_screen_quad(0.5f), state, kRed);
  EXPECT_EQ(count_pixels(framebuffer, kRed), 16u);
  EXPECT_EQ(stats.samples_passed, 16u);
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x) EXPECT_EQ(framebuffer.depth(x, y), 0.125f);
}

TEST(FragmentOps, DepthTestWithoutDepthBufferAlwaysPasses) {
  // GL: "if there is no depth buffer, it is as if the depth test always passes".
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(4, 4, {.color_attachments = 1, .depth = false});
  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::Never;
  const DrawStatistics stats =
      draw_constant(renderer, framebuffer, full_screen_quad(), state, kRed);
  EXPECT_EQ(count_pixels(framebuffer, kRed), 16u);
  EXPECT_EQ(stats.samples_passed, 16u);
  EXPECT_EQ(stats.early_depth_rejects, 0u);
}

// ---- Culling and facing ----

TEST(FragmentOps, CullModesAndFrontFaceDrawTheHandCountedHalves) {
  // 8x8: the left half (columns 0-3) is a counter-clockwise quad, the right half a
  // clockwise one; 32 pixels each.
  const uint32_t size = 8;
  std::vector<glm::vec4> scene = window_rect(0, 0, 4, 8, 0.5, size, size);
  append(scene, window_rect_cw(4, 0, 8, 8, 0.5, size, size));
  struct Case {
    FrontFace front;
    CullMode cull;
    bool left, right;  // which half is drawn
  };
  const Case cases[] = {
      {FrontFace::CounterClockwise, CullMode::None, true, true},
      {FrontFace::CounterClockwise, CullMode::Front, false, true},
      {FrontFace::CounterClockwise, CullMode::Back, true, false},
      {FrontFace::CounterClockwise, CullMode::FrontAndBack, false, false},
      {FrontFace::Clockwise, CullMode::None, true, true},
      {FrontFace::Clockwise, CullMode::Front, true, false},
      {FrontFace::Clockwise, CullMode::Back, false, true},
      {FrontFace::Clockwise, CullMode::FrontAndBack, false, false},
  };
  for (const Case& c : cases) {
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(size, size);
    PipelineState state;
    state.rasterizer.front_face = c.front;
    state.rasterizer.cull = c.cull;
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, scene, state);
    const int label = int(c.front) * 10 + int(c.cull);
    for (uint32_t y = 0; y < size; ++y)
      for (uint32_t x = 0; x < size; ++x)
        EXPECT_EQ(framebuffer.color(x, y).r, (x < 4 ? c.left : c.right) ? 1.0f : 0.0f)
            << "case " << label << " at " << x << "," << y;
    const uint64_t drawn_triangles = 2u * (c.left + c.right);
    EXPECT_EQ(stats.culled_primitives, 4u - drawn_triangles) << "case " << label;
    EXPECT_EQ(stats.rasterized_primitives, drawn_triangles) << "case " << label;
    EXPECT_EQ(stats.samples_passed, 16u * drawn_triangles) << "case " << label;
  }
}

TEST(FragmentOps, FrontFacingReachesTheShader) {
  // Same scene without culling: gl_FrontFacing is true on the front half only, and which
  // half is front follows glFrontFace.
  const uint32_t size = 8;
  std::vector<glm::vec4> scene = window_rect(0, 0, 4, 8, 0.5, size, size);
  append(scene, window_rect_cw(4, 0, 8, 8, 0.5, size, size));
  for (FrontFace front : {FrontFace::CounterClockwise, FrontFace::Clockwise}) {
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(size, size);
    framebuffer.clear_color(glm::vec4(0.5f));
    PipelineState state;
    state.rasterizer.front_face = front;
    draw_positions<FacingShader>(renderer, framebuffer, scene, state);
    const bool ccw_front = front == FrontFace::CounterClockwise;
    for (uint32_t y = 0; y < size; ++y)
      for (uint32_t x = 0; x < size; ++x)
        EXPECT_EQ(framebuffer.color(x, y).r, (x < 4) == ccw_front ? 1.0f : 0.0f) << x << "," << y;
  }
}

TEST(FragmentOps, StripTrianglesShareTheFacingOfTheirFirst) {
  // A 4-vertex strip: triangle 1 is (v1, v3, v2) for facing, so both halves of the quad
  // are front-facing; reversing the strip's start makes both back-facing.
  const std::vector<glm::vec4> strip = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {-1, 1, 0, 1}, {1, 1, 0, 1}};
  const std::vector<glm::vec4> reversed = {
      {1, -1, 0, 1}, {-1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  for (const auto& [positions, front] : {std::pair{strip, 1.0f}, std::pair{reversed, 0.0f}}) {
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(4, 4);
    framebuffer.clear_color(glm::vec4(0.5f));
    PipelineState state;
    state.topology = Topology::TriangleStrip;
    draw_positions<FacingShader>(renderer, framebuffer, positions, state);
    EXPECT_EQ(count_pixels(framebuffer, glm::vec4(front, 0, 0, 1)), 16u);
  }
}

TEST(FragmentOps, ZeroAreaTrianglesAreDroppedAsDegenerate) {
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(8, 8);
  const std::vector<glm::vec4> triangles = {
      // Collinear along the diagonal.
      {-1, -1, 0, 1},
      {0, 0, 0, 1},
      {1, 1, 0, 1},
      // Two coincident vertices.
      {-1, -1, 0, 1},
      {1, 1, 0, 1},
      {1, 1, 0, 1},
      // A real triangle 1/1000 pixel wide: its vertices snap to the same 1/256 column.
      clip_from_window(2.0, 0.0, 0.5, 1, 8, 8),
      clip_from_window(2.001, 0.0, 0.5, 1, 8, 8),
      clip_from_window(2.0, 8.0, 0.5, 1, 8, 8),
      // A visible triangle in the same draw.
      clip_from_window(4, 4, 0.5, 1, 8, 8),
      clip_from_window(8, 4, 0.5, 1, 8, 8),
      clip_from_window(8, 8, 0.5, 1, 8, 8)};
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, triangles);
  EXPECT_EQ(stats.degenerate_primitives, 3u);
  EXPECT_EQ(stats.rasterized_primitives, 1u);
  // Only the visible one: pixels (4+i, 4+j) with i >= j, 4 + 3 + 2 + 1 = 10.
  EXPECT_EQ(stats.fragment_shader_invocations, 10u);
  size_t lit = 0;
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 8; ++x) {
      const bool inside = x >= 4 && y >= 4 && x - 4 >= y - 4;
      EXPECT_EQ(framebuffer.color(x, y).r, inside ? 1.0f : 0.0f) << x << "," << y;
      lit += framebuffer.color(x, y).r > 0;
    }
  EXPECT_EQ(lit, 10u);
}

// ---- Blending ----

constexpr BlendFactor kFactors[] = {BlendFactor::Zero,     BlendFactor::One,
                                    BlendFactor::SrcColor, BlendFactor::OneMinusSrcColor,
                                    BlendFactor::DstColor, BlendFactor::OneMinusDstColor,
                                    BlendFactor::SrcAlpha, BlendFactor::OneMinusSrcAlpha,
                                    BlendFactor::DstAlpha, BlendFactor::OneMinusDstAlpha};
constexpr BlendEquation kEquations[] = {BlendEquation::Add, BlendEquation::Subtract,
                                        BlendEquation::ReverseSubtract, BlendEquation::Min,
                                        BlendEquation::Max};

// GL's factor table (glBlendFunc): an RGB factor weighs channel c; the alpha factor weighs
// A, where SRC_COLOR means As and DST_COLOR means Ad.
double rgb_factor(BlendFactor f, const glm::dvec4& s, const glm::dvec4& d, int c) {
  switch (f) {
    case BlendFactor::Zero:
      return 0;
    case BlendFactor::One:
      return 1;
    case BlendFactor::SrcColor:
      return s[c];
    case BlendFactor::OneMinusSrcColor:
      return 1 - s[c];
    case BlendFactor::DstColor:
      return d[c];
    case BlendFactor::OneMinusDstColor:
      return 1 - d[c];
    case BlendFactor::SrcAlpha:
      return s.a;
    case BlendFactor::OneMinusSrcAlpha:
      return 1 - s.a;
    case BlendFactor::DstAlpha:
      return d.a;
    case BlendFactor::OneMinusDstAlpha:
      return 1 - d.a;
  }
  return -1000;
}
double alpha_factor(BlendFactor f, const glm::dvec4& s, const glm::dvec4& d) {
  switch (f) {
    case BlendFactor::Zero:
      return 0;
    case BlendFactor::One:
      return 1;
    case BlendFactor::SrcColor:
    case BlendFactor::SrcAlpha:
      return s.a;
    case BlendFactor::OneMinusSrcColor:
    case BlendFactor::OneMinusSrcAlpha:
      return 1 - s.a;
    case BlendFactor::DstColor:
    case BlendFactor::DstAlpha:
      return d.a;
    case BlendFactor::OneMinusDstColor:
    case BlendFactor::OneMinusDstAlpha:
      return 1 - d.a;
  }
  return -1000;
}
// glBlendEquation; MIN and MAX ignore the factors.
double blend_equation(BlendEquation e, double s, double sf, double d, double df) {
  switch (e) {
    case BlendEquation::Add:
      return s * sf + d * df;
    case BlendEquation::Subtract:
      return s * sf - d * df;
    case BlendEquation::ReverseSubtract:
      return d * df - s * sf;
    case BlendEquation::Min:
      return s < d ? s : d;
    case BlendEquation::Max:
      return s > d ? s : d;
  }
  return -1000;
}

TEST(FragmentOps, EveryBlendFactorAndEquationMatchesGLsFormulas) {
  // Every (src, dst) factor pair under every equation, for RGB and, in the same draws with
  // other factors and equations, for alpha. Source and destination are distinct per
  // channel, so a factor reading the wrong channel shows; they are dyadic fractions of few
  // bits, so float arithmetic is exact and the results compare for equality. Float
  // attachments are not clamped (negative results stay).
  const glm::vec4 source(0.625f, 0.75f, 0.875f, 0.3125f);
  const glm::vec4 destination(0.125f, 0.5f, 0.9375f, 0.4375f);
  const glm::dvec4 s(source), d(destination);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(1, 1);
  const std::vector<glm::vec4> triangle = {{-1, -1, 0, 1}, {3, -1, 0, 1}, {-1, 3, 0, 1}};
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      for (int e = 0; e < 5; ++e) {
        PipelineState state;
        state.blend.enabled = true;
        state.blend.src_rgb = kFactors[i];
        state.blend.dst_rgb = kFactors[j];
        state.blend.src_alpha = kFactors[(i + 3) % 10];
        state.blend.dst_alpha = kFactors[(j + 7) % 10];
        state.blend.equation_rgb = kEquations[e];
        state.blend.equation_alpha = kEquations[(e + 2) % 5];
        framebuffer.clear_color(destination);
        draw_constant(renderer, framebuffer, triangle, state, source);
        const glm::vec4 got = framebuffer.color(0, 0);
        for (int c = 0; c < 3; ++c) {
          const double expected = blend_equation(state.blend.equation_rgb, s[c],
                                                 rgb_factor(state.blend.src_rgb, s, d, c), d[c],
                                                 rgb_factor(state.blend.dst_rgb, s, d, c));
          EXPECT_EQ(got[c], float(expected))
              << "rgb factors " << i << "," << j << " equation " << e << " channel " << c;
        }
        const double expected_alpha = blend_equation(state.blend.equation_alpha, s.a,
                                                     alpha_factor(state.blend.src_alpha, s, d), d.a,
                                                     alpha_factor(state.blend.dst_alpha, s, d));
        EXPECT_EQ(got.a, float(expected_alpha)) << "alpha factors " << (i + 3) % 10 << ","
                                                << (j + 7) % 10 << " equation " << (e + 2) % 5;
      }
    }
  }
}

TEST(FragmentOps, BlendingIsOffByDefault) {
  // A default PipelineState replaces the destination, as a fresh GL context does.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(2, 2);
  framebuffer.clear_color(glm::vec4(0.5f));
  draw_constant(renderer, framebuffer, full_screen_quad(), PipelineState{},
                glm::vec4(0.25f, 0, 0, 0));
  EXPECT_EQ(count_pixels(framebuffer, glm::vec4(0.25f, 0, 0, 0)), 4u);
}

// gl_PrimitiveID as a colour of dyadic fractions, alpha 1/4, 1/2 or 3/4: consecutive
// primitives differ in every channel, so blending them in the wrong order shows.
struct PrimitiveTintShader {
  struct Uniforms {};
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static glm::vec4 tint(uint32_t id) {
    return glm::vec4(float(id * 3 % 8) / 8, float(id * 5 % 8) / 8, float(id * 7 % 8) / 8,
                     float(1 + id % 3) / 4);
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = tint(in.primitive_id());
  }
};

TEST(FragmentOps, SmallTrianglesSharingQuadsBlendAndDepthTestInPrimitiveOrder) {
  // 2000 random triangles of a pixel or two, crowded into 12x12 pixels, drawn in one draw with
  // SRC_ALPHA / ONE_MINUS_SRC_ALPHA blending and a LEQUAL depth test: every pixel gets many
  // fragments whose result depends on their order. Consecutive triangles often cover
  // different pixels of one 2x2 quad (they may then be shaded in one batch) or the same
  // pixel (they may not). The expected image is computed pixel by pixel in primitive order
  // from the reference coverage (tests/reference_raster.h), in double precision.
  using testing::FixedPoint;
  constexpr int kSize = 16;
  std::mt19937 random(20261219);
  std::uniform_int_distribution<int> corner(4 * 256, 11 * 256), offset(-640, 640),
      depth_step(0, 15);
  std::vector<FixedPoint> vertices;
  std::vector<glm::vec4> clip;
  std::vector<double> depth;  // window depth of each triangle, dyadic so exact in float
  // Each triangle starts at the previous one's last vertex, as a mesh's neighbours do.
  FixedPoint start{corner(random), corner(random)};
  auto near = [&](const FixedPoint& p) {
    return FixedPoint{std::clamp<int64_t>(p.x + offset(random), 2 * 256, 14 * 256),
                      std::clamp<int64_t>(p.y + offset(random), 2 * 256, 14 * 256)};
  };
  for (int t = 0; t < 2000; ++t) {
    const double z_ndc = double(depth_step(random)) / 8 - 1;
    depth.push_back(0.5 * z_ndc + 0.5);
    const std::array<FixedPoint, 3> triangle{start, near(start), near(start)};
    for (const FixedPoint& p : triangle) {
      vertices.push_back(p);
      clip.push_back(testing::clip_from_fixed(p, kSize, float(z_ndc)));
    }
    start = triangle[2];
  }

  std::vector<glm::dvec4> expected_color(kSize * kSize, glm::dvec4(0.0));
  std::vector<double> expected_depth(kSize * kSize, 1.0);
  // Per quad, the lanes the previous triangle covered.
  std::vector<uint32_t> previous_quad_lanes(size_t(kSize / 2) * (kSize / 2), 0);
  uint32_t quads_split = 0, pixels_shared = 0;
  for (uint32_t t = 0; t < 2000; ++t) {
    std::vector<uint32_t> quad_lanes(size_t(kSize / 2) * (kSize / 2), 0);
    for (int y = 0; y < kSize; ++y) {
      for (int x = 0; x < kSize; ++x) {
        if (!testing::reference_covers(vertices[3 * t], vertices[3 * t + 1], vertices[3 * t + 2], x,
                                       y))
          continue;
        quad_lanes[size_t(y / 2) * (kSize / 2) + x / 2] |= 1u << (y % 2 * 2 + x % 2);
        const size_t pixel = size_t(y) * kSize + x;
        if (!(depth[t] <= expected_depth[pixel])) continue;
        expected_depth[pixel] = depth[t];
        const glm::dvec4 source(PrimitiveTintShader::tint(t));
        expected_color[pixel] = source * source.a + expected_color[pixel] * (1 - source.a);
      }
    }
    for (size_t quad = 0; quad < quad_lanes.size(); ++quad) {
      if ((quad_lanes[quad] & previous_quad_lanes[quad]) != 0)
        ++pixels_shared;
      else if (quad_lanes[quad] != 0 && previous_quad_lanes[quad] != 0)
        ++quads_split;
    }
    previous_quad_lanes = quad_lanes;
  }
  // Both cases the batching must tell apart occur often.
  EXPECT_GT(quads_split, 100u);
  EXPECT_GT(pixels_shared, 100u);

  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::LessEqual;
  state.blend.enabled = true;
  state.blend.src_rgb = state.blend.src_alpha = BlendFactor::SrcAlpha;
  state.blend.dst_rgb = state.blend.dst_alpha = BlendFactor::OneMinusSrcAlpha;
  for (const RendererOptions options : {RendererOptions{1, 64}, RendererOptions{2, 8}}) {
    Renderer renderer(options);
    Framebuffer framebuffer(kSize, kSize);
    framebuffer.clear_color(glm::vec4(0.0f));
    framebuffer.clear_depth(1.0f);
    draw_positions<PrimitiveTintShader>(renderer, framebuffer, clip, state, {});
    for (uint32_t y = 0; y < kSize; ++y) {
      for (uint32_t x = 0; x < kSize; ++x) {
        const size_t pixel = size_t(y) * kSize + x;
        ASSERT_EQ(framebuffer.depth(x, y), float(expected_depth[pixel]))
            << "pixel " << x << "," << y << ", tile " << options.tile_size;
        for (int c = 0; c < 4; ++c)
          ASSERT_NEAR(framebuffer.color(x, y)[c], expected_color[pixel][c], 1e-5)
              << "pixel " << x << "," << y << " channel " << c << ", tile " << options.tile_size;
      }
    }
  }
}

// ---- Colour mask ----

TEST(FragmentOps, ColorMaskKeepsEachMaskedChannel) {
  const glm::vec4 destination(0.125f, 0.25f, 0.375f, 0.5f);
  const glm::vec4 source(0.625f, 0.75f, 0.875f, 1.0f);
  Renderer renderer({.threads = 1});
  for (int bits = 0; bits < 16; ++bits) {
    for (bool blend : {false, true}) {
      Framebuffer framebuffer(3, 3);
      framebuffer.clear_color(destination);
      PipelineState state;
      state.color_mask = {(bits & 1) != 0, (bits & 2) != 0, (bits & 4) != 0, (bits & 8) != 0};
      state.depth.test = true;
      state.depth.func = CompareFunc::Always;
      if (blend) {  // additive: the mask applies to the blended value
        state.blend.enabled = true;
        state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
        state.blend.src_alpha = state.blend.dst_alpha = BlendFactor::One;
      }
      const DrawStatistics stats =
          draw_constant(renderer, framebuffer, full_screen_quad(0.5f), state, source);
      glm::vec4 expected;
      for (int c = 0; c < 4; ++c) {
        const float written = blend ? source[c] + destination[c] : source[c];
        expected[c] = (bits >> c) & 1 ? written : destination[c];
      }
      EXPECT_EQ(count_pixels(framebuffer, expected), 9u) << "mask " << bits << " blend " << blend;
      // The colour mask never affects the depth buffer or the sample count.
      EXPECT_EQ(framebuffer.depth(1, 1), 0.75f) << "mask " << bits;
      EXPECT_EQ(stats.samples_passed, 9u) << "mask " << bits;
    }
  }
}

// ---- Primitive id and extra colour attachments ----

TEST(FragmentOps, PrimitiveIdAttachmentHoldsEachPixelsPrimitive) {
  // 8x4: two 4x4 quads, each split along its diagonal. Triangle A = (0,0),(4,0),(4,4)
  // covers local x >= y (the diagonal runs down-left: a left edge, inclusive), B the rest.
  const uint32_t width = 8, height = 4;
  std::vector<glm::vec4> scene = window_rect(0, 0, 4, 4, 0.5, width, height);
  append(scene, window_rect(4, 0, 8, 4, 0.5, width, height));
  auto expected_id = [](uint32_t x, uint32_t y) {
    const uint32_t quad = x / 4, local = x % 4;
    return 2 * quad + (local >= y ? 0u : 1u);
  };
  Renderer renderer({.threads = 1});
  {
    Framebuffer framebuffer(width, height,
                            {.color_attachments = 1, .depth = true, .primitive_id = true});
    ASSERT_TRUE(framebuffer.has_primitive_id());
    EXPECT_EQ(framebuffer.primitive_id(0, 0), kNoPrimitive);
    draw_constant(renderer, framebuffer, scene, PipelineState{}, kRed);
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x)
        EXPECT_EQ(framebuffer.primitive_id(x, y), expected_id(x, y)) << x << "," << y;
  }
  {
    // gl_PrimitiveID counts from the draw's first vertex: skipping triangle A renumbers
    // the others from 0, and A's pixels keep the cleared value.
    Framebuffer framebuffer(width, height,
                            {.color_attachments = 1, .depth = true, .primitive_id = true});
    const std::vector<float> data = flatten(scene);
    const VertexAttribute attribute{data, 4};
    DrawInput input;
    input.attributes = std::span(&attribute, 1);
    input.first = 3;
    input.count = 9;
    renderer.draw<shaders::ConstantColorShader>(framebuffer, PipelineState{}, input, {});
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x) {
        const uint32_t id = expected_id(x, y);
        EXPECT_EQ(framebuffer.primitive_id(x, y), id == 0 ? kNoPrimitive : id - 1) << x << "," << y;
      }
  }
  {
    // Fragments that fail the depth test write no primitive id. The 8x4 rectangle's
    // diagonal y = x / 2 passes no pixel centre: triangle 0 holds x >= 2 y + 1.
    Framebuffer framebuffer(width, height,
                            {.color_attachments = 1, .depth = true, .primitive_id = true});
    PipelineState state;
    state.depth.test = true;
    draw_constant(renderer, framebuffer, window_rect(0, 0, 8, 4, 0.25, width, height), state, kRed);
    draw_constant(renderer, framebuffer, window_rect(0, 0, 4, 4, 0.75, width, height), state,
                  kBlue);
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x)
        EXPECT_EQ(framebuffer.primitive_id(x, y), x >= 2 * y + 1 ? 0u : 1u) << x << "," << y;
  }
}

TEST(FragmentOps, DrawIdAttachmentNamesTheDrawThatWroteEachPixel) {
  // Three draws into one 8x4 framebuffer with the depth test on: a far rectangle over the
  // whole of it, a near one over the left half, and one behind both (it writes nothing).
  // Each pixel holds the renderer's number of the draw that won it, as DrawStatistics
  // reports it.
  const uint32_t width = 8, height = 4;
  Renderer renderer({.threads = 2, .tile_size = 8});
  Framebuffer framebuffer(width, height, {.color_attachments = 1, .depth = true, .draw_id = true});
  ASSERT_TRUE(framebuffer.has_draw_id());
  EXPECT_EQ(framebuffer.draw_id(3, 2), kNoDraw);
  renderer.clear(framebuffer, {.draw_id = 77u});
  EXPECT_EQ(framebuffer.draw_id(3, 2), 77u);
  PipelineState state;
  state.depth.test = true;
  const DrawStatistics far = draw_constant(
      renderer, framebuffer, window_rect(0, 0, 8, 4, 0.5, width, height), state, kRed);
  const DrawStatistics near = draw_constant(
      renderer, framebuffer, window_rect(0, 0, 4, 4, 0.25, width, height), state, kBlue);
  const DrawStatistics hidden = draw_constant(
      renderer, framebuffer, window_rect(0, 0, 8, 4, 0.75, width, height), state, kRed);
  EXPECT_EQ(near.draw_id, far.draw_id + 1);
  EXPECT_EQ(hidden.draw_id, far.draw_id + 2);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x)
      EXPECT_EQ(framebuffer.draw_id(x, y), x < 4 ? near.draw_id : far.draw_id) << x << "," << y;
}

TEST(FragmentOps, ShaderOutputsGoToTheirOwnAttachments) {
  Renderer renderer({.threads = 1});
  const glm::vec4 untouched(0.5f, 0.5f, 0.5f, 0.5f);
  TwoOutputShader::Uniforms uniforms{kRed, kGreen};
  {
    // Three attachments, two outputs: attachment 2 keeps its clear value.
    Framebuffer framebuffer(5, 3, {.color_attachments = 3});
    for (uint32_t k = 0; k < 3; ++k) framebuffer.clear_color(untouched, k);
    draw_positions<TwoOutputShader>(renderer, framebuffer, full_screen_quad(), PipelineState{},
                                    uniforms);
    EXPECT_EQ(count_pixels(framebuffer, kRed, 0), 15u);
    EXPECT_EQ(count_pixels(framebuffer, kGreen, 1), 15u);
    EXPECT_EQ(count_pixels(framebuffer, untouched, 2), 15u);
  }
  {
    // One attachment: only output 0 lands.
    Framebuffer framebuffer(5, 3, {.color_attachments = 1});
    draw_positions<TwoOutputShader>(renderer, framebuffer, full_screen_quad(), PipelineState{},
                                    uniforms);
    EXPECT_EQ(count_pixels(framebuffer, kRed, 0), 15u);
  }
  {
    // A one-output shader leaves attachment 1 alone.
    Framebuffer framebuffer(5, 3, {.color_attachments = 2});
    framebuffer.clear_color(untouched, 1);
    draw_constant(renderer, framebuffer, full_screen_quad(), PipelineState{}, kBlue);
    EXPECT_EQ(count_pixels(framebuffer, kBlue, 0), 15u);
    EXPECT_EQ(count_pixels(framebuffer, untouched, 1), 15u);
  }
  {
    // Blending and the colour mask apply to every attachment, each with its own
    // destination.
    Framebuffer framebuffer(5, 3, {.color_attachments = 2});
    framebuffer.clear_color(glm::vec4(0.25f), 0);
    framebuffer.clear_color(glm::vec4(0.5f), 1);
    PipelineState state;
    state.blend.enabled = true;
    state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
    state.blend.src_alpha = state.blend.dst_alpha = BlendFactor::One;
    state.color_mask = {true, true, false, true};
    draw_positions<TwoOutputShader>(renderer, framebuffer, full_screen_quad(), state, uniforms);
    EXPECT_EQ(count_pixels(framebuffer, glm::vec4(1.25f, 0.25f, 0.25f, 1.25f), 0), 15u);
    EXPECT_EQ(count_pixels(framebuffer, glm::vec4(0.5f, 1.5f, 0.5f, 1.5f), 1), 15u);
  }
}

// ---- Discard and gl_FragDepth ----

TEST(FragmentOps, DiscardedFragmentsLeaveThePixelUntouched) {
  const uint32_t width = 7, height = 5;
  uint64_t odd = 0;
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) odd += (x + y) % 2;
  ASSERT_EQ(odd, 17u);  // 35 pixels, 18 even and 17 odd

  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(width, height);
  framebuffer.clear_color(kBlue);
  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::Less;
  const DrawStatistics stats = draw_positions<CheckerDiscardShader>(
      renderer, framebuffer, full_screen_quad(0.0f), state, {kRed});
  EXPECT_EQ(stats.fragment_shader_invocations, uint64_t(width * height));
  EXPECT_EQ(stats.discarded_fragments, odd);
  EXPECT_EQ(stats.samples_passed, width * height - odd);
  // A discarding shader turns early depth testing off.
  EXPECT_EQ(stats.early_depth_rejects, 0u);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      const bool kept = (x + y) % 2 == 0;
      EXPECT_EQ(framebuffer.color(x, y), kept ? kRed : kBlue) << x << "," << y;
      EXPECT_EQ(framebuffer.depth(x, y), kept ? 0.5f : 1.0f) << x << "," << y;
    }

  // A second, farther layer without discard: the test now runs early; it fails exactly on
  // the kept pixels (depth 0.5 < 0.75) and passes on the discarded ones (1.0).
  const DrawStatistics second =
      draw_constant(renderer, framebuffer, full_screen_quad(0.5f), state, kGreen);
  EXPECT_EQ(second.early_depth_rejects, width * height - odd);
  EXPECT_EQ(second.samples_passed, odd);
  EXPECT_EQ(second.discarded_fragments, 0u);
  EXPECT_EQ(count_pixels(framebuffer, kGreen), odd);
  EXPECT_EQ(count_pixels(framebuffer, kRed), width * height - odd);
}

TEST(FragmentOps, FragDepthReplacesTheGeometrysDepthAndIsTestedLate) {
  const uint32_t width = 8, height = 2;
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(width, height);
  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::Always;
  // The geometry sits at 0.9; the shader writes 0.25 + x / 16 (exact in float).
  const DrawStatistics first = draw_positions<FragDepthShader>(
      renderer, framebuffer, full_screen_quad(0.8f), state, {0.25f, 0.0625f, kRed});
  EXPECT_EQ(first.samples_passed, width * height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x)
      EXPECT_EQ(framebuffer.depth(x, y), 0.25f + 0.0625f * float(x)) << x << "," << y;

  // Now gl_FragDepth = 0.5 with GL_LESS, from geometry at 0 that would pass everywhere:
  // only columns whose stored depth exceeds 0.5 (x >= 5) pass, and the rejection is late.
  state.depth.func = CompareFunc::Less;
  const DrawStatistics second = draw_positions<FragDepthShader>(
      renderer, framebuffer, full_screen_quad(-1.0f), state, {0.5f, 0.0f, kGreen});
  EXPECT_EQ(second.early_depth_rejects, 0u);
  EXPECT_EQ(second.late_depth_rejects, 5u * height);
  EXPECT_EQ(second.samples_passed, 3u * height);
  EXPECT_EQ(second.fragment_shader_invocations, uint64_t(width * height));
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      EXPECT_EQ(framebuffer.color(x, y), x >= 5 ? kGreen : kRed) << x << "," << y;
      EXPECT_EQ(framebuffer.depth(x, y), x >= 5 ? 0.5f : 0.25f + 0.0625f * float(x))
          << x << "," << y;
    }
}

TEST(FragmentOps, FragDepthIsClampedToTheDepthRange) {
  // As Vulkan states it (and llvmpipe does): the fragment's depth is clamped to
  // [min(n, f), max(n, f)] before the test.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(4, 1);
  PipelineState state;
  state.depth.test = true;
  state.depth.func = CompareFunc::Always;
  state.depth_range = {0.75f, 0.25f};
  draw_positions<FragDepthShader>(renderer, framebuffer, full_screen_quad(), state,
                                  {-0.25f, 0.5f, kRed});  // -0.25, 0.25, 0.75, 1.25
  EXPECT_EQ(framebuffer.depth(0, 0), 0.25f);
  EXPECT_EQ(framebuffer.depth(1, 0), 0.25f);
  EXPECT_EQ(framebuffer.depth(2, 0), 0.75f);
  EXPECT_EQ(framebuffer.depth(3, 0), 0.75f);
}

TEST(FragmentOps, EarlyDepthRejectsFrontToBackNotBackToFront) {
  // Three full-screen layers in one draw with GL_LESS. Front to back, layers 2 and 3 fail
  // before shading; back to front, every layer passes. A full-screen NxN quad shades 2N
  // helper lanes (the diagonal quads: 1 helper for the lower triangle, 3 for the upper).
  const uint32_t size = 8;
  const float near_to_far[3] = {-0.6f, -0.2f, 0.2f};
  for (bool front_to_back : {true, false}) {
    std::vector<glm::vec4> scene;
    for (int layer = 0; layer < 3; ++layer)
      append(scene, full_screen_quad(near_to_far[front_to_back ? layer : 2 - layer]));
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(size, size);
    PipelineState state;
    state.depth.test = true;
    state.depth.func = CompareFunc::Less;
    const DrawStatistics stats = draw_constant(renderer, framebuffer, scene, state, kRed);
    const uint64_t pixels = size * size;
    if (front_to_back) {
      EXPECT_EQ(stats.early_depth_rejects, 2 * pixels);
      EXPECT_EQ(stats.fragment_shader_invocations, pixels);
      EXPECT_EQ(stats.samples_passed, pixels);
      EXPECT_EQ(stats.helper_invocations, 2u * size);
    } else {
      EXPECT_EQ(stats.early_depth_rejects, 0u);
      EXPECT_EQ(stats.fragment_shader_invocations, 3 * pixels);
      EXPECT_EQ(stats.samples_passed, 3 * pixels);
      EXPECT_EQ(stats.helper_invocations, 3 * 2u * size);
    }
    EXPECT_EQ(stats.late_depth_rejects, 0u);
    // Either way the nearest layer's depth is left: z_ndc -0.6 -> 0.2.
    for (uint32_t y = 0; y < size; ++y)
      for (uint32_t x = 0; x < size; ++x) EXPECT_NEAR(framebuffer.depth(x, y), 0.2, 1e-6);
  }
}

// ---- Framebuffer sizes ----

TEST(FragmentOps, OneByOneFramebuffer) {
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(1, 1);
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, full_screen_quad());
  EXPECT_EQ(framebuffer.color(0, 0).r, 1.0f);
  EXPECT_EQ(stats.fragment_shader_invocations, 1u);
  EXPECT_EQ(stats.helper_invocations, 3u);  // the quad's other three lanes lie outside
  // A triangle that misses the only sample (0.5, 0.5): window (0,0), (0.4,0), (0,0.4).
  Framebuffer empty(1, 1);
  const DrawStatistics none = testing::draw_counting(
      renderer, empty,
      {clip_from_window(0, 0, 0.5, 1, 1, 1), clip_from_window(0.4, 0, 0.5, 1, 1, 1),
       clip_from_window(0, 0.4, 0.5, 1, 1, 1)});
  EXPECT_EQ(empty.color(0, 0).r, 0.0f);
  EXPECT_EQ(none.fragment_shader_invocations, 0u);
}

TEST(FragmentOps, OddSizedFramebuffersAreCoveredExactlyOnce) {
  for (const auto& [width, height] : {std::pair{3u, 5u}, std::pair{5u, 3u}, std::pair{1u, 7u},
                                      std::pair{9u, 1u}, std::pair{67u, 65u}}) {
    for (uint32_t tile : {8u, 64u}) {
      Renderer renderer({.threads = 1, .tile_size = tile});
      Framebuffer framebuffer(width, height);
      const DrawStatistics stats =
          testing::draw_counting(renderer, framebuffer, full_screen_quad());
      for (uint32_t y = 0; y < height; ++y)
        for (uint32_t x = 0; x < width; ++x)
          ASSERT_EQ(framebuffer.color(x, y).r, 1.0f)
              << width << "x" << height << " at " << x << "," << y;
      EXPECT_EQ(stats.fragment_shader_invocations, uint64_t(width) * height);
    }
  }
}

TEST(FragmentOps, WidestFramebufferDrawsAtItsFarEnd) {
  // 16384 x 8, GL_MAX_FRAMEBUFFER_WIDTH. Triangle (16376,0), (16384,0), (16384,8) covers
  // the last 8 columns where local x >= y: 8 + 7 + ... + 1 = 36 pixels.
  const uint32_t width = kMaxFramebufferSize, height = 8;
  Renderer renderer({.threads = 1});
  {
    Framebuffer framebuffer(width, height);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer,
                               {clip_from_window(16376, 0, 0.5, 1, width, height),
                                clip_from_window(16384, 0, 0.5, 1, width, height),
                                clip_from_window(16384, 8, 0.5, 1, width, height)});
    EXPECT_EQ(stats.fragment_shader_invocations, 36u);
    EXPECT_EQ(stats.tiles_touched, 1u);
    uint64_t lit = 0;
    for (uint32_t y = 0; y < height; ++y)
      for (uint32_t x = 0; x < width; ++x) {
        const bool inside = x >= 16376 && x - 16376 >= y;
        lit += framebuffer.color(x, y).r == 1.0f;
        if (inside) {
          EXPECT_EQ(framebuffer.color(x, y).r, 1.0f) << x << "," << y;
        }
      }
    EXPECT_EQ(lit, 36u);
  }
  {
    // A sliver across the whole width, (0,0), (16384,0), (16384,8): row j holds columns
    // from 2048 j + 1024 on (the hypotenuse x = 2048 y never passes a pixel centre), so
    // 15360 - 2048 j pixels: 65536 in all, half the framebuffer.
    Framebuffer framebuffer(width, height);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer,
                               {clip_from_window(0, 0, 0.5, 1, width, height),
                                clip_from_window(16384, 0, 0.5, 1, width, height),
                                clip_from_window(16384, 8, 0.5, 1, width, height)});
    EXPECT_EQ(stats.fragment_shader_invocations, 65536u);
    for (uint32_t y = 0; y < height; ++y) {
      uint32_t row = 0;
      for (uint32_t x = 0; x < width; ++x) {
        const bool inside = x >= 2048 * y + 1024;
        ASSERT_EQ(framebuffer.color(x, y).r, inside ? 1.0f : 0.0f) << x << "," << y;
        row += inside;
      }
      EXPECT_EQ(row, 15360u - 2048u * y);
    }
  }
}

// ---- Denormals ----

// Products of two uniforms, each below FLT_MIN: a flat varying from the vertex stage, the
// same product in the fragment stage, and a denormal uniform scaled up to a normal float
// (1e-10 with IEEE denormals; 0 where denormal inputs read as 0).
struct DenormalShader {
  struct Uniforms {
    float small = 1e-20f;     // small * small = 1e-40 is below FLT_MIN (1.2e-38)
    float denormal = 1e-40f;  // itself below FLT_MIN
  };
  static constexpr std::array<Varying, 1> varyings{{{"product", 1, Qualifier::Flat}}};
  static void vertex(const VertexAttributes& in, const Uniforms& uniforms, VertexOutput<1>& out) {
    out.position = in[0];
    out.varyings[0] = uniforms.small * uniforms.small;
  }
  static void fragment(const Fragment<1>& in, const Uniforms& uniforms, FragmentOutput& out) {
    out.color[0] =
        glm::vec4(in.varying(0), uniforms.small * uniforms.small, uniforms.denormal * 1e30f, 1.0f);
  }
};

TEST(FragmentOps, DenormalsAreFlushedToZeroInEveryStageAsLlvmpipeDoes) {
  // llvmpipe's rasterizer threads and its draw module set flush-to-zero and
  // denormals-are-zero; so does every stage here, on every thread count. The screen is
  // 40 x 40 cells of two triangles (9600 vertices: several vertex tasks) on 8-pixel tiles
  // (25 tiles), so that on 2 threads both threads shade vertices and fragments.
  DenormalShader::Uniforms uniforms;
  // The same arithmetic on this thread, with IEEE denormals: what the draw would give
  // without the flush, so the test sees the difference.
  const volatile float small = uniforms.small, denormal = uniforms.denormal;
  ASSERT_EQ(std::fpclassify(small * small), FP_SUBNORMAL);
  ASSERT_EQ(std::fpclassify(denormal * 1e30f), FP_NORMAL);
#if defined(__SSE_MATH__)
  constexpr uint32_t kSize = 40;
  std::vector<glm::vec4> cells;
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < kSize; ++x)
      append(cells, window_rect(x, y, x + 1, y + 1, 0.5, kSize, kSize));
  for (uint32_t threads : {1u, 2u}) {
    Renderer renderer({.threads = threads, .tile_size = 8});
    Framebuffer framebuffer(kSize, kSize);
    framebuffer.clear_color(glm::vec4(7.0f));
    draw_positions<DenormalShader>(renderer, framebuffer, cells, PipelineState{}, uniforms);
    for (uint32_t y = 0; y < kSize; ++y)
      for (uint32_t x = 0; x < kSize; ++x)
        ASSERT_EQ(framebuffer.color(x, y), glm::vec4(0.0f, 0.0f, 0.0f, 1.0f))
            << "pixel (" << x << ", " << y << "), " << threads << " threads";
  }
  // The calling thread computes with IEEE denormals again after the draws.
  EXPECT_EQ(std::fpclassify(small * small), FP_SUBNORMAL);
#else
  GTEST_SKIP() << "the pipeline's floating-point mode is SSE's";
#endif
}

}  // namespace
}  // namespace shadelab
