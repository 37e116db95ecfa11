// Draw calls beyond one plain draw: primitive restart (the fixed index and
// glPrimitiveRestartIndex) and base vertex. Each scene draws a strip of triangles that cover
// pixels of their own, so the framebuffer says which primitives were drawn, with which
// gl_PrimitiveID and provoking vertex. The expected tables are counted by hand from GL's
// rules, and are what llvmpipe draws for the same calls (measured with its EGL context).
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "shadelab/shadelab.h"
#include "test_support.h"

namespace shadelab {
namespace {

constexpr uint32_t kWidth = 64, kHeight = 16;

// gl_PrimitiveID and the provoking vertex's gl_VertexID, per fragment.
struct PrimitiveTagShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"vertex_id", 1, Qualifier::Flat}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.varyings[0] = float(in.vertex_id());
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(float(in.primitive_id()), in.varying(0), 0.0f, 1.0f);
  }
};

// 32 vertices of a strip along x: vertex 2j at window (4j, 1), vertex 2j + 1 at (4j + 2, 9),
// so that every triangle of any strip, list or fan of consecutive vertices covers pixel
// centres no other one covers.
std::vector<float> strip_positions() {
  std::vector<glm::vec4> clip;
  for (int j = 0; j < 16; ++j) {
    clip.push_back(testing::clip_from_window(4.0 * j, 1.0, 0.5, 1.0, kWidth, kHeight));
    clip.push_back(testing::clip_from_window(4.0 * j + 2, 9.0, 0.5, 1.0, kWidth, kHeight));
  }
  return testing::flatten(clip);
}

// What a draw left: for each primitive id, the provoking vertex id its pixels read (-1
// where two pixels of a primitive disagree), and the draw's statistics.
struct Drawn {
  std::map<uint32_t, int> provoking;
  DrawStatistics stats;
};

Drawn draw(const PipelineState& state, DrawInput input) {
  static const std::vector<float> positions = strip_positions();
  const std::array attributes{VertexAttribute{positions, 4}};
  input.attributes = attributes;
  Framebuffer framebuffer(kWidth, kHeight, {.depth = false});
  Renderer renderer({.threads = 2, .tile_size = 16});
  renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
  Drawn drawn;
  drawn.stats = renderer.draw<PrimitiveTagShader>(framebuffer, state, input, {});
  for (uint32_t y = 0; y < kHeight; ++y)
    for (uint32_t x = 0; x < kWidth; ++x) {
      const glm::vec4 c = framebuffer.color(x, y);
      if (c.x < 0.0f) continue;
      const auto [it, fresh] = drawn.provoking.emplace(uint32_t(c.x), int(c.y));
      if (!fresh && it->second != int(c.y)) it->second = -1;
    }
  return drawn;
}

template <class Index>
DrawInput indexed(const std::vector<Index>& indices) {
  DrawInput input;
  input.indices = std::span<const Index>(indices);
  input.count = uint32_t(indices.size());
  return input;
}

PipelineState restarting(Topology topology, uint32_t index) {
  PipelineState state;
  state.topology = topology;
  state.primitive_restart.index = index;
  return state;
}

constexpr uint32_t R = 999;  // the restart index of these scenes

TEST(PrimitiveRestart, EndsAStripAndStartsANewOneWithIdsCountingOn) {
  const std::vector<uint32_t> indices{0, 1, 2, 3, R, 4, 5, 6, 7};
  const Drawn d = draw(restarting(Topology::TriangleStrip, R), indexed(indices));
  // Strips (0 1 2 3) and (4 5 6 7), two triangles each, provoking the last vertex.
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}, {3, 7}}));
  EXPECT_EQ(d.stats.primitives_submitted, 4u);
  EXPECT_EQ(d.stats.vertex_shader_invocations, 8u);  // the restart index is no vertex
}

TEST(PrimitiveRestart, RunsTooShortForATriangleAndRepeatedRestartsMakeNothing) {
  const std::vector<uint32_t> indices{0, 1, R, 2, 3, 4, R, R, 6, 7, 8, 9};
  const Drawn d = draw(restarting(Topology::TriangleStrip, R), indexed(indices));
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 4}, {1, 8}, {2, 9}}));
  EXPECT_EQ(d.stats.primitives_submitted, 3u);
}

TEST(PrimitiveRestart, DropsTheUnfinishedTriangleOfAList) {
  const std::vector<uint32_t> indices{0, 1, 2, 3, R, 4, 5, 6};
  const Drawn d = draw(restarting(Topology::TriangleList, R), indexed(indices));
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 6}}));
}

TEST(PrimitiveRestart, GivesAFanANewHub) {
  // Fans (0 1 2 3) and (4 5 6 7): the second one's hub is vertex 4.
  const std::vector<uint32_t> indices{0, 1, 2, 3, R, 4, 5, 6, 7};
  PipelineState state = restarting(Topology::TriangleFan, R);
  const Drawn last = draw(state, indexed(indices));
  EXPECT_EQ(last.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}, {3, 7}}));
  state.provoking_vertex = ProvokingVertex::First;
  const Drawn first = draw(state, indexed(indices));
  EXPECT_EQ(first.provoking, (std::map<uint32_t, int>{{0, 1}, {1, 2}, {2, 5}, {3, 6}}));
}

TEST(PrimitiveRestart, RestartsStripsWithAdjacency) {
  // Two runs of 8 elements, two triangles each, made of their even elements (vertices 0 to
  // 3, then 4 to 7); every adjacent element is vertex 31, which is never drawn.
  constexpr uint32_t A = 31;
  const std::vector<uint32_t> indices{0, A, 1, A, 2, A, 3, A, R, 4, A, 5, A, 6, A, 7, A};
  const Drawn d = draw(restarting(Topology::TriangleStripAdjacency, R), indexed(indices));
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}, {3, 7}}));
  EXPECT_EQ(d.stats.vertex_shader_invocations, 9u);  // the adjacent vertex is shaded
}

TEST(PrimitiveRestart, TheFixedIndexIsTheTypesLargestAndTakesPrecedence) {
  // GL_PRIMITIVE_RESTART_FIXED_INDEX with GL_PRIMITIVE_RESTART on as well, its index 3:
  // only the fixed index restarts.
  PipelineState state = restarting(Topology::TriangleStrip, 3);
  state.primitive_restart.fixed_index = true;
  const std::vector<uint32_t> wide{0, 1, 2, 3, 0xFFFFFFFFu, 4, 5, 6, 7};
  EXPECT_EQ(draw(state, indexed(wide)).provoking,
            (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}, {3, 7}}));
  const std::vector<uint16_t> narrow{0, 1, 2, 3, 0xFFFF, 4, 5, 6, 7};
  EXPECT_EQ(draw(state, indexed(narrow)).provoking,
            (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}, {3, 7}}));
  // Without the fixed index, 0xFFFF is an index like another: out of range here.
  state.primitive_restart.fixed_index = false;
  EXPECT_THROW(draw(state, indexed(narrow)), Error);
}

TEST(PrimitiveRestart, DoesNotApplyToDrawsWithoutIndices) {
  DrawInput input;
  input.count = 8;
  const Drawn d = draw(restarting(Topology::TriangleStrip, 3), input);
  EXPECT_EQ(d.stats.primitives_submitted, 6u);
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 4}, {3, 5}, {4, 6}, {5, 7}}));
}

TEST(PrimitiveRestart, RestartsAtTheDrawsFirstIndexOn) {
  // `first` skips index-buffer entries; restart is looked for in the drawn ones only.
  const std::vector<uint32_t> indices{R, 9, 0, 1, 2, 3, R, 4, 5, 6};
  DrawInput input = indexed(indices);
  input.first = 2;
  input.count = 8;
  const Drawn d = draw(restarting(Topology::TriangleStrip, R), input);
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}, {2, 6}}));
}

TEST(BaseVertex, IsAddedToEveryIndexAfterTheRestartComparison) {
  const std::vector<uint32_t> indices{0, 1, 2, 3, R, 4, 5, 6};
  DrawInput input = indexed(indices);
  input.base_vertex = 4;
  const Drawn d = draw(restarting(Topology::TriangleStrip, R), input);
  // Vertices 4 5 6 7, then 8 9 10: gl_VertexID includes the base vertex.
  EXPECT_EQ(d.provoking, (std::map<uint32_t, int>{{0, 6}, {1, 7}, {2, 10}}));
  EXPECT_EQ(d.stats.vertex_shader_invocations, 7u);
  // A negative base vertex reaches back.
  const std::vector<uint32_t> high{10, 11, 12, 13};
  DrawInput back = indexed(high);
  back.base_vertex = -10;
  PipelineState strip;
  strip.topology = Topology::TriangleStrip;
  EXPECT_EQ(draw(strip, back).provoking, (std::map<uint32_t, int>{{0, 2}, {1, 3}}));
}

// The message of the Error a draw throws, or "" when it draws.
std::string error_of(const PipelineState& state, const DrawInput& input) {
  try {
    draw(state, input);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BaseVertex, AnIndexItTakesOutOfTheBuffersIsAnErrorNamingIt) {
  const std::vector<uint32_t> indices{0, 1, 2, 30, 4};
  DrawInput input = indexed(indices);
  input.base_vertex = 2;
  EXPECT_EQ(error_of(PipelineState{}, input).substr(error_of(PipelineState{}, input).find(':')),
            ": index buffer position 3 holds vertex index 30, which with base vertex 2 is vertex "
            "32, but the vertex buffers hold 32 vertices");
  input.base_vertex = -1;
  EXPECT_NE(error_of(PipelineState{}, input)
                .find("position 0 holds vertex index 0, which with "
                      "base vertex -1 is vertex -1"),
            std::string::npos);
  DrawInput arrays;
  arrays.count = 3;
  arrays.base_vertex = 1;
  EXPECT_NE(error_of(PipelineState{}, arrays).find("applies to indexed draws only"),
            std::string::npos);
}

}  // namespace
}  // namespace shadelab
