// Bad input never crashes: it either throws shadelab::Error with a message naming the draw
// and the offending index or value, or is a documented, counted drop (non-finite
// positions, vertices behind the eye, coordinates far past the guard band), with the rest
// of the draw still drawn. Exceptions thrown by a user's shader propagate, and the
// Renderer draws correctly afterwards.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.h"

namespace shadelab {
namespace {

using testing::clip_from_window;
using testing::error_message;
using testing::flatten;
using ::testing::HasSubstr;

std::vector<glm::vec4> full_screen_quad() {
  return {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
}

// The window rectangle [x0, x1] x [y0, y1] as two counter-clockwise triangles: exactly the
// pixels x0 <= x < x1, y0 <= y < y1 for integer bounds.
std::vector<glm::vec4> window_rect(double x0, double y0, double x1, double y1, uint32_t width,
                                   uint32_t height) {
  auto p = [&](double x, double y) { return clip_from_window(x, y, 0.5, 1.0, width, height); };
  return {p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y0), p(x1, y1), p(x0, y1)};
}

// Every pixel's red channel equals expected(x, y) (draw_counting counts hits in red).
template <class Expected>
void expect_red(const Framebuffer& framebuffer, Expected expected, const std::string& label) {
  for (uint32_t y = 0; y < framebuffer.height(); ++y)
    for (uint32_t x = 0; x < framebuffer.width(); ++x)
      ASSERT_EQ(framebuffer.color(x, y).r, expected(x, y)) << label << " at " << x << "," << y;
}

// Draws `positions` with one vertex attribute of 4 components, optionally indexed.
DrawStatistics draw_input(Renderer& renderer, Framebuffer& framebuffer, const DrawInput& input,
                          const PipelineState& state = {}) {
  return renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
}

// ---- Counted drops ----

TEST(BadInput, NonFinitePositionsAreDroppedAndCountedTheRestDrawn) {
  // 12x4 in three 4-column rectangles; the middle rectangle's two triangles each get one
  // bad coordinate. Every component of each vertex takes NaN, +inf and -inf in turn.
  const uint32_t width = 12, height = 4;
  const float bad_values[] = {std::numeric_limits<float>::quiet_NaN(),
                              std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity()};
  Renderer renderer({.threads = 1});
  for (float bad : bad_values) {
    for (int vertex = 0; vertex < 3; ++vertex) {
      for (int component = 0; component < 4; ++component) {
        std::vector<glm::vec4> scene;
        for (int band = 0; band < 3; ++band) {
          const auto rect = window_rect(4 * band, 0, 4 * band + 4, height, width, height);
          scene.insert(scene.end(), rect.begin(), rect.end());
        }
        scene[6 + vertex][component] = bad;  // middle band, first triangle
        scene[9 + vertex][component] = bad;  // middle band, second triangle
        Framebuffer framebuffer(width, height);
        const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, scene);
        const std::string label = "value " + std::to_string(bad) + " vertex " +
                                  std::to_string(vertex) + " component " +
                                  std::to_string(component);
        EXPECT_EQ(stats.nonfinite_primitives, 2u) << label;
        EXPECT_EQ(stats.clipping_input_primitives, 4u) << label;
        EXPECT_EQ(stats.rasterized_primitives, 4u) << label;
        EXPECT_EQ(stats.samples_passed, 32u) << label;
        expect_red(
            framebuffer, [](uint32_t x, uint32_t) { return x / 4 == 1 ? 0.0f : 1.0f; }, label);
      }
    }
  }
}

TEST(BadInput, VertexWithNegativeWIsClippedToTheVisibleWedge) {
  // (-1,-1,0,1), (1,-1,0,1), (0,2,0,-1): with z = 0 the view volume keeps w >= 0. Writing
  // a point as a v0 + b v1 + c v2 (s = a + b, u = c / s < 1), it projects to
  // y = (2u - 1) / (1 - u), |x| <= 1 / (1 - u) = y + 2: the wedge y >= -1, |x| <= y + 2,
  // which contains the whole viewport. So GL covers every pixel, exactly once.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(16, 16);
  const DrawStatistics stats =
      testing::draw_counting(renderer, framebuffer, {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 2, 0, -1}});
  EXPECT_EQ(stats.clipped_primitives, 1u);
  EXPECT_EQ(stats.nonfinite_primitives, 0u);
  EXPECT_EQ(stats.samples_passed, 256u);
  expect_red(
      framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, "negative w");
}

TEST(BadInput, VertexAtInfinityIsClippedToTheVisibleStrip) {
  // (0,1,0,0) is the point at infinity in +y: the triangle with (-1,-1) and (1,-1)
  // projects to the strip |x| <= 1, y >= -1, again the whole viewport.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(16, 16);
  const DrawStatistics stats =
      testing::draw_counting(renderer, framebuffer, {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 1, 0, 0}});
  EXPECT_EQ(stats.clipped_primitives, 1u);
  EXPECT_EQ(stats.samples_passed, 256u);
  expect_red(
      framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, "w = 0");
}

TEST(BadInput, TrianglesWhollyBehindTheEyeDrawNothing) {
  // Every point of the first triangle has w = -1, so none is in the view volume. Its
  // vertices are chosen so that no single clip plane has all three outside it (v0 fails
  // far, left and bottom; v1 near, right and top), which makes the clipper do the work.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(16, 16);
  const DrawStatistics stats =
      testing::draw_counting(renderer, framebuffer,
                             {{-1e6f, -1e6f, 2, -1},
                              {1e6f, 1e6f, -2, -1},
                              {0, 0, 0, -1},
                              // The zero vector lies on every clip plane but is not a point: setup
                              // cannot divide by its w, and drops the triangle as degenerate.
                              {-1, -1, 0, 1},
                              {1, -1, 0, 1},
                              {0, 0, 0, 0}});
  EXPECT_EQ(stats.clipped_primitives, 1u);
  EXPECT_EQ(stats.rasterized_primitives, 0u);
  EXPECT_EQ(stats.degenerate_primitives, 1u);
  EXPECT_EQ(stats.samples_passed, 0u);
  expect_red(
      framebuffer, [](uint32_t, uint32_t) { return 0.0f; }, "behind the eye");
  EXPECT_EQ(stats.clipping_output_primitives,
            stats.degenerate_primitives + stats.culled_primitives +
                stats.outside_viewport_primitives + stats.between_pixel_centers_primitives +
                stats.outside_scissor_primitives);
}

TEST(BadInput, ScreenCoveringTriangleWithVerticesAt1e30CoversTheScreen) {
  // A triangle whose vertices lie at +-1e30 around the screen: its edges are ~1e30 away
  // from every pixel, so the exact answer is the whole screen, and float clipping can
  // reach it (the guard-band square is the exact clipped polygon).
  Renderer renderer({.threads = 1});
  const uint32_t size = 16;
  Framebuffer framebuffer(size, size);
  const DrawStatistics stats = testing::draw_counting(
      renderer, framebuffer, {{-1e30f, -1e30f, 0, 1}, {1e30f, -1e30f, 0, 1}, {0, 1e30f, 0, 1}});
  EXPECT_EQ(stats.clipped_primitives, 1u);
  EXPECT_EQ(stats.samples_passed, size * size);
  expect_red(
      framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, "1e30");
}

TEST(BadInput, CoordinatesFarBeyondTheGuardBandAreClipped) {
  Renderer renderer({.threads = 1});
  const uint32_t size = 16;
  {
    // One vertex at x = 1e30: the edge from (-1, 1) to it is y = 1 minus ~1e-30, above
    // every pixel centre, so the screen is covered.
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer, {{-1, -1, 0, 1}, {1e30f, -1, 0, 1}, {-1, 1, 0, 1}});
    EXPECT_EQ(stats.samples_passed, size * size);
    expect_red(
        framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, "x 1e30");
  }
  {
    // w = 1e30 puts (0, 0, 0, 1e30) at the NDC origin: the triangle (-1,-1), (1,-1), (0,0),
    // window (0,0), (16,0), (8,8): row y holds the columns with x >= y (the left edge x = y
    // is inclusive) and x + 0.5 < 16 - (y + 0.5), i.e. x + y <= 14 (the right edge is
    // exclusive): 15 - 2y pixels, 64 in all.
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(
        renderer, framebuffer, {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 0, 0, 1e30f}});
    EXPECT_EQ(stats.clipped_primitives, 0u);
    EXPECT_EQ(stats.samples_passed, 64u);
    expect_red(
        framebuffer, [](uint32_t x, uint32_t y) { return x >= y && x + y <= 14 ? 1.0f : 0.0f; },
        "w 1e30");
  }
  {
    // z = +-1e30 at the apex: z <= w (or z >= -w) holds only for c <= 1e-30 in
    // a v0 + b v1 + c v2, a sliver along the bottom edge y_ndc = -1 that reaches no pixel
    // centre. Nothing is drawn.
    for (float z : {1e30f, -1e30f}) {
      Framebuffer framebuffer(size, size);
      const DrawStatistics stats = testing::draw_counting(
          renderer, framebuffer, {{-1, -1, 0, 1}, {3, -1, 0, 1}, {-1, 3, z, 1}});
      EXPECT_EQ(stats.clipped_primitives, 1u) << z;
      EXPECT_EQ(stats.nonfinite_primitives, 0u) << z;
      EXPECT_EQ(stats.samples_passed, 0u) << z;
      expect_red(
          framebuffer, [](uint32_t, uint32_t) { return 0.0f; }, "z 1e30");
    }
  }
}

TEST(BadInput, ScreenCoveringTriangleNearFloatMaxCoversTheScreen) {
  // +-3e38 is finite, but differences of two such coordinates overflow to infinity. A
  // screen-covering triangle must still cover the screen.
  Renderer renderer({.threads = 1});
  const uint32_t size = 16;
  Framebuffer framebuffer(size, size);
  const DrawStatistics stats = testing::draw_counting(
      renderer, framebuffer, {{-3e38f, -3e38f, 0, 1}, {3e38f, -3e38f, 0, 1}, {0, 3e38f, 0, 1}});
  EXPECT_EQ(stats.nonfinite_primitives, 0u);
  EXPECT_EQ(stats.samples_passed, size * size);
  expect_red(
      framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, "3e38");
}

// ---- Errors naming the draw ----

TEST(BadInput, OutOfRangeIndexNamesThePositionAndValue) {
  const std::vector<float> data =
      flatten({{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}});  // 4 vertices
  const VertexAttribute attribute{data, 4};
  {
    const std::vector<uint16_t> indices = {0, 1, 2, 2, 1, 7};
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(4, 4);
    DrawInput input;
    input.attributes = std::span(&attribute, 1);
    input.indices = std::span<const uint16_t>(indices);
    input.count = 6;
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("draw 0:"));
    EXPECT_THAT(message, HasSubstr("position 5 holds vertex index 7,"));
    EXPECT_THAT(message, HasSubstr("hold 4 vertices"));
    // Nothing was drawn, and the next draw on the renderer is draw 1 and works.
    EXPECT_EQ(framebuffer.color(1, 1).r, 0.0f);
    input.count = 3;
    const DrawStatistics stats = draw_input(renderer, framebuffer, input);
    EXPECT_EQ(stats.vertex_shader_invocations, 3u);
    input.count = 6;
    EXPECT_THAT(error_message([&] { draw_input(renderer, framebuffer, input); }),
                HasSubstr("draw 2:"));
  }
  {
    // u32, with the draw starting at index 3: the position is the one in the index buffer.
    const std::vector<uint32_t> indices = {0, 1, 2, 0, 2, 0xFFFFFFFFu};
    Renderer renderer({.threads = 2});
    Framebuffer framebuffer(4, 4);
    DrawInput input;
    input.attributes = std::span(&attribute, 1);
    input.indices = std::span<const uint32_t>(indices);
    input.first = 3;
    input.count = 3;
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("draw 0:"));
    EXPECT_THAT(message, HasSubstr("position 5 holds vertex index 4294967295,"));
  }
  {
    // Many indices (several marking tasks on two threads): the first bad one is named.
    std::vector<uint32_t> indices(100000, 1);
    indices[70001] = 4;
    indices[90000] = 9;
    Renderer renderer({.threads = 2});
    Framebuffer framebuffer(4, 4);
    DrawInput input;
    input.attributes = std::span(&attribute, 1);
    input.indices = std::span<const uint32_t>(indices);
    input.count = 99999;
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("position 70001 holds vertex index 4,"));
  }
}

TEST(BadInput, AttributeShapesAreValidated) {
  const std::vector<float> sixteen(16, 0.0f);
  const std::vector<float> twelve(12, 0.0f);
  const std::vector<float> ten(10, 0.0f);
  Framebuffer framebuffer(4, 4);
  auto message_for = [&](std::vector<VertexAttribute> attributes, uint32_t count) {
    Renderer renderer({.threads = 1});
    DrawInput input;
    input.attributes = attributes;
    input.count = count;
    return error_message([&] { draw_input(renderer, framebuffer, input); });
  };
  {
    // Attribute 1 holds 3 vertices, attribute 0 holds 4.
    const std::string message = message_for({{sixteen, 4}, {twelve, 4}}, 3);
    EXPECT_THAT(message, HasSubstr("draw 0:"));
    EXPECT_THAT(message, HasSubstr("attribute 1 holds 3 vertices"));
    EXPECT_THAT(message, HasSubstr("attribute 0 holds 4"));
  }
  for (uint32_t components : {0u, 5u}) {
    const std::string message = message_for({{sixteen, 4}, {sixteen, components}}, 3);
    EXPECT_THAT(message,
                HasSubstr("attribute 1 has " + std::to_string(components) + " components"));
  }
  {
    const std::string message = message_for({{ten, 4}}, 1);
    EXPECT_THAT(message, HasSubstr("attribute 0 holds 10 floats"));
    EXPECT_THAT(message, HasSubstr("4-component"));
  }
  {
    std::vector<VertexAttribute> many(kMaxVertexAttributes + 1, VertexAttribute{sixteen, 4});
    EXPECT_THAT(message_for(many, 3), HasSubstr("17 vertex attributes"));
  }
}

TEST(BadInput, DrawRangesBeyondTheBuffersAreErrors) {
  const std::vector<float> data(16, 0.0f);  // 4 vertices
  const VertexAttribute attribute{data, 4};
  Framebuffer framebuffer(4, 4);
  Renderer renderer({.threads = 1});
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.first = 2;
  input.count = 3;
  {
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("draw 0:"));
    EXPECT_THAT(message, HasSubstr("vertices 2 to 5"));
    EXPECT_THAT(message, HasSubstr("hold 4"));
  }
  {
    // first + count past 2^32 must not wrap around.
    input.first = 0xFFFFFFFFu;
    input.count = 3;
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("vertices 4294967295 to 4294967298"));
  }
  {
    const std::vector<uint16_t> indices = {0, 1, 2, 0, 2, 3};
    input.indices = std::span<const uint16_t>(indices);
    input.first = 3;
    input.count = 6;
    const std::string message = error_message([&] { draw_input(renderer, framebuffer, input); });
    EXPECT_THAT(message, HasSubstr("draw 2:"));
    EXPECT_THAT(message, HasSubstr("indices 3 to 9"));
    EXPECT_THAT(message, HasSubstr("index buffer holds 6"));
  }
  {
    // Draws without attributes bound gl_VertexID instead.
    DrawInput attributeless;
    attributeless.count = kMaxAttributelessVertices + 1;
    const std::string message =
        error_message([&] { draw_input(renderer, framebuffer, attributeless); });
    EXPECT_THAT(message, HasSubstr("draws without per-vertex attributes allow 16777216"));
  }
}

TEST(BadInput, FramebufferSizesAndAttachmentsAreValidated) {
  EXPECT_THAT(error_message([] { Framebuffer(0, 10); }), HasSubstr("0x10"));
  EXPECT_THAT(error_message([] { Framebuffer(10, 0); }), HasSubstr("10x0"));
  EXPECT_THAT(error_message([] { Framebuffer(16385, 1); }), HasSubstr("16385x1"));
  EXPECT_THAT(error_message([] { Framebuffer(1, 16385); }), HasSubstr("1x16385"));
  EXPECT_THAT(error_message([] { Framebuffer(4, 4, {.color_attachments = 5}); }),
              HasSubstr("5 colour attachments"));
  // The limits themselves are fine.
  EXPECT_NO_THROW(Framebuffer(16384, 1));
  EXPECT_NO_THROW(Framebuffer(1, 16384));
  EXPECT_NO_THROW(Framebuffer(2, 2, {.color_attachments = 4}));
  EXPECT_NO_THROW(Framebuffer(2, 2, {.color_attachments = 0}));
}

TEST(BadInput, TileSizesAreValidated) {
  for (uint32_t tile : {0u, 7u, 6u, 9u, 1025u, 2000u}) {
    const std::string message =
        error_message([&] { Renderer renderer({.threads = 1, .tile_size = tile}); });
    EXPECT_THAT(message, HasSubstr("tile size " + std::to_string(tile)));
  }
  for (uint32_t tile : {8u, 10u, 1024u})
    EXPECT_NO_THROW(Renderer({.threads = 1, .tile_size = tile}));
}

TEST(BadInput, ViewportScissorAndDepthRangeAreValidated) {
  const std::vector<float> data = flatten(full_screen_quad());
  const VertexAttribute attribute{data, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 6;
  Framebuffer framebuffer(8, 8);
  auto message_for = [&](const PipelineState& state) {
    Renderer renderer({.threads = 1});
    return error_message([&] { draw_input(renderer, framebuffer, input, state); });
  };
  {
    PipelineState state;
    state.viewport = {0, 0, 16385, 16};
    const std::string message = message_for(state);
    EXPECT_THAT(message, HasSubstr("draw 0:"));
    EXPECT_THAT(message, HasSubstr("viewport size 16385x16"));
  }
  {
    PipelineState state;
    state.viewport = {0, 0, 8, -1};
    EXPECT_THAT(message_for(state), HasSubstr("viewport size 8x-1"));
  }
  {
    PipelineState state;
    state.viewport = {40000, 0, 8, 8};
    EXPECT_THAT(message_for(state), HasSubstr("viewport offset (40000, 0)"));
  }
  {
    PipelineState state;
    state.scissor = ScissorRect{0, 0, -2, 4};
    EXPECT_THAT(message_for(state), HasSubstr("scissor size -2x4"));
  }
  {
    PipelineState state;
    state.depth_range = {0.0f, std::numeric_limits<float>::quiet_NaN()};
    EXPECT_THAT(message_for(state), HasSubstr("depth range value nan"));
  }
  {
    // The largest offsets and sizes are accepted (and draw nothing out there).
    Renderer renderer({.threads = 1});
    PipelineState state;
    state.viewport = {32767, -32768, 16384, 16384};
    const DrawStatistics stats = draw_input(renderer, framebuffer, input, state);
    EXPECT_EQ(stats.samples_passed, 0u);
  }
}

TEST(BadInput, QualifierOverrideNamingAMissingVaryingIsAnError) {
  // VertexColorShader declares one varying (index 0).
  const std::vector<float> positions = flatten(full_screen_quad());
  const std::vector<float> colors(24, 1.0f);
  const std::array attributes{VertexAttribute{positions, 4}, VertexAttribute{colors, 4}};
  DrawInput input;
  input.attributes = attributes;
  input.count = 6;
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(4, 4);
  PipelineState state;
  state.qualifier_overrides = {{1, Qualifier::Flat}};
  const std::string message = error_message(
      [&] { renderer.draw<shaders::VertexColorShader>(framebuffer, state, input, {}); });
  EXPECT_THAT(message, HasSubstr("draw 0:"));
  EXPECT_THAT(message, HasSubstr("names varying 1"));
  EXPECT_THAT(message, HasSubstr("declares 1 varyings"));
  // Index 0 is fine.
  state.qualifier_overrides = {{0, Qualifier::Flat}};
  EXPECT_NO_THROW(renderer.draw<shaders::VertexColorShader>(framebuffer, state, input, {}));
}

// ---- Shaders the pipeline cannot run ----

// Declares `Outputs` colour outputs (GL_MAX_DRAW_BUFFERS here is kMaxColorAttachments).
template <uint32_t Outputs>
struct ManyOutputShader {
  struct Uniforms {};
  static constexpr std::array<Varying, 0> varyings{};
  static constexpr uint32_t color_outputs = Outputs;
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>&, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f);
  }
};

TEST(BadInput, ShaderWithMoreColorOutputsThanAttachmentsIsNotAShader) {
  // FragmentOutput::color and BatchOutput::color hold kMaxColorAttachments entries, and
  // the per-fragment path copies `color_outputs` of them: a fifth output would be read and
  // written past the arrays. Such a shader must be rejected when it is compiled, not
  // drawn (this test only inspects the concept; it never draws one).
  EXPECT_TRUE(Shader<ManyOutputShader<kMaxColorAttachments>>);
  EXPECT_FALSE(Shader<ManyOutputShader<kMaxColorAttachments + 1>>);
}

// A kernel handed over as data (a plugin's, a GLSL program's) is checked before it runs:
// each broken description is an error naming the problem, and the renderer draws a good
// kernel afterwards. Starts from ConstantColorShader's, which draws a full-screen quad white.
TEST(BadInput, BrokenKernelDescriptionsAreRefusedByName) {
  const std::vector<float> positions = flatten(full_screen_quad());
  const VertexAttribute attribute{positions, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 6;
  const shaders::ConstantColorShader::Uniforms uniforms;
  const ShaderKernel good = shader_kernel<shaders::ConstantColorShader>();
  static constexpr std::array one{Varying{"v", 1, Qualifier::Smooth}};
  static constexpr std::array unnamed{Varying{nullptr, 1, Qualifier::Smooth}};
  static constexpr std::array five{Varying{"wide", 5, Qualifier::Smooth}};
  static constexpr std::array odd{Varying{"odd", 1, Qualifier(7)}};
  struct Case {
    std::function<void(ShaderKernel&)> break_it;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](ShaderKernel& k) { k.abi_version = kKernelAbiVersion + 1; },
       "the shader's kernel is of ABI " + std::to_string(kKernelAbiVersion + 1)},
      {[](ShaderKernel& k) { k.shade_fragments = nullptr; }, "has no vertex or no fragment entry"},
      {[](ShaderKernel& k) { k.varying_count = 3; }, "declares 3 varyings but lists none"},
      // Refused before the list (of one) is read: under AddressSanitizer, reading 1000 would
      // fail the test.
      {[](ShaderKernel& k) { k.varyings = one.data(), k.varying_count = 1000; },
       "declares 1000 varyings; at most 64 components"},
      {[](ShaderKernel& k) { k.varyings = one.data(), k.varying_count = 1; },
       "the shader's varyings hold 1 components but its kernel says 0"},
      {[](ShaderKernel& k) { k.varyings = unnamed.data(), k.varying_count = 1; },
       "varying 0 has no name"},
      {[](ShaderKernel& k) { k.varyings = five.data(), k.varying_count = 1, k.components = 5; },
       "varying 0 (wide) has 5 components; a varying has 1 to 4"},
      {[](ShaderKernel& k) { k.varyings = odd.data(), k.varying_count = 1, k.components = 1; },
       "varying 0 (odd) has qualifier 7"},
      {[](ShaderKernel& k) { k.color_outputs = kMaxColorAttachments + 1; },
       "colour outputs; 1 to " + std::to_string(kMaxColorAttachments)},
      {[](ShaderKernel& k) { k.uniforms_size = 4; },
       "the shader reads 4 bytes of uniforms but the draw passes " +
           std::to_string(sizeof(uniforms))},
  };
  Renderer renderer({.threads = 2});
  Framebuffer framebuffer(8, 8);
  for (const Case& c : cases) {
    ShaderKernel kernel = good;
    c.break_it(kernel);
    const std::string message = error_message([&] {
      renderer.draw(framebuffer, PipelineState{}, input, kernel, UniformBlock::of(uniforms));
    });
    EXPECT_THAT(message, HasSubstr(c.expected));
    EXPECT_THAT(message, ::testing::StartsWith("draw "));
  }
  // Too many components in all: 17 varyings of 4 are 68 > kMaxVaryingComponents.
  static constexpr auto many = [] {
    std::array<Varying, 17> list{};
    for (Varying& varying : list) varying = {"v", 4, Qualifier::Smooth};
    return list;
  }();
  ShaderKernel wide = good;
  wide.varyings = many.data();
  wide.varying_count = uint32_t(many.size());
  wide.components = 68;
  EXPECT_THAT(error_message([&] {
                renderer.draw(framebuffer, PipelineState{}, input, wide,
                              UniformBlock::of(uniforms));
              }),
              HasSubstr("68 components; at most 64 (GL_MAX_VERTEX_OUTPUT_COMPONENTS)"));
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f)});
  renderer.draw(framebuffer, PipelineState{}, input, good, UniformBlock::of(uniforms));
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 8; ++x) EXPECT_EQ(framebuffer.color(x, y), glm::vec4(1.0f));
}

// ---- Exceptions from user shaders ----

struct ShaderFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws from vertex() at one vertex id, or from fragment() at one pixel.
struct ThrowingShader {
  struct Uniforms {
    int64_t throw_at_vertex = -1;
    int32_t throw_at_x = -1, throw_at_y = -1;
  };
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms& uniforms, VertexOutput<0>& out) {
    if (int64_t(in.vertex_id()) == uniforms.throw_at_vertex)
      throw ShaderFailure("vertex shader failed");
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms& uniforms, FragmentOutput& out) {
    if (!in.helper_invocation() && int32_t(in.frag_coord().x) == uniforms.throw_at_x &&
        int32_t(in.frag_coord().y) == uniforms.throw_at_y)
      throw ShaderFailure("fragment shader failed");
    out.color[0] = glm::vec4(1.0f);
  }
};

TEST(BadInput, ShaderExceptionsPropagateAndTheRendererRecovers) {
  // Two threads, with work split over several tasks so that the throw happens on a pool
  // thread: 6144 vertices (3 vertex tasks of 2048), a 128x128 target (4 tiles of 64).
  Renderer renderer({.threads = 2, .tile_size = 64});
  ASSERT_EQ(renderer.threads(), 2u);
  const uint32_t size = 128;

  std::vector<glm::vec4> many(6144, glm::vec4(0, 0, 0, 1));
  const auto quad = full_screen_quad();
  std::copy(quad.begin(), quad.end(), many.begin());
  const std::vector<float> many_data = flatten(many);
  const VertexAttribute many_attribute{many_data, 4};
  DrawInput many_input;
  many_input.attributes = std::span(&many_attribute, 1);
  many_input.count = uint32_t(many.size());

  auto check_recovered = [&](const char* after) {
    Framebuffer framebuffer(size, size);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, full_screen_quad());
    EXPECT_EQ(stats.fragment_shader_invocations, size * size) << after;
    EXPECT_EQ(stats.vertex_shader_invocations, 6u) << after;
    expect_red(
        framebuffer, [](uint32_t, uint32_t) { return 1.0f; }, after);
    // And the throwing shader itself, told not to throw, draws all of its vertices.
    Framebuffer again(size, size);
    const DrawStatistics full =
        renderer.draw<ThrowingShader>(again, PipelineState{}, many_input, {});
    EXPECT_EQ(full.vertex_shader_invocations, 6144u) << after;
    EXPECT_EQ(full.samples_passed, size * size) << after;
  };

  for (int64_t vertex : {int64_t(5000), int64_t(0), int64_t(6143)}) {
    Framebuffer framebuffer(size, size);
    ThrowingShader::Uniforms uniforms;
    uniforms.throw_at_vertex = vertex;
    EXPECT_THROW(renderer.draw<ThrowingShader>(framebuffer, PipelineState{}, many_input, uniforms),
                 ShaderFailure);
    check_recovered("vertex exception");
  }
  for (const auto& [x, y] : {std::pair{100, 100}, std::pair{3, 120}, std::pair{127, 0}}) {
    Framebuffer framebuffer(size, size);
    ThrowingShader::Uniforms uniforms;
    uniforms.throw_at_x = x;
    uniforms.throw_at_y = y;
    try {
      renderer.draw<ThrowingShader>(framebuffer, PipelineState{}, many_input, uniforms);
      ADD_FAILURE() << "no exception from the fragment shader at " << x << "," << y;
    } catch (const ShaderFailure& failure) {
      EXPECT_STREQ(failure.what(), "fragment shader failed");
    }
    check_recovered("fragment exception");
  }
}

}  // namespace
}  // namespace shadelab
