// Provoking vertex: flat varyings take, bit for bit, the value of the vertex that
// docs/gl-rules.md's glProvokingVertex table names, for every topology and convention, indexed
// or not, and through clipping; gl_PrimitiveID follows each primitive through clipping.
// The table and the covered pixels are computed here independently of the library.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "primitive_assembly.h"
#include "reference_homogeneous.h"
#include "test_support.h"

namespace shadelab {
namespace {

constexpr std::array kTopologies{Topology::TriangleList, Topology::TriangleStrip,
                                 Topology::TriangleFan, Topology::TrianglesAdjacency,
                                 Topology::TriangleStripAdjacency};
constexpr std::array kConventions{ProvokingVertex::First, ProvokingVertex::Last};

// ---- glProvokingVertex's table, written out as docs/gl-rules.md states it ----

// 1-based vertex number of 1-based primitive i, exactly as the table lists it.
uint32_t table_vertex_number(Topology topology, ProvokingVertex convention, uint32_t i) {
  const bool first = convention == ProvokingVertex::First;
  switch (topology) {
    case Topology::TriangleList:
      return first ? 3 * i - 2 : 3 * i;
    case Topology::TriangleStrip:
      return first ? i : i + 2;
    case Topology::TriangleFan:
      return first ? i + 1 : i + 2;
    case Topology::TrianglesAdjacency:
      return first ? 6 * i - 5 : 6 * i - 1;
    case Topology::TriangleStripAdjacency:
      return first ? 2 * i - 1 : 2 * i + 3;
  }
  return 0;
}

// The same in the library's numbering: 0-based element of 0-based primitive p.
uint32_t expected_provoking_element(Topology topology, ProvokingVertex convention, uint32_t p) {
  return table_vertex_number(topology, convention, p + 1) - 1;
}

// Elements of 0-based primitive p in the order that decides its facing (Vulkan's
// definitions: strips p_i = {v_i, v_(i+1+i%2), v_(i+2-i%2)}, fans {v_(i+1), v_(i+2), v_0},
// lists with adjacency {v_6i, v_(6i+2), v_(6i+4)}, strips with adjacency {v_2i,
// v_(2i+2+2(i%2)), v_(2i+4-2(i%2))}).
std::array<uint32_t, 3> expected_winding(Topology topology, uint32_t p) {
  switch (topology) {
    case Topology::TriangleList:
      return {3 * p, 3 * p + 1, 3 * p + 2};
    case Topology::TriangleStrip:
      return {p, p + 1 + p % 2, p + 2 - p % 2};
    case Topology::TriangleFan:
      return {p + 1, p + 2, 0};
    case Topology::TrianglesAdjacency:
      return {6 * p, 6 * p + 2, 6 * p + 4};
    case Topology::TriangleStripAdjacency:
      return {2 * p, 2 * p + 2 + 2 * (p % 2), 2 * p + 4 - 2 * (p % 2)};
  }
  return {};
}

std::string describe(Topology topology, ProvokingVertex convention) {
  return to_string(topology) + " / " + to_string(convention);
}

// ---- Independent coverage: which pixel centres a clip-space triangle certainly covers ----

using testing::Cover;
using testing::ReferenceTriangle;

// ---- Scenes ----

// A unique flat value per vertex id; no component of one vertex equals another vertex's,
// and none is a value an interpolation of neighbours would produce by accident.
glm::vec4 flat_value(uint32_t vertex) {
  const float v = float(vertex);
  return glm::vec4((v + 1.0f) * 0.1f, 3.0f / (v + 7.0f), -v - 0.25f, 1000.0f + 7.0f * v);
}

bool same_bits(const glm::vec4& a, const glm::vec4& b) {
  for (int c = 0; c < 4; ++c)
    if (std::bit_cast<uint32_t>(a[c]) != std::bit_cast<uint32_t>(b[c])) return false;
  return true;
}

enum class Indexing { None, U16, U32 };
constexpr std::array kIndexings{Indexing::None, Indexing::U16, Indexing::U32};

std::string indexing_name(Indexing indexing) {
  switch (indexing) {
    case Indexing::None:
      return "non-indexed";
    case Indexing::U16:
      return "u16 indices";
    case Indexing::U32:
      return "u32 indices";
  }
  return "?";
}

// A draw's elements (clip positions in element order) and how they reach the pipeline.
struct Scene {
  Topology topology;
  std::vector<glm::vec4> element;  // clip position of each element of the draw
  uint32_t first = 0;              // DrawInput::first
  uint32_t width, height;
};

// What came out: the framebuffer, and which vertex id each element was read from.
struct Rendered {
  Framebuffer framebuffer;
  DrawStatistics stats;
  std::vector<uint32_t> vertex_of_element;
};

// VertexColorShader with its colour varying made flat by a run-time override.
struct OverrideFlat {
  using Shader = shaders::VertexColorShader;
  static void adjust(PipelineState& state) {
    state.qualifier_overrides.push_back({0, Qualifier::Flat});
  }
};

// A shader whose varying is flat at compile time, reporting gl_FrontFacing and
// gl_PrimitiveID in a second colour output.
struct FlatTagShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"tag", 4, Qualifier::Flat}};
  static constexpr uint32_t color_outputs = 2;
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<4>& out) {
    out.position = in[0];
    out.write(0, in[1]);
  }
  static void fragment(const Fragment<4>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = in.read<4>(0);
    out.color[1] = glm::vec4(in.front_facing() ? 1.0f : 0.0f, float(in.primitive_id()), 0.0f, 1.0f);
  }
};
struct CompileTimeFlat {
  using Shader = FlatTagShader;
  static void adjust(PipelineState&) {}
};

// Draws the scene. Non-indexed: element e is vertex first + e. Indexed: the vertex buffer
// is permuted (element e lives at vertex id (k e + 2) mod V) and `first` skips that many
// index-buffer entries, so a renderer that confused elements, indices and vertex ids
// would read the wrong flat value. Vertex id v's attribute 1 is flat_value(v).
template <class Flavour>
Rendered render(const Scene& scene, ProvokingVertex convention, Indexing indexing,
                PipelineState state = {}) {
  const uint32_t count = uint32_t(scene.element.size());
  std::vector<uint32_t> vertex_of_element(count);
  uint32_t vertices;
  if (indexing == Indexing::None) {
    vertices = scene.first + count;
    std::iota(vertex_of_element.begin(), vertex_of_element.end(), scene.first);
  } else {
    vertices = count + 2;
    uint32_t k = 7;
    while (std::gcd(k, vertices) != 1) k += 2;
    for (uint32_t e = 0; e < count; ++e) vertex_of_element[e] = (k * e + 2) % vertices;
  }
  std::vector<glm::vec4> position(vertices, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  std::vector<glm::vec4> value(vertices);
  for (uint32_t v = 0; v < vertices; ++v) value[v] = flat_value(v);
  for (uint32_t e = 0; e < count; ++e) position[vertex_of_element[e]] = scene.element[e];

  const std::vector<float> position_data = testing::flatten(position);
  const std::vector<float> value_data = testing::flatten(value);
  const std::array attributes{VertexAttribute{position_data, 4}, VertexAttribute{value_data, 4}};
  std::vector<uint32_t> indices32(scene.first, 0u);
  indices32.insert(indices32.end(), vertex_of_element.begin(), vertex_of_element.end());
  const std::vector<uint16_t> indices16(indices32.begin(), indices32.end());

  DrawInput input;
  input.attributes = attributes;
  input.first = scene.first;
  input.count = count;
  if (indexing == Indexing::U16) input.indices = std::span<const uint16_t>(indices16);
  if (indexing == Indexing::U32) input.indices = std::span<const uint32_t>(indices32);

  state.topology = scene.topology;
  state.provoking_vertex = convention;
  Flavour::adjust(state);
  Rendered out{
      Framebuffer(scene.width, scene.height,
                  FramebufferLayout{.color_attachments = 2, .depth = false, .primitive_id = true}),
      {},
      vertex_of_element};
  Renderer renderer({.threads = 1});
  out.stats = renderer.draw<typename Flavour::Shader>(out.framebuffer, state, input, {});
  return out;
}

// Elements of primitive p, from the table's definitions (not from assemble_triangle).
std::array<uint32_t, 3> elements_of(Topology topology, uint32_t p) {
  switch (topology) {
    case Topology::TriangleList:
      return {3 * p, 3 * p + 1, 3 * p + 2};
    case Topology::TriangleStrip:
      return {p, p + 1, p + 2};
    case Topology::TriangleFan:
      return {0, p + 1, p + 2};
    case Topology::TrianglesAdjacency:
      return {6 * p, 6 * p + 2, 6 * p + 4};
    case Topology::TriangleStripAdjacency:
      return {2 * p, 2 * p + 2, 2 * p + 4};
  }
  return {};
}

uint32_t primitives_of(const Scene& scene) {
  const uint32_t n = uint32_t(scene.element.size());
  switch (scene.topology) {
    case Topology::TriangleList:
      return n / 3;
    case Topology::TrianglesAdjacency:
      return n / 6;
    case Topology::TriangleStripAdjacency:
      return (n - 4) / 2;
    default:
      return n - 2;
  }
}

// Per primitive: how many pixels certainly inside it were checked.
struct Checked {
  std::vector<uint32_t> pixels;
};

// For every pixel certainly inside primitive p (by the double-precision reference), the
// colour must be the table's provoking vertex's flat value bit for bit and the primitive
// id must be p. Reports the first wrong pixel per primitive.
Checked check_flat_and_id(const Scene& scene, const Rendered& rendered,
                          ProvokingVertex convention) {
  Checked checked;
  const uint32_t primitives = primitives_of(scene);
  for (uint32_t p = 0; p < primitives; ++p) {
    const std::array<uint32_t, 3> e = elements_of(scene.topology, p);
    const ReferenceTriangle reference(
        {scene.element[e[0]], scene.element[e[1]], scene.element[e[2]]}, scene.width, scene.height);
    const uint32_t provoking = expected_provoking_element(scene.topology, convention, p);
    const glm::vec4 expected = flat_value(rendered.vertex_of_element[provoking]);
    uint32_t pixels = 0;
    bool reported = false;
    for (uint32_t y = 0; y < scene.height; ++y) {
      for (uint32_t x = 0; x < scene.width; ++x) {
        if (reference.classify(x, y) != Cover::Inside) continue;
        ++pixels;
        const glm::vec4 color = rendered.framebuffer.color(x, y);
        const uint32_t id = rendered.framebuffer.primitive_id(x, y);
        if (!reported && (!same_bits(color, expected) || id != p)) {
          reported = true;
          ADD_FAILURE() << "primitive " << p << " pixel (" << x << ", " << y << "): colour ("
                        << color.x << ", " << color.y << ", " << color.z << ", " << color.w
                        << ") id " << id << "; expected element " << provoking << " (vertex id "
                        << rendered.vertex_of_element[provoking] << ") value (" << expected.x
                        << ", " << expected.y << ", " << expected.z << ", " << expected.w << ") id "
                        << p;
        }
      }
    }
    checked.pixels.push_back(pixels);
  }
  return checked;
}

glm::vec4 at_window(double x, double y, double w, const Scene& scene) {
  return testing::clip_from_window(x, y, 0.5, w, scene.width, scene.height);
}

// Six separate triangles in a 3 x 2 grid of 16-pixel cells. Odd triangles are clockwise
// (so setup's swap to counter-clockwise is exercised); `rotation` rotates every
// triangle's vertex order, moving the provoking vertex to another corner.
Scene list_scene(uint32_t rotation) {
  Scene scene{Topology::TriangleList, {}, rotation, 48, 32};
  for (uint32_t k = 0; k < 6; ++k) {
    const double cx = 16.0 * (k % 3), cy = 16.0 * (k / 3);
    std::array<glm::dvec2, 3> corner{glm::dvec2(cx + 2, cy + 2), glm::dvec2(cx + 14, cy + 3),
                                     glm::dvec2(cx + 5, cy + 14)};
    if (k % 2 == 1) std::swap(corner[1], corner[2]);
    for (uint32_t j = 0; j < 3; ++j) {
      const uint32_t c = (j + rotation) % 3;
      scene.element.push_back(at_window(corner[c].x, corner[c].y, 1.0 + 0.25 * c, scene));
    }
  }
  return scene;
}

// A zigzag strip of 8 elements (6 triangles); element e is zigzag vertex k = rotation + e,
// with even k at the top. Drawn from `first` = rotation, so the rotation shifts which
// geometric vertex each triangle's provoking vertex is and flips the whole strip's
// winding for odd rotations.
Scene strip_scene(uint32_t rotation) {
  Scene scene{Topology::TriangleStrip, {}, rotation, 64, 28};
  for (uint32_t e = 0; e < 8; ++e) {
    const uint32_t k = rotation + e;
    scene.element.push_back(
        at_window(4.0 + 6.0 * k, k % 2 == 0 ? 24.0 : 4.0, 1.0 + 0.5 * (k % 3), scene));
  }
  return scene;
}

// A fan of 8 elements (6 triangles of 40 degrees) around a hub at the centre; the rim
// starts at 120 * rotation degrees and runs clockwise for rotation 1.
Scene fan_scene(uint32_t rotation) {
  Scene scene{Topology::TriangleFan, {}, rotation, 64, 64};
  scene.element.push_back(at_window(32.0, 32.0, 1.5, scene));
  const double direction = rotation == 1 ? -1.0 : 1.0;
  for (uint32_t k = 0; k < 7; ++k) {
    const double angle = (120.0 * rotation + direction * 40.0 * k) * std::numbers::pi / 180.0;
    scene.element.push_back(at_window(32.0 + 28.0 * std::cos(angle), 32.0 + 28.0 * std::sin(angle),
                                      1.0 + 0.3 * k, scene));
  }
  return scene;
}

// `scene` with an adjacent vertex after each of its elements, far from every triangle
// (the framebuffer's top-right corner): as a list with adjacency, every triangle's
// vertices are elements 6i, 6i + 2 and 6i + 4; as a strip with adjacency, the even
// elements make the strip. A renderer that drew an adjacent vertex would move a corner.
Scene with_adjacency(Scene scene, Topology topology) {
  std::vector<glm::vec4> elements;
  for (const glm::vec4& e : scene.element) {
    elements.push_back(e);
    elements.push_back(at_window(scene.width - 1.0, scene.height - 1.0, 1.0, scene));
  }
  scene.topology = topology;
  scene.element = elements;
  return scene;
}

Scene scene_for(Topology topology, uint32_t rotation) {
  switch (topology) {
    case Topology::TrianglesAdjacency:
      return with_adjacency(list_scene(rotation), topology);
    case Topology::TriangleStripAdjacency:
      return with_adjacency(strip_scene(rotation), topology);
    case Topology::TriangleList:
      return list_scene(rotation);
    case Topology::TriangleStrip:
      return strip_scene(rotation);
    case Topology::TriangleFan:
      return fan_scene(rotation);
  }
  return list_scene(rotation);
}

// ---- assemble_triangle against the table ----

TEST(PrimitiveAssembly, PrimitiveCountFollowsGl) {
  // Lists ignore leftover elements; strips and fans make count - 2 triangles.
  // With adjacency: lists take 6 elements a triangle; strips make (count - 4) / 2
  // triangles from 6 elements on, an odd last element ignored (measured on llvmpipe).
  const std::array<uint32_t, 9> counts{0, 1, 2, 3, 5, 6, 7, 9, 13};
  const std::array<uint32_t, 9> list{0, 0, 0, 1, 1, 2, 2, 3, 4};
  const std::array<uint32_t, 9> strip{0, 0, 0, 1, 3, 4, 5, 7, 11};
  const std::array<uint32_t, 9> list_adjacency{0, 0, 0, 0, 0, 1, 1, 1, 2};
  const std::array<uint32_t, 9> strip_adjacency{0, 0, 0, 0, 0, 1, 1, 2, 4};
  for (size_t k = 0; k < counts.size(); ++k) {
    EXPECT_EQ(primitive_count(Topology::TriangleList, counts[k]), list[k]) << counts[k];
    EXPECT_EQ(primitive_count(Topology::TriangleStrip, counts[k]), strip[k]) << counts[k];
    EXPECT_EQ(primitive_count(Topology::TriangleFan, counts[k]), strip[k]) << counts[k];
    EXPECT_EQ(primitive_count(Topology::TrianglesAdjacency, counts[k]), list_adjacency[k])
        << counts[k];
    EXPECT_EQ(primitive_count(Topology::TriangleStripAdjacency, counts[k]), strip_adjacency[k])
        << counts[k];
  }
}

TEST(PrimitiveAssembly, ProvokingVertexAndWindingMatchTheTable) {
  for (Topology topology : kTopologies) {
    for (ProvokingVertex convention : kConventions) {
      for (uint32_t p = 0; p < 10; ++p) {
        SCOPED_TRACE(describe(topology, convention) + ", primitive " + std::to_string(p));
        const AssembledTriangle tri = assemble_triangle(topology, convention, p);
        ASSERT_LT(tri.provoking, 3u);
        EXPECT_EQ(tri.element[tri.provoking], expected_provoking_element(topology, convention, p));
        // The facing order must be the expected one up to a cyclic rotation (a rotation
        // keeps the winding; anything else flips it or drops a vertex).
        const std::array<uint32_t, 3> winding = expected_winding(topology, p);
        bool rotation_found = false;
        for (int r = 0; r < 3; ++r) {
          rotation_found |= tri.element[0] == winding[r] &&
                            tri.element[1] == winding[(r + 1) % 3] &&
                            tri.element[2] == winding[(r + 2) % 3];
        }
        EXPECT_TRUE(rotation_found) << "elements " << tri.element[0] << ", " << tri.element[1]
                                    << ", " << tri.element[2] << "; expected a rotation of "
                                    << winding[0] << ", " << winding[1] << ", " << winding[2];
      }
    }
  }
}

TEST(PrimitiveAssembly, TableSpotChecksInOneBasedNumbers) {
  // A few entries read straight off glProvokingVertex's table (1-based), as a guard against
  // an off-by-one shared by the table helper above and the library.
  const AssembledTriangle list_first =
      assemble_triangle(Topology::TriangleList, ProvokingVertex::First, 1);
  EXPECT_EQ(list_first.element[list_first.provoking] + 1, 4u);  // primitive 2: vertex 3 * 2 - 2
  const AssembledTriangle list_last =
      assemble_triangle(Topology::TriangleList, ProvokingVertex::Last, 1);
  EXPECT_EQ(list_last.element[list_last.provoking] + 1, 6u);  // primitive 2: vertex 3 * 2
  const AssembledTriangle strip_first =
      assemble_triangle(Topology::TriangleStrip, ProvokingVertex::First, 3);
  EXPECT_EQ(strip_first.element[strip_first.provoking] + 1, 4u);  // primitive 4: vertex 4
  const AssembledTriangle strip_last =
      assemble_triangle(Topology::TriangleStrip, ProvokingVertex::Last, 3);
  EXPECT_EQ(strip_last.element[strip_last.provoking] + 1, 6u);  // primitive 4: vertex 6
  const AssembledTriangle fan_first =
      assemble_triangle(Topology::TriangleFan, ProvokingVertex::First, 0);
  EXPECT_EQ(fan_first.element[fan_first.provoking] + 1, 2u);  // primitive 1: vertex 2, not the hub
  const AssembledTriangle fan_last =
      assemble_triangle(Topology::TriangleFan, ProvokingVertex::Last, 4);
  EXPECT_EQ(fan_last.element[fan_last.provoking] + 1, 7u);  // primitive 5: vertex 7
  const AssembledTriangle adjacency_first =
      assemble_triangle(Topology::TrianglesAdjacency, ProvokingVertex::First, 1);
  EXPECT_EQ(adjacency_first.element[adjacency_first.provoking] + 1, 7u);  // 6 * 2 - 5
  const AssembledTriangle adjacency_last =
      assemble_triangle(Topology::TrianglesAdjacency, ProvokingVertex::Last, 1);
  EXPECT_EQ(adjacency_last.element[adjacency_last.provoking] + 1, 11u);  // 6 * 2 - 1
  const AssembledTriangle strip_adjacency_first =
      assemble_triangle(Topology::TriangleStripAdjacency, ProvokingVertex::First, 2);
  EXPECT_EQ(strip_adjacency_first.element[strip_adjacency_first.provoking] + 1, 5u);  // 2 * 3 - 1
  const AssembledTriangle strip_adjacency_last =
      assemble_triangle(Topology::TriangleStripAdjacency, ProvokingVertex::Last, 1);
  EXPECT_EQ(strip_adjacency_last.element[strip_adjacency_last.provoking] + 1, 7u);  // 2 * 2 + 3
}

// ---- Rendering: every topology x convention x rotation x indexing ----

TEST(ProvokingVertex, EveryTopologyConventionRotationAndIndexing) {
  for (Topology topology : kTopologies) {
    for (uint32_t rotation = 0; rotation < 3; ++rotation) {
      const Scene scene = scene_for(topology, rotation);
      for (ProvokingVertex convention : kConventions) {
        for (Indexing indexing : kIndexings) {
          SCOPED_TRACE(describe(topology, convention) + ", rotation " + std::to_string(rotation) +
                       ", " + indexing_name(indexing));
          const Rendered rendered = render<OverrideFlat>(scene, convention, indexing);
          const Checked checked = check_flat_and_id(scene, rendered, convention);
          ASSERT_EQ(checked.pixels.size(), 6u);
          // Every triangle lies on screen with room to spare, so each must have been checked
          // on a good number of pixels, else the check above proved nothing.
          for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(checked.pixels[p], 10u) << "primitive " << p;
          EXPECT_EQ(rendered.stats.primitives_submitted, 6u);
          EXPECT_EQ(rendered.stats.clipped_primitives, 0u);
        }
      }
    }
  }
}

TEST(ProvokingVertex, CompileTimeFlatVaryingFollowsTheTableToo) {
  // The same checks through a shader that declares its varying flat, without an override.
  for (Topology topology : kTopologies) {
    const Scene scene = scene_for(topology, 2);
    for (ProvokingVertex convention : kConventions) {
      SCOPED_TRACE(describe(topology, convention));
      const Rendered rendered = render<CompileTimeFlat>(scene, convention, Indexing::U32);
      const Checked checked = check_flat_and_id(scene, rendered, convention);
      for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(checked.pixels[p], 10u) << "primitive " << p;
    }
  }
}

// Signed area of a clip-space triangle in window coordinates (all w > 0): > 0 is CCW.
double window_area(const glm::vec4& a, const glm::vec4& b, const glm::vec4& c) {
  const glm::dvec2 pa(a.x / double(a.w), a.y / double(a.w));
  const glm::dvec2 pb(b.x / double(b.w), b.y / double(b.w));
  const glm::dvec2 pc(c.x / double(c.w), c.y / double(c.w));
  return (pb.x - pa.x) * (pc.y - pa.y) - (pc.x - pa.x) * (pb.y - pa.y);
}

TEST(ProvokingVertex, StripOddTrianglesAreReversedSoAWellWoundStripIsAllFrontFacing) {
  // strip_scene(0) starts with a counter-clockwise triangle. Taken naively (v_i, v_i+1,
  // v_i+2) its odd triangles are clockwise: check that first, so the culling below really
  // depends on the reversal.
  const Scene ccw = strip_scene(0);
  for (uint32_t p = 0; p < 6; ++p) {
    const double area = window_area(ccw.element[p], ccw.element[p + 1], ccw.element[p + 2]);
    EXPECT_EQ(area > 0, p % 2 == 0) << "test geometry, primitive " << p;
  }
  // Back faces culled: all six triangles are front-facing and drawn.
  PipelineState cull_back;
  cull_back.rasterizer.cull = CullMode::Back;
  for (ProvokingVertex convention : kConventions) {
    SCOPED_TRACE(to_string(convention));
    const Rendered rendered = render<CompileTimeFlat>(ccw, convention, Indexing::None, cull_back);
    EXPECT_EQ(rendered.stats.culled_primitives, 0u);
    EXPECT_EQ(rendered.stats.rasterized_primitives, 6u);
    const Checked checked = check_flat_and_id(ccw, rendered, convention);
    for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(checked.pixels[p], 10u) << "primitive " << p;
    // gl_FrontFacing is true in every covered pixel.
    for (uint32_t y = 0; y < ccw.height; ++y) {
      for (uint32_t x = 0; x < ccw.width; ++x) {
        if (rendered.framebuffer.primitive_id(x, y) == kNoPrimitive) continue;
        ASSERT_EQ(rendered.framebuffer.color(x, y, 1).x, 1.0f) << x << "," << y;
      }
    }
  }
  // Front faces culled: nothing is left.
  PipelineState cull_front;
  cull_front.rasterizer.cull = CullMode::Front;
  const Rendered none =
      render<CompileTimeFlat>(ccw, ProvokingVertex::Last, Indexing::None, cull_front);
  EXPECT_EQ(none.stats.culled_primitives, 6u);
  EXPECT_EQ(none.stats.samples_passed, 0u);
  // The strip that starts clockwise (strip_scene(1)) is all back-facing: back culling
  // removes every triangle, and with glFrontFace(GL_CW) it is all front-facing again.
  const Scene cw = strip_scene(1);
  EXPECT_LT(window_area(cw.element[0], cw.element[1], cw.element[2]), 0.0) << "test geometry";
  const Rendered culled =
      render<CompileTimeFlat>(cw, ProvokingVertex::Last, Indexing::U16, cull_back);
  EXPECT_EQ(culled.stats.culled_primitives, 6u);
  EXPECT_EQ(culled.stats.samples_passed, 0u);
  PipelineState cw_front = cull_back;
  cw_front.rasterizer.front_face = FrontFace::Clockwise;
  const Rendered kept =
      render<CompileTimeFlat>(cw, ProvokingVertex::First, Indexing::U16, cw_front);
  EXPECT_EQ(kept.stats.culled_primitives, 0u);
  const Checked checked = check_flat_and_id(cw, kept, ProvokingVertex::First);
  for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(checked.pixels[p], 10u) << "primitive " << p;
}

// ---- Through the clipper ----

// Whether element e lies behind the near plane (z < -w).
bool behind_near(const Scene& scene, uint32_t e) {
  return scene.element[e].z < -scene.element[e].w;
}

// Runs the flat/id check, then counts the primitives whose provoking vertex was clipped
// away yet which left pixels on screen: the cases where a renderer that took the flat
// value from a vertex of the clipped polygon would go wrong.
uint32_t check_clipped(const Scene& scene, ProvokingVertex convention, Indexing indexing,
                       std::vector<uint32_t>* pixels_out = nullptr) {
  const Rendered rendered = render<CompileTimeFlat>(scene, convention, indexing);
  const Checked checked = check_flat_and_id(scene, rendered, convention);
  uint32_t provoking_clipped = 0;
  for (uint32_t p = 0; p < checked.pixels.size(); ++p) {
    const uint32_t provoking = expected_provoking_element(scene.topology, convention, p);
    if (behind_near(scene, provoking) && checked.pixels[p] > 0) ++provoking_clipped;
  }
  if (pixels_out) *pixels_out = checked.pixels;
  return provoking_clipped;
}

TEST(ProvokingVertex, StripClippedByTheNearPlaneKeepsFlatValuesAndPrimitiveIds) {
  // The zigzag of strip_scene with elements 2 and 5 pushed behind the near plane (z = -2.5 w,
  // w > 0): every triangle touches one of them and is clipped; the pieces left must keep
  // the original provoking vertex's value even where that vertex was cut away.
  Scene scene = strip_scene(0);
  for (uint32_t e = 0; e < scene.element.size(); ++e) {
    glm::vec4& v = scene.element[e];
    v.z = (e == 2 || e == 5) ? -2.5f * v.w : 0.2f * v.w;
  }
  for (ProvokingVertex convention : kConventions) {
    for (Indexing indexing : kIndexings) {
      SCOPED_TRACE(to_string(convention) + ", " + indexing_name(indexing));
      std::vector<uint32_t> pixels;
      EXPECT_EQ(check_clipped(scene, convention, indexing, &pixels), 2u);
      for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(pixels[p], 4u) << "primitive " << p;
    }
  }
}

TEST(ProvokingVertex, FanClippedByTheNearPlaneKeepsFlatValuesAndPrimitiveIds) {
  // Rim elements 2 and 5 behind the near plane: the four triangles that touch them are
  // clipped, two of them (per convention) losing their provoking vertex.
  Scene rim = fan_scene(0);
  for (uint32_t e = 0; e < rim.element.size(); ++e) {
    glm::vec4& v = rim.element[e];
    v.z = (e == 2 || e == 5) ? -3.0f * v.w : 0.1f * v.w;
  }
  // The hub behind the near plane instead: every triangle is clipped, the hub side cut off.
  Scene hub = fan_scene(1);
  for (uint32_t e = 0; e < hub.element.size(); ++e) {
    glm::vec4& v = hub.element[e];
    v.z = e == 0 ? -1.5f * v.w : 0.1f * v.w;
  }
  for (ProvokingVertex convention : kConventions) {
    for (Indexing indexing : kIndexings) {
      SCOPED_TRACE(to_string(convention) + ", " + indexing_name(indexing));
      std::vector<uint32_t> pixels;
      EXPECT_EQ(check_clipped(rim, convention, indexing, &pixels), 2u);
      for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(pixels[p], 10u) << "rim, primitive " << p;
      check_clipped(hub, convention, indexing, &pixels);
      for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(pixels[p], 10u) << "hub, primitive " << p;
    }
  }
}

// A strip reaching off both sides of a 40 x 24 viewport: the first and last vertices lie
// `reach` pixels to the left and right, level with the middle, so the first and last
// triangles are wedges cut by the viewport's edges:
//   v0 (-reach, 12), v1 (4, 2), v2 (4, 22), v3 (12, 2), v4 (20, 22), v5 (28, 2),
//   v6 (28, 22), v7 (40 + reach, 12).
Scene off_screen_strip(double reach) {
  Scene scene{Topology::TriangleStrip, {}, 0, 40, 24};
  const std::array<glm::dvec2, 8> window{
      glm::dvec2(-reach, 12), glm::dvec2(4, 2),  glm::dvec2(4, 22),  glm::dvec2(12, 2),
      glm::dvec2(20, 22),     glm::dvec2(28, 2), glm::dvec2(28, 22), glm::dvec2(40 + reach, 12)};
  for (uint32_t k = 0; k < 8; ++k)
    scene.element.push_back(at_window(window[k].x, window[k].y, k % 2 ? 2.0 : 1.0, scene));
  return scene;
}

TEST(ProvokingVertex, StripPartlyOffScreenWithFlatShading) {
  // piglit's case (llvmpipe once lost the provoking vertex here). First with the outer
  // vertices 40 pixels off screen (inside the guard band: not clipped, only scissored),
  // then 10^8 pixels off (beyond the guard band: the first and last triangles go through
  // the x/y clipper).
  for (double reach : {40.0, 1e8}) {
    const Scene scene = off_screen_strip(reach);
    for (ProvokingVertex convention : kConventions) {
      for (Indexing indexing : kIndexings) {
        SCOPED_TRACE("reach " + std::to_string(reach) + ", " + to_string(convention) + ", " +
                     indexing_name(indexing));
        const Rendered rendered = render<CompileTimeFlat>(scene, convention, indexing);
        const Checked checked = check_flat_and_id(scene, rendered, convention);
        for (uint32_t p = 0; p < 6; ++p) EXPECT_GE(checked.pixels[p], 10u) << "primitive " << p;
        EXPECT_EQ(rendered.stats.clipping_input_primitives, 6u);
        EXPECT_EQ(rendered.stats.clipped_primitives, reach > 1e6 ? 2u : 0u);
      }
    }
  }
}

}  // namespace
}  // namespace shadelab
