// Shading per sample and the multisample built-ins: the `sample` qualifier and minimum
// sample shading against double-precision values at the standard sample positions,
// gl_SampleID, gl_SamplePosition, gl_SampleMaskIn and gl_SampleMask by hand,
// interpolateAtSample, -Centroid and -Offset against the qualifiers and the exact
// positions, glSampleCoverage and alpha to coverage by hand counts, the traces, the scene
// words and the errors.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "shadelab/scene/scene_file.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::WindowDraw;

constexpr int kSize = 16;

// 4x sample positions, in pixels (Vulkan's standard table, as llvmpipe places them).
constexpr std::array<std::array<double, 2>, 4> kFour{
    {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}}};

// A triangle far larger than the framebuffer, w varying, so that smooth values are not
// linear in window space: every sample of every pixel covered.
const std::vector<std::array<double, 3>> kWhole{
    {-1.0, -1.0, 1.0}, {60.0, -1.0, 3.0}, {-1.0, 60.0, 2.0}};
// Its right edge at x = 2.5: pixel column 2 covers samples 0 and 2 (x 0.375 and 0.125).
const std::vector<std::array<double, 3>> kRightEdgeAt2_5{
    {2.5, -100.0, 1.0}, {2.5, 100.0, 1.0}, {-200.0, 0.0, 1.0}};

// Colour = (window x smooth at Q, window x smooth at the centre, window x and y
// noperspective at Q), Q the first varying's qualifier.
template <Qualifier Q>
struct TwoSiteShader {
  struct Uniforms {};
  static constexpr std::array varyings{
      Varying{"at_q", 1, Q}, Varying{"at_centre", 1, Qualifier::Smooth},
      Varying{"window_q", 2,
              Q == Qualifier::Sample ? Qualifier::NoPerspectiveSample : Qualifier::NoPerspective}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<4>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].x, in[1].x, in[1].y};
  }
  static void fragment(const Fragment<4>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), in.varying(1), in.varying(2), in.varying(3));
  }
};

Framebuffer draw_whole(const PipelineState& state, DrawStatistics* stats = nullptr,
                       uint32_t threads = 1, uint32_t tile_size = 64) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = threads, .tile_size = tile_size});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  const DrawStatistics drawn =
      renderer.draw<TwoSiteShader<Qualifier::Sample>>(framebuffer, state, draw.input, {});
  if (stats) *stats = drawn;
  return framebuffer;
}

TEST(SampleQualifier, InterpolatesAtEachSampleAndTheRestAtTheCentre) {
  DrawStatistics stats;
  const Framebuffer framebuffer = draw_whole(PipelineState{}, &stats);
  for (uint32_t y = 0; y < kSize; y += 3)
    for (uint32_t x = 0; x < kSize; x += 5)
      for (uint32_t s = 0; s < 4; ++s) {
        const double sx = x + kFour[s][0], sy = y + kFour[s][1];
        const glm::vec4 c = framebuffer.sample_color(x, y, s);
        EXPECT_NEAR(c.r, testing::perspective_window_x(kWhole, sx, sy), 2e-5 * (1 + sx))
            << x << ", " << y << " " << s;
        EXPECT_NEAR(c.g, testing::perspective_window_x(kWhole, x + 0.5, y + 0.5), 2e-5 * (1 + x))
            << x << ", " << y;
        EXPECT_NEAR(c.b, sx, 1e-4) << x << ", " << y << " sample " << s;
        EXPECT_NEAR(c.a, sy, 1e-4) << x << ", " << y << " sample " << s;
      }
  // One invocation per covered sample; quads are whole, so no helpers.
  EXPECT_EQ(stats.fragment_shader_invocations, uint64_t(kSize) * kSize * 4);
  EXPECT_EQ(stats.helper_invocations, 0u);
  EXPECT_EQ(stats.samples_passed, uint64_t(kSize) * kSize * 4);
}

TEST(SampleQualifier, SameForEveryThreadCountAndTileSize) {
  const Framebuffer reference = draw_whole(PipelineState{});
  for (const auto& [threads, tile] : {std::pair{2u, 8u}, std::pair{3u, 8u}, std::pair{2u, 16u}}) {
    const Framebuffer other = draw_whole(PipelineState{}, nullptr, threads, tile);
    for (size_t i = 0; i < size_t(kSize) * kSize * 4; ++i)
      ASSERT_EQ(reference.color_data()[i], other.color_data()[i]) << threads << ", " << tile;
  }
}

TEST(SampleQualifier, IsTheCentreInASingleSampleFramebuffer) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  const DrawStatistics stats =
      renderer.draw<TwoSiteShader<Qualifier::Sample>>(framebuffer, PipelineState{}, draw.input, {});
  EXPECT_EQ(stats.fragment_shader_invocations, uint64_t(kSize) * kSize);
  const glm::vec4 c = framebuffer.color(7, 9);
  EXPECT_EQ(c.r, c.g);
  EXPECT_NEAR(c.b, 7.5, 1e-4);
}

// Minimum sample shading: llvmpipe shades per sample once value x samples exceeds 1, with
// every varying at its sample; at or below 1, per pixel.
TEST(MinSampleShading, ShadesEverySampleOnceItAsksForMoreThanOne) {
  for (const float value : {0.25f, 0.3f, 0.5f, 1.0f}) {
    PipelineState state;
    state.multisample.min_sample_shading = value;
    WindowDraw draw(kWhole, kSize);
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(kSize, kSize, {.samples = 4});
    const DrawStatistics stats =
        renderer.draw<TwoSiteShader<Qualifier::Smooth>>(framebuffer, state, draw.input, {});
    const bool per_sample = value * 4 > 1;
    EXPECT_EQ(stats.fragment_shader_invocations, uint64_t(kSize) * kSize * (per_sample ? 4 : 1))
        << value;
    for (uint32_t s = 0; s < 4; ++s) {
      const double sx = per_sample ? 5 + kFour[s][0] : 5.5, sy = per_sample ? 6 + kFour[s][1] : 6.5;
      const glm::vec4 c = framebuffer.sample_color(5, 6, s);
      EXPECT_NEAR(c.r, testing::perspective_window_x(kWhole, sx, sy), 2e-4)
          << value << " sample " << s;
      EXPECT_NEAR(c.g, testing::perspective_window_x(kWhole, sx, sy), 2e-4)
          << value << " sample " << s;
      EXPECT_NEAR(c.b, sx, 1e-4) << value << " sample " << s;
      EXPECT_NEAR(c.a, sy, 1e-4) << value << " sample " << s;
    }
  }
}

// Colour = (gl_SampleID, gl_SamplePosition, gl_SampleMaskIn[0]); reading gl_SampleID makes
// the shader run per sample.
struct SampleBuiltInShader {
  struct Uniforms {};
  static constexpr bool sample_shading = true;
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    const SamplePosition p = in.sample_position();
    out.color[0] = glm::vec4(float(in.sample_id()), p.x, p.y, float(in.sample_mask_in()));
  }
};

// Colour = (gl_SampleMaskIn[0], gl_FragCoord.xy, 1), shaded per pixel.
struct MaskInShader {
  struct Uniforms {};
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(float(in.sample_mask_in()), in.frag_coord().x, in.frag_coord().y, 1);
  }
};

TEST(SampleBuiltIns, SampleIdPositionAndMaskIn) {
  WindowDraw draw(kRightEdgeAt2_5, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  renderer.draw<SampleBuiltInShader>(framebuffer, PipelineState{}, draw.input, {});
  for (uint32_t s = 0; s < 4; ++s) {
    // Pixel (1, 4) is wholly covered; pixel (2, 4) has samples 0 and 2.
    EXPECT_EQ(framebuffer.sample_color(1, 4, s),
              glm::vec4(float(s), float(kFour[s][0]), float(kFour[s][1]), float(1u << s)));
    const bool covered = s == 0 || s == 2;
    EXPECT_EQ(framebuffer.sample_color(2, 4, s).x, covered ? float(s) : 0.0f) << s;
  }
}

TEST(SampleBuiltIns, MaskInPerPixelIsTheCoverageAfterTheSampleMask) {
  for (const auto& [mask, expected] : {std::pair{std::optional<uint32_t>{}, 0b0101u},
                                       std::pair{std::optional<uint32_t>{0b0110u}, 0b0100u}}) {
    WindowDraw draw(kRightEdgeAt2_5, kSize);
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(kSize, kSize, {.samples = 4});
    PipelineState state;
    state.multisample.sample_mask = mask;
    renderer.draw<MaskInShader>(framebuffer, state, draw.input, {});
    const uint32_t written = std::countr_zero(expected);
    EXPECT_EQ(framebuffer.sample_color(2, 4, written), glm::vec4(float(expected), 2.5f, 4.5f, 1));
    EXPECT_EQ(framebuffer.sample_color(1, 4, 1).x, mask ? float(0b0110u) : float(0b1111u));
  }
}

TEST(SampleBuiltIns, FragCoordIsTheSamplePositionShadedPerSample) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  PipelineState state;
  state.multisample.min_sample_shading = 1.0f;
  renderer.draw<MaskInShader>(framebuffer, state, draw.input, {});
  for (uint32_t s = 0; s < 4; ++s)
    EXPECT_EQ(framebuffer.sample_color(3, 8, s),
              glm::vec4(float(1u << s), float(3 + kFour[s][0]), float(8 + kFour[s][1]), 1));
}

// gl_SampleMask = `kMask`: the coverage ANDs it, per pixel or per sample.
template <uint32_t kMask, bool kPerSample>
struct SampleMaskShader {
  struct Uniforms {};
  static constexpr bool writes_sample_mask = true;
  static constexpr bool sample_shading = kPerSample;
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>&, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f);
    out.sample_mask = kMask;
  }
};

template <class S>
std::array<bool, 4> written_samples(const PipelineState& state = {},
                                    DrawStatistics* stats = nullptr) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4, .depth = true});
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
  const DrawStatistics drawn = renderer.draw<S>(framebuffer, state, draw.input, {});
  if (stats) *stats = drawn;
  std::array<bool, 4> written{};
  for (uint32_t s = 0; s < 4; ++s) written[s] = framebuffer.sample_color(6, 6, s).r == 1.0f;
  return written;
}

TEST(SampleMaskOutput, RemovesTheSamplesItClears) {
  EXPECT_EQ((written_samples<SampleMaskShader<0b0101u, false>>()),
            (std::array<bool, 4>{true, false, true, false}));
  EXPECT_EQ((written_samples<SampleMaskShader<0b1010u, true>>()),
            (std::array<bool, 4>{false, true, false, true}));
  // It decides coverage after shading, so the depth test and write wait for it: a sample it
  // clears keeps its depth.
  PipelineState state;
  state.depth.test = true;
  DrawStatistics stats;
  written_samples<SampleMaskShader<0u, false>>(state, &stats);
  EXPECT_EQ(stats.samples_passed, 0u);
  EXPECT_EQ(stats.early_depth_rejects, 0u);
}

// Alpha = the window x / 16, shaded per pixel: alpha to coverage keeps sample s where the
// alpha exceeds s / 4 (llvmpipe's rule, measured in tests/conformance/multisample.cpp).
struct AlphaRampShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"window", 1, Qualifier::NoPerspective}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[1].x / float(kSize));
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f, 0.0f, 0.0f, in.varying(0));
  }
};

TEST(AlphaToCoverage, KeepsTheSamplesBelowTheAlpha) {
  WindowDraw draw({{0.0, 0.0, 1.0}, {2.0 * kSize, 0.0, 1.0}, {0.0, 2.0 * kSize, 1.0}}, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  PipelineState state;
  state.multisample.alpha_to_coverage = true;
  renderer.draw<AlphaRampShader>(framebuffer, state, draw.input, {});
  for (uint32_t x = 0; x < kSize; ++x) {
    const double alpha = (x + 0.5) / kSize;
    for (uint32_t s = 0; s < 4; ++s)
      EXPECT_EQ(framebuffer.sample_color(x, 3, s).r, alpha > s / 4.0 ? 1.0f : 0.0f)
          << "x " << x << " sample " << s;
  }
}

TEST(SampleCoverage, KeepsTheFirstFloorOfValueTimesSamples) {
  struct Case {
    float value;
    bool invert;
    std::array<bool, 4> written;
  };
  for (const Case& c :
       {Case{0.5f, false, {true, true, false, false}}, Case{0.5f, true, {false, false, true, true}},
        Case{0.3f, false, {true, false, false, false}},
        Case{0.74f, false, {true, true, false, false}},
        Case{0.8f, false, {true, true, true, false}},
        Case{7.0f, false, {true, true, true, true}}}) {
    PipelineState state;
    state.multisample.sample_coverage = SampleCoverage{c.value, c.invert};
    EXPECT_EQ((written_samples<SampleMaskShader<~0u, false>>(state)), c.written)
        << c.value << (c.invert ? " inverted" : "");
  }
}

// The interpolation functions against the qualifiers they stand for: colour = (at sample
// 2, at the centroid, at an offset of (0.25, -0.125), the centre), of the window x, smooth.
struct InterpolateAtShader {
  struct Uniforms {};
  static constexpr bool interpolates_at = true;
  static constexpr std::array varyings{Varying{"x", 1, Qualifier::Smooth}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.interpolate_at_sample(0, 2), in.interpolate_at_centroid(0),
                             in.interpolate_at_offset(0, 0.25f, -0.125f), in.varying(0));
  }
};

// The same as qualifiers: (sample, centroid), run per sample.
struct QualifiedShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"x_sample", 1, Qualifier::Sample},
                                       Varying{"x_centroid", 1, Qualifier::Centroid}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<2>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].x};
  }
  static void fragment(const Fragment<2>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), in.varying(1), 0.0f, 1.0f);
  }
};

TEST(InterpolateAt, SampleAndCentroidEqualTheQualifiersAndOffsetTheExactValue) {
  const std::vector<std::array<double, 3>> vertices{
      {2.5, -100.0, 1.0}, {2.5, 100.0, 4.0}, {-200.0, 0.0, 2.0}};
  WindowDraw draw(vertices, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer functions(kSize, kSize, {.samples = 4});
  Framebuffer qualifiers(kSize, kSize, {.samples = 4});
  renderer.draw<InterpolateAtShader>(functions, PipelineState{}, draw.input, {});
  renderer.draw<QualifiedShader>(qualifiers, PipelineState{}, draw.input, {});
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < 3; ++x) {
      // Sample 2 is covered in every column drawn: qualifiers' sample 2 holds its value.
      const glm::vec4 f = functions.sample_color(x, y, 2), q = qualifiers.sample_color(x, y, 2);
      EXPECT_EQ(f.r, q.r) << x << ", " << y;
      EXPECT_EQ(f.g, q.g) << x << ", " << y;
      const double offset = testing::perspective_window_x(vertices, x + 0.75, y + 0.375);
      EXPECT_NEAR(f.b, offset, 1e-4 * std::abs(offset) + 1e-5) << x << ", " << y;
    }
  // Column 2 covers samples 0 and 2: its centroid is sample 0, not the centre.
  EXPECT_NEAR(functions.sample_color(2, 5, 0).g,
              testing::perspective_window_x(vertices, 2.375, 5.125), 1e-4);
}

TEST(InterpolateAt, SingleSampleHasOnlySampleZeroAtTheCentre) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  struct AtZero : InterpolateAtShader {
    static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
      out.color[0] = glm::vec4(in.interpolate_at_sample(0, 0), in.interpolate_at_centroid(0),
                               in.interpolate_at_offset(0, 0.0f, 0.0f), in.varying(0));
    }
  };
  renderer.draw<AtZero>(framebuffer, PipelineState{}, draw.input, {});
  const glm::vec4 c = framebuffer.color(4, 11);
  EXPECT_EQ(c.r, c.a);
  EXPECT_EQ(c.g, c.a);
  EXPECT_NEAR(c.b, c.a, 1e-5);
}

template <int32_t kSample>
struct OutOfRangeShader : InterpolateAtShader {
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.interpolate_at_sample(0, kSample));
  }
};

TEST(InterpolateAt, ASampleOutOfRangeIsAnError) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 2});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  std::string message = testing::error_message(
      [&] { renderer.draw<OutOfRangeShader<4>>(framebuffer, PipelineState{}, draw.input, {}); });
  EXPECT_NE(message.find("interpolateAtSample: sample 4 of a 4-sample framebuffer (samples are 0 "
                         "to 3)"),
            std::string::npos)
      << message;
  message = testing::error_message(
      [&] { renderer.draw<OutOfRangeShader<-1>>(framebuffer, PipelineState{}, draw.input, {}); });
  EXPECT_NE(message.find("sample -1 of a 4-sample"), std::string::npos) << message;
}

// Colour = (dFdx, dFdy) of the window x and y, noperspective sample, and the values.
struct SampleDerivativeShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"window", 2, Qualifier::NoPerspectiveSample}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<2>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
    out.write(1, in[1].y);
  }
  static void fragment(const Fragment<2>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.dFdx(0), in.dFdy(1), in.varying(0), in.varying(1));
  }
};

// Shaded per sample, the quad's four lanes are the same sample of four pixels, helpers
// included (GL: derivatives between the sample's neighbours): the window position's
// derivatives are 1 and 1, even for a sliver that covers one sample of one pixel of its
// quad and leans on three helpers.
TEST(SampleShadingDerivatives, AreBetweenTheSameSampleOfNeighbouringPixels) {
  // A sliver over sample 1 of pixel (5, 5) alone: (5.875, 5.375) lies inside it. Its
  // vertices are on the 1/64 grid, where snapping moves nothing.
  const std::vector<std::array<double, 3>> sliver{
      {5.8125, 5.3125, 1.0}, {5.953125, 5.34375, 1.0}, {5.84375, 5.453125, 1.0}};
  for (const bool whole : {true, false}) {
    WindowDraw draw(whole ? kWhole : sliver, kSize);
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(kSize, kSize, {.samples = 4});
    renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
    const DrawStatistics stats =
        renderer.draw<SampleDerivativeShader>(framebuffer, PipelineState{}, draw.input, {});
    int written = 0;
    for (uint32_t y = 0; y < kSize; ++y)
      for (uint32_t x = 0; x < kSize; ++x)
        for (uint32_t s = 0; s < 4; ++s) {
          const glm::vec4 c = framebuffer.sample_color(x, y, s);
          if (c.x == -1.0f) continue;
          ++written;
          EXPECT_NEAR(c.x, 1.0, 1e-4) << x << ", " << y << " sample " << s;
          EXPECT_NEAR(c.y, 1.0, 1e-4) << x << ", " << y << " sample " << s;
          EXPECT_NEAR(c.z, x + kFour[s][0], 1e-4);
          EXPECT_NEAR(c.w, y + kFour[s][1], 1e-4);
        }
    if (!whole) {
      EXPECT_EQ(written, 1);
      EXPECT_NE(framebuffer.sample_color(5, 5, 1).x, -1.0f);
      EXPECT_EQ(stats.fragment_shader_invocations, 1u);
      EXPECT_EQ(stats.helper_invocations, 3u);
    } else {
      EXPECT_EQ(written, kSize * kSize * 4);
    }
  }
}

// Shaded per sample, a traced pixel has a record per covered sample, each with its sample,
// its sites and an exact reference at that sample.
TEST(SampleTrace, OneRecordPerCoveredSample) {
  WindowDraw draw(kRightEdgeAt2_5, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  DrawTrace trace{TraceRequest{{2, 10, 2, 10}}, {}};
  renderer.draw<TwoSiteShader<Qualifier::Sample>>(framebuffer, PipelineState{}, draw.input, {},
                                                  &trace);
  ASSERT_EQ(trace.fragments.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const FragmentTrace& f = trace.fragments[i];
    const int s = i == 0 ? 0 : 2;
    EXPECT_EQ(f.sample_id, s);
    EXPECT_TRUE(f.covered);
    EXPECT_TRUE(f.written);
    ASSERT_EQ(f.site.size(), 4u);
    EXPECT_EQ(f.site[0], InterpolationSite::Sample);
    EXPECT_EQ(f.site[1], InterpolationSite::Centre);
    EXPECT_EQ(f.site[2], InterpolationSite::Sample);
    EXPECT_EQ(f.samples.at(size_t(s)).written_color, framebuffer.sample_color(2, 10, uint32_t(s)));
    const ExactReference exact = exact_reference(f);
    EXPECT_NEAR(exact.varyings[0], 2 + kFour[size_t(s)][0], 1e-9);
    EXPECT_NEAR(exact.varyings[1], 2.5, 1e-9);
    EXPECT_NEAR(exact.varyings[3], 10 + kFour[size_t(s)][1], 1e-9);
    for (int64_t ulps : exact.error_ulps) EXPECT_LE(ulps, 64);
  }
}

TEST(SampleScene, QualifiersAndStateInGlslsWords) {
  const auto parse = [](const std::string& pipeline) {
    return scene::parse_scene(
        R"({"pipeline": )" + pipeline + R"(, "objects": [{"mesh": {"procedural": "cube"}}]})",
        "inline.json", ".");
  };
  const scene::Scene scene = parse(
      R"({"qualifiers": {"a": "sample", "b": "noperspective sample"}, "min_sample_shading": 0.5,
          "alpha_to_coverage": true, "sample_coverage": {"value": 0.25, "invert": true}})");
  EXPECT_EQ(scene.qualifiers.at(0).second, Qualifier::Sample);
  EXPECT_EQ(scene.qualifiers.at(1).second, Qualifier::NoPerspectiveSample);
  EXPECT_EQ(scene.pipeline.multisample.min_sample_shading, 0.5f);
  EXPECT_TRUE(scene.pipeline.multisample.alpha_to_coverage);
  ASSERT_TRUE(scene.pipeline.multisample.sample_coverage);
  EXPECT_EQ(scene.pipeline.multisample.sample_coverage->value, 0.25f);
  EXPECT_TRUE(scene.pipeline.multisample.sample_coverage->invert);
  for (const auto& [bad, expected] :
       {std::pair{R"({"qualifiers": {"v": "flat sample"}})",
                  "pipeline.qualifiers.v: sample together with flat"},
        std::pair{R"({"min_sample_shading": 1.5})", "pipeline.min_sample_shading: expected"},
        std::pair{R"({"sample_coverage": {"value": -1}})", "pipeline.sample_coverage.value"}}) {
    const std::string message = testing::error_message([&] { parse(bad); });
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  }
}

TEST(SampleState, NonFiniteValuesAreErrors) {
  WindowDraw draw(kWhole, kSize);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.samples = 4});
  PipelineState state;
  state.multisample.min_sample_shading = std::nanf("");
  std::string message = testing::error_message(
      [&] { renderer.draw<TwoSiteShader<Qualifier::Smooth>>(framebuffer, state, draw.input, {}); });
  EXPECT_NE(message.find("min sample shading nan is not finite"), std::string::npos) << message;
  state = {};
  state.multisample.sample_coverage = SampleCoverage{INFINITY, false};
  message = testing::error_message(
      [&] { renderer.draw<TwoSiteShader<Qualifier::Smooth>>(framebuffer, state, draw.input, {}); });
  EXPECT_NE(message.find("sample coverage value inf is not finite"), std::string::npos) << message;
}

}  // namespace
}  // namespace shadelab
