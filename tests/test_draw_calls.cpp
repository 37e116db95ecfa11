// Draw calls beyond one plain draw: primitive restart (the fixed index and
// glPrimitiveRestartIndex), base vertex, instancing and multi-draws. Each scene draws a strip of
// triangles that cover pixels of their own, so the framebuffer says which primitives were drawn,
// with which gl_PrimitiveID and provoking vertex. The expected tables are counted by hand from GL's
// rules, and are what llvmpipe draws for the same calls (measured with its EGL context).
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <tuple>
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

// Draws `input` with shader S on two threads in 16-pixel tiles, into a framebuffer cleared
// to -1, then calls visit(colour) for each pixel a fragment reached (colour x >= 0).
template <class S, class Visit>
DrawStatistics draw_and_visit(const PipelineState& state, const DrawInput& input, Visit&& visit,
                              DrawTrace* trace = nullptr) {
  Framebuffer framebuffer(kWidth, kHeight, {.depth = false});
  Renderer renderer({.threads = 2, .tile_size = 16});
  renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
  const DrawStatistics stats = renderer.draw<S>(framebuffer, state, input, {}, trace);
  for (uint32_t y = 0; y < kHeight; ++y)
    for (uint32_t x = 0; x < kWidth; ++x)
      if (framebuffer.color(x, y).x >= 0.0f) visit(framebuffer.color(x, y));
  return stats;
}

Drawn draw(const PipelineState& state, DrawInput input) {
  static const std::vector<float> positions = strip_positions();
  const std::array attributes{VertexAttribute{positions, 4}};
  input.attributes = attributes;
  Drawn drawn;
  drawn.stats = draw_and_visit<PrimitiveTagShader>(state, input, [&](const glm::vec4& c) {
    const auto [it, fresh] = drawn.provoking.emplace(uint32_t(c.x), int(c.y));
    if (!fresh && it->second != int(c.y)) it->second = -1;
  });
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

// Instanced draws: attribute 1 is per instance, (x offset in pixels, 0, tag, 0), and each
// fragment reports (gl_PrimitiveID, provoking gl_VertexID, gl_InstanceID, tag).
struct InstanceTagShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"tags", 3, Qualifier::Flat}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<3>& out) {
    const glm::vec4 instance = in[1];
    out.position = in[0] + glm::vec4(2.0f * instance.x / float(kWidth), 0.0f, 0.0f, 0.0f);
    out.write(0, float(in.vertex_id()));
    out.write(1, float(in.instance_id()));
    out.write(2, instance.z);
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(float(in.primitive_id()), in.read<3>(0));
  }
};

using Tag = std::tuple<int, int, int, int>;  // primitive, provoking vertex, instance, tag

struct DrawnInstances {
  std::set<Tag> tags;  // what the pixels hold
  DrawStatistics stats;
};

// Draws `input` with three instance elements: offsets 0, 8 and 16 pixels, tags 10, 11, 12.
DrawnInstances draw_instances(const PipelineState& state, DrawInput input, uint32_t divisor) {
  static const std::vector<float> positions = strip_positions();
  static const std::vector<float> instances{0, 0, 10, 0, 8, 0, 11, 0, 16, 0, 12, 0};
  const std::array attributes{VertexAttribute{positions, 4},
                              VertexAttribute{instances, 4, divisor}};
  input.attributes = attributes;
  DrawnInstances drawn;
  drawn.stats = draw_and_visit<InstanceTagShader>(state, input, [&](const glm::vec4& c) {
    drawn.tags.insert({int(c.x), int(c.y), int(c.z), int(c.w)});
  });
  return drawn;
}

PipelineState strip_state() {
  PipelineState state;
  state.topology = Topology::TriangleStrip;
  return state;
}

DrawInput instanced(uint32_t count, uint32_t instances, uint32_t base_instance = 0) {
  DrawInput input;
  input.count = count;
  input.instance_count = instances;
  input.base_instance = base_instance;
  return input;
}

TEST(Instancing, EachInstanceReadsItsElementAndCountsPrimitivesFromZero) {
  const DrawnInstances d = draw_instances(strip_state(), instanced(4, 3), 1);
  EXPECT_EQ(d.tags, (std::set<Tag>{{0, 2, 0, 10},
                                   {1, 3, 0, 10},
                                   {0, 2, 1, 11},
                                   {1, 3, 1, 11},
                                   {0, 2, 2, 12},
                                   {1, 3, 2, 12}}));
  EXPECT_EQ(d.stats.vertices_submitted, 12u);
  EXPECT_EQ(d.stats.vertex_shader_invocations, 12u);  // 4 vertices, once per instance
  EXPECT_EQ(d.stats.primitives_submitted, 6u);
  EXPECT_EQ(d.stats.rasterized_primitives, 6u);
}

TEST(Instancing, TheBaseInstanceMovesTheElementsButNotGlInstanceId) {
  const DrawnInstances d = draw_instances(strip_state(), instanced(4, 2, 1), 1);
  EXPECT_EQ(d.tags, (std::set<Tag>{{0, 2, 0, 11}, {1, 3, 0, 11}, {0, 2, 1, 12}, {1, 3, 1, 12}}));
}

TEST(Instancing, ADivisorSharesAnElementAndLaterInstancesDrawOverEarlierOnes) {
  // Divisor 2: instances 0 and 1 read element 0 and cover the same pixels, where instance
  // 1, drawn after, is left; instance 2 reads element 1.
  const DrawnInstances d = draw_instances(strip_state(), instanced(4, 3), 2);
  EXPECT_EQ(d.tags, (std::set<Tag>{{0, 2, 1, 10}, {1, 3, 1, 10}, {0, 2, 2, 11}, {1, 3, 2, 11}}));
}

TEST(Instancing, RestartsWithinEveryInstance) {
  const std::vector<uint32_t> indices{0, 1, 2, R, 3, 4, 5};
  DrawInput input = indexed(indices);
  input.instance_count = 3;
  const DrawnInstances d = draw_instances(restarting(Topology::TriangleStrip, R), input, 1);
  EXPECT_EQ(d.tags, (std::set<Tag>{{0, 2, 0, 10},
                                   {1, 5, 0, 10},
                                   {0, 2, 1, 11},
                                   {1, 5, 1, 11},
                                   {0, 2, 2, 12},
                                   {1, 5, 2, 12}}));
}

TEST(Instancing, NoInstanceDrawsNothing) {
  const DrawnInstances d = draw_instances(strip_state(), instanced(4, 0), 1);
  EXPECT_TRUE(d.tags.empty());
  EXPECT_EQ(d.stats.vertex_shader_invocations, 0u);
  EXPECT_EQ(d.stats.primitives_submitted, 0u);
}

TEST(Instancing, TracesNameEachFragmentsInstanceInDrawingOrder) {
  // Pixel (2, 4) lies in triangle 0 of instances 0 and 1 (divisor 2: both unmoved).
  static const std::vector<float> positions = strip_positions();
  static const std::vector<float> instances{0, 0, 10, 0, 8, 0, 11, 0};
  const std::array attributes{VertexAttribute{positions, 4}, VertexAttribute{instances, 4, 2}};
  DrawInput input = instanced(4, 3);
  input.attributes = attributes;
  DrawTrace trace;
  trace.request.pixels = {2, 4, 2, 4};
  draw_and_visit<InstanceTagShader>(
      strip_state(), input, [](const glm::vec4&) {}, &trace);
  std::vector<std::tuple<uint32_t, uint32_t, bool>> fragments;  // instance, primitive, covered
  for (const FragmentTrace& f : trace.fragments)
    if (!f.helper) fragments.emplace_back(f.instance, f.primitive_id, f.covered);
  EXPECT_EQ(fragments,
            (std::vector<std::tuple<uint32_t, uint32_t, bool>>{{0, 0, true}, {1, 0, true}}));
}

TEST(Instancing, AnInstancedAttributeTooShortIsAnErrorNamingIt) {
  // Four instances from base instance 1 with divisor 1 read elements 1 to 4 of 3.
  try {
    draw_instances(strip_state(), instanced(4, 4, 1), 1);
    ADD_FAILURE() << "the draw was not refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("attribute 1 (divisor 1) holds 3 elements but 4 "
                                         "instances from base instance 1 read 5"),
              std::string::npos)
        << e.what();
  }
}

// gl_DrawID and gl_PrimitiveID per fragment.
struct DrawIndexShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"draw_index", 1, Qualifier::Flat}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.varyings[0] = float(in.draw_index());
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), float(in.primitive_id()), 0.0f, 1.0f);
  }
};

TEST(MultiDraw, DrawsTheListInOrderEachWithItsDrawIdAndStatistics) {
  static const std::vector<float> positions = strip_positions();
  const std::array attributes{VertexAttribute{positions, 4}};
  const std::vector<uint32_t> indices{0, 1, 2, 3, 4, 5};
  std::array<DrawInput, 3> draws;
  draws[0].count = 4;  // strip of vertices 0 to 3
  draws[1].first = 8;  // vertices 8 to 11
  draws[1].count = 4;
  draws[2].indices = std::span<const uint32_t>(indices);  // vertices 16 to 21
  draws[2].count = 6;
  draws[2].base_vertex = 16;
  for (DrawInput& d : draws) d.attributes = attributes;
  Framebuffer framebuffer(kWidth, kHeight, {.depth = false});
  Renderer renderer({.threads = 2, .tile_size = 16});
  renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
  const uint64_t next_id =
      renderer.draw<DrawIndexShader>(framebuffer, strip_state(), draws[0], {}).draw_id + 1;
  renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
  const std::vector<DrawStatistics> stats =
      renderer.multi_draw<DrawIndexShader>(framebuffer, strip_state(), draws, {});
  ASSERT_EQ(stats.size(), 3u);
  for (uint32_t i = 0; i < 3; ++i) EXPECT_EQ(stats[i].draw_id, next_id + i);
  EXPECT_EQ(stats[0].primitives_submitted, 2u);
  EXPECT_EQ(stats[1].primitives_submitted, 2u);
  EXPECT_EQ(stats[2].primitives_submitted, 4u);
  // Which (gl_DrawID, gl_PrimitiveID) pairs the pixels hold, and in which columns: strip
  // vertex 2j lies at x = 4j, so draw 0 covers x < 6, draw 1 16 to 22, draw 2 32 to 42.
  std::map<std::pair<int, int>, std::pair<uint32_t, uint32_t>> columns;
  for (uint32_t y = 0; y < kHeight; ++y)
    for (uint32_t x = 0; x < kWidth; ++x) {
      const glm::vec4 c = framebuffer.color(x, y);
      if (c.x < 0.0f) continue;
      const auto [it, fresh] = columns.try_emplace({int(c.x), int(c.y)}, x, x);
      it->second.first = std::min(it->second.first, x);
      it->second.second = std::max(it->second.second, x);
    }
  ASSERT_EQ(columns.size(), 8u);
  for (const auto& [key, range] : columns) {
    const auto [draw, primitive] = key;
    const uint32_t begin = draw == 0 ? 0 : draw == 1 ? 16 : 32;
    EXPECT_GE(range.first, begin + 2 * uint32_t(primitive)) << draw << ", " << primitive;
    EXPECT_LE(range.second, begin + 2 * uint32_t(primitive) + 4) << draw << ", " << primitive;
  }
}

TEST(MultiDraw, ChecksEveryDrawBeforeDrawingAndNamesTheEntry) {
  static const std::vector<float> positions = strip_positions();
  const std::array attributes{VertexAttribute{positions, 4}};
  const std::vector<uint32_t> past_the_end{0, 1, 2, 32};
  for (const char* fault : {"base vertex", "index"}) {
    SCOPED_TRACE(fault);
    std::array<DrawInput, 2> draws;
    draws[0].count = 4;
    if (fault == std::string("base vertex")) {
      draws[1].count = 4;
      draws[1].base_vertex = 2;  // without indices: refused
    } else {
      draws[1] = indexed(past_the_end);  // vertex 32 of 32: found before entry 0 draws
    }
    for (DrawInput& d : draws) d.attributes = attributes;
    Framebuffer framebuffer(kWidth, kHeight, {.depth = false});
    Renderer renderer({.threads = 1});
    renderer.clear(framebuffer, {.color = glm::vec4(-1.0f)});
    try {
      renderer.multi_draw<DrawIndexShader>(framebuffer, strip_state(), draws, {});
      ADD_FAILURE() << "the list was not refused";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("multi-draw entry 1: draw ", 0), 0u) << e.what();
    }
    for (uint32_t y = 0; y < kHeight; ++y)
      for (uint32_t x = 0; x < kWidth; ++x) ASSERT_EQ(framebuffer.color(x, y).x, -1.0f);
  }
}

TEST(Instancing, MoreInstancesThanTheLimitAreRefused) {
  try {
    draw_instances(strip_state(), instanced(4, kMaxInstances + 1), 0);
    ADD_FAILURE() << "the draw was not refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("instance count 16777217 is over the limit of 16777216"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace shadelab
