// Output variables for interpolation, checked against values computed here: the overdraw
// count against the textbook coverage rule, the quad masks of the winning fragment against
// coverage and the depth order worked out per lane, the provoking vertex against GL's table
// (the last or first index of each listed triangle), 1/w against the double-precision plane
// of 1/w over the snapped window triangle, the frame-wide interpolation error against
// exact barycentrics from integer edge functions, and the sample outputs (coverage per
// sample, the centroid, the interpolation position) against a double-precision projection
// of a quad's corners tested at the standard sample positions.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <random>
#include <type_traits>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <glm/gtc/matrix_transform.hpp>

#include "reference_raster.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/debug_views.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::clip_from_fixed;
using testing::FixedPoint;
using testing::reference_covers;
using testing::ScalarDraw;
using testing::snap;
using testing::ThreeQualifierShader;

// The NDC depth of window depth z in the depth range [0, 1].
float ndc_depth(double z) {
  return float(2.0 * z - 1.0);
}

TEST(OutputVariables, OverdrawCountsEveryCoveredFragmentWhateverTheDepthTest) {
  // Random triangles at random depths, with the depth test on: many fragments fail it, and
  // each still counts where the rasterizer generated it.
  constexpr int kSize = 64;
  std::mt19937 random(5);
  std::uniform_int_distribution<int64_t> coordinate(-4 * 256, (kSize + 4) * 256);
  std::uniform_real_distribution<double> depth(0.05, 0.95);
  std::vector<FixedPoint> vertices;
  std::vector<glm::vec4> clip;
  for (int t = 0; t < 60; ++t) {
    const double z = depth(random);
    for (int v = 0; v < 3; ++v) {
      vertices.push_back({coordinate(random), coordinate(random)});
      clip.push_back(clip_from_fixed(vertices.back(), kSize, ndc_depth(z)));
    }
  }
  const std::vector<int> expected = testing::reference_coverage(vertices, kSize, kSize);
  const ScalarDraw draw(clip);
  PipelineState state;
  state.depth.test = true;
  for (const RendererOptions options :
       {RendererOptions{.threads = 1}, RendererOptions{.threads = 2, .tile_size = 16}}) {
    Renderer renderer(options);
    Framebuffer framebuffer(kSize, kSize, {.color_attachments = 1, .overdraw = true});
    renderer.clear(framebuffer, {.depth = 1.0f, .fragment_counts = true});
    const DrawStatistics statistics =
        renderer.draw<ThreeQualifierShader>(framebuffer, state, draw.input, {});
    int mismatches = 0;
    uint64_t sum = 0;
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        sum += framebuffer.overdraw(x, y);
        if (int(framebuffer.overdraw(x, y)) != expected[size_t(y) * kSize + x] && ++mismatches < 5)
          ADD_FAILURE() << "pixel (" << x << ", " << y << "): " << framebuffer.overdraw(x, y)
                        << ", reference " << expected[size_t(y) * kSize + x];
      }
    EXPECT_EQ(mismatches, 0);
    // The depth test rejected some; the count holds them too.
    EXPECT_GT(statistics.early_depth_rejects, 0u);
    EXPECT_EQ(sum, statistics.fragment_shader_invocations + statistics.early_depth_rejects);
    // A second draw adds to the counts, a clear resets them.
    renderer.draw<ThreeQualifierShader>(framebuffer, state, draw.input, {});
    EXPECT_EQ(int(framebuffer.overdraw(kSize / 2, kSize / 2)),
              2 * expected[size_t(kSize / 2) * kSize + kSize / 2]);
    renderer.clear(framebuffer, {.fragment_counts = true});
    EXPECT_EQ(framebuffer.overdraw(kSize / 2, kSize / 2), 0u);
  }
}

TEST(OutputVariables, QuadMasksAreTheWinningFragmentsCoverageAndHelpers) {
  // Three draws on a 16x16 target, each a single triangle at its own depth:
  //   A (z 0.5) covers most of the target;
  //   B (z 0.3) a smaller triangle in front of A;
  //   C (z 0.4) overlaps B, behind it and in front of A.
  // Where C wins, the lanes of its quad that it covers but B hides fail the early depth
  // test and run as helpers, as do the lanes it does not cover.
  constexpr int kSize = 16;
  struct Triangle {
    std::array<FixedPoint, 3> v;
    double z;
  };
  const std::array<Triangle, 3> triangles{{
      {{snap(-2.0, -1.0), snap(18.0, 0.3), snap(3.1, 17.7)}, 0.5},
      {{snap(3.3, 2.2), snap(10.6, 4.1), snap(5.2, 11.4)}, 0.3},
      {{snap(6.1, 3.7), snap(13.9, 9.2), snap(4.4, 13.8)}, 0.4},
  }};
  Renderer renderer({.threads = 2, .tile_size = 8});
  Framebuffer framebuffer(kSize, kSize, {.color_attachments = 1, .quad_masks = true});
  renderer.clear(framebuffer, {.depth = 1.0f, .fragment_counts = true});
  PipelineState state;
  state.depth.test = true;
  for (const Triangle& t : triangles) {
    const float z = ndc_depth(t.z);
    const ScalarDraw draw({clip_from_fixed(t.v[0], kSize, z), clip_from_fixed(t.v[1], kSize, z),
                           clip_from_fixed(t.v[2], kSize, z)});
    renderer.draw<ThreeQualifierShader>(framebuffer, state, draw.input, {});
  }
  auto covers = [&](size_t t, int x, int y) {
    const auto& v = triangles[t].v;
    return reference_covers(v[0], v[1], v[2], x, y);
  };
  // The nearest triangle covering each pixel (the depths are distinct), or -1.
  auto winner = [&](int x, int y) {
    int best = -1;
    for (size_t t = 0; t < triangles.size(); ++t)
      if (covers(t, x, y) && (best < 0 || triangles[t].z < triangles[size_t(best)].z))
        best = int(t);
    return best;
  };
  int checked_helper_from_depth = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      SCOPED_TRACE("pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      const int w = winner(x, y);
      if (w < 0) {
        EXPECT_EQ(framebuffer.quad_coverage(x, y), 0u);
        EXPECT_EQ(framebuffer.helper_mask(x, y), 0u);
        continue;
      }
      // The winner's quad, lane by lane: covered, and live when nothing drawn before it
      // that covers the lane is nearer (the early depth test as it ran).
      uint32_t coverage = 0, live = 0;
      const int qx = x & ~1, qy = y & ~1;
      for (int lane = 0; lane < 4; ++lane) {
        const int lx = qx + (lane & 1), ly = qy + (lane >> 1);
        if (lx >= kSize || ly >= kSize || !covers(size_t(w), lx, ly)) continue;
        coverage |= 1u << lane;
        bool hidden = false;
        for (int before = 0; before < w; ++before)
          hidden = hidden || (covers(size_t(before), lx, ly) &&
                              triangles[size_t(before)].z < triangles[size_t(w)].z);
        if (!hidden) live |= 1u << lane;
      }
      EXPECT_EQ(framebuffer.quad_coverage(x, y), coverage);
      EXPECT_EQ(framebuffer.helper_mask(x, y), ~live & 0xFu);
      EXPECT_TRUE(coverage & quad_lane_bit(x, y));
      if ((coverage & ~live) != 0) ++checked_helper_from_depth;
    }
  }
  // The scene was built so that some of C's winning quads have depth-rejected lanes.
  EXPECT_GT(checked_helper_from_depth, 0);
}

// The uniforms the debugging views read: only the model-view-projection matters here.
shaders::ShadingUniforms uniforms_with(const glm::mat4& model_view_projection) {
  shaders::ShadingUniforms uniforms;
  uniforms.model_view_projection = model_view_projection;
  return uniforms;
}

TEST(OutputVariables, InverseWIsThePlaneOfOneOverWInWindowSpace) {
  // One triangle at three distances under a perspective projection; at every covered
  // pixel gl_FragCoord.w must be the screen-space interpolation of 1/w_i, computed here in
  // double from the snapped window vertices.
  constexpr uint32_t kSize = 32;
  const glm::mat4 projection = glm::perspective(glm::radians(60.0f), 1.0f, 0.5f, 20.0f);
  const std::vector<float> positions{-1.5f, -1.2f, -2.0f, 3.0f, -1.0f, -6.0f, 0.2f, 4.0f, -9.0f};
  const VertexAttribute attribute{positions, 3};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 3;
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize, {.color_attachments = 1, .primitive_id = true});
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .primitive_id = kNoPrimitive});
  renderer.draw<shaders::InverseWShader>(framebuffer, PipelineState{}, input,
                                         uniforms_with(projection));
  // The window vertices in double, snapped as the rasterizer snaps (1/256 pixel).
  std::array<FixedPoint, 3> v;
  std::array<double, 3> inv_w;
  for (int i = 0; i < 3; ++i) {
    const glm::dvec4 clip =
        glm::dmat4(projection) *
        glm::dvec4(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], 1.0);
    v[size_t(i)] =
        snap((clip.x / clip.w * 0.5 + 0.5) * kSize, (clip.y / clip.w * 0.5 + 0.5) * kSize);
    inv_w[size_t(i)] = 1.0 / clip.w;
  }
  const double area = double(testing::orient(v[0], v[1], v[2]));
  int covered = 0;
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      if (framebuffer.primitive_id(x, y) == kNoPrimitive) continue;
      ++covered;
      const FixedPoint p{int64_t(x) * 256 + 128, int64_t(y) * 256 + 128};
      const double b0 = double(testing::orient(v[1], v[2], p)) / area;
      const double b1 = double(testing::orient(v[2], v[0], p)) / area;
      const double b2 = double(testing::orient(v[0], v[1], p)) / area;
      const double expected = b0 * inv_w[0] + b1 * inv_w[1] + b2 * inv_w[2];
      EXPECT_NEAR(framebuffer.color(x, y).r, expected, 1e-6 * expected)
          << "pixel (" << x << ", " << y << ")";
    }
  }
  EXPECT_GT(covered, 100);
}

TEST(OutputVariables, ProvokingVertexIsGlsChoiceForListsStripsAndFans) {
  // Indexed strips and fans of four triangles over a 32x32 target: each pixel's provoking
  // vertex id must be the index docs/gl-rules.md's table names for its primitive.
  constexpr uint32_t kSize = 32;
  // Six vertices along two rows, ids scrambled by the index buffer.
  const std::vector<float> positions{-0.9f, -0.9f, 0.0f, -0.9f, 0.9f,  0.0f, -0.3f, -0.9f, 0.0f,
                                     -0.3f, 0.9f,  0.0f, 0.3f,  -0.9f, 0.0f, 0.3f,  0.9f,  0.0f};
  const std::vector<uint32_t> strip{5, 2, 0, 3, 1, 4};  // any order: the ids are what counts
  const VertexAttribute attribute{positions, 3};
  for (const Topology topology :
       {Topology::TriangleList, Topology::TriangleStrip, Topology::TriangleFan}) {
    for (const ProvokingVertex convention : {ProvokingVertex::First, ProvokingVertex::Last}) {
      DrawInput input;
      input.attributes = std::span(&attribute, 1);
      input.indices = IndexBuffer(std::span<const uint32_t>(strip));
      input.count = uint32_t(strip.size());
      PipelineState state;
      state.topology = topology;
      state.provoking_vertex = convention;
      Renderer renderer({.threads = 2, .tile_size = 16});
      Framebuffer framebuffer(kSize, kSize, {.color_attachments = 1, .primitive_id = true});
      renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .primitive_id = kNoPrimitive});
      renderer.draw<shaders::ProvokingVertexShader>(framebuffer, state, input,
                                                    uniforms_with(glm::mat4(1.0f)));
      // docs/gl-rules.md: list triangle i is (3i, 3i+1, 3i+2), provoking 3i or 3i+2; strip
      // triangle i is (i, i+1, i+2) with first i and last i+2; fan triangle i is
      // (0, i+1, i+2) with first i+1 and last i+2.
      auto provoking_position = [&](uint32_t i) {
        switch (topology) {
          case Topology::TriangleList:
            return convention == ProvokingVertex::First ? 3 * i : 3 * i + 2;
          case Topology::TriangleStrip:
            return convention == ProvokingVertex::First ? i : i + 2;
          case Topology::TriangleFan:
            return convention == ProvokingVertex::First ? i + 1 : i + 2;
          default:  // the adjacency topologies are not drawn here
            return 0u;
        }
      };
      int covered = 0;
      for (uint32_t y = 0; y < kSize; ++y)
        for (uint32_t x = 0; x < kSize; ++x) {
          const uint32_t primitive = framebuffer.primitive_id(x, y);
          if (primitive == kNoPrimitive) continue;
          ++covered;
          EXPECT_EQ(framebuffer.color(x, y).r, float(strip[provoking_position(primitive)]))
              << "pixel (" << x << ", " << y << "), primitive " << primitive;
        }
      EXPECT_GT(covered, 50);
    }
  }
}

// One channel of an EXR read back as `T` (float, or uint32 for the integer outputs),
// row-major in image rows (top first).
template <class T>
std::vector<T> read_channel(const std::filesystem::path& path, int channel = 0) {
  const OIIO::TypeDesc type =
      std::is_same_v<T, float> ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT32;
  OIIO::ImageBuf image(path.string());
  // Read as stored: by default OpenImageIO converts to float.
  EXPECT_TRUE(image.read(0, 0, true, type)) << path;
  EXPECT_EQ(image.spec().format, type) << path;
  const OIIO::ImageSpec& spec = image.spec();
  std::vector<T> values(size_t(spec.width) * spec.height);
  OIIO::ROI roi = image.roi();
  roi.chbegin = channel;
  roi.chend = channel + 1;
  EXPECT_TRUE(image.get_pixels(roi, type, values.data()));
  return values;
}

class SceneOutputVariables : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = std::filesystem::temp_directory_path() /
              ("shadelab-aov-" + std::to_string(::getpid()) + "-" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(folder_);
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }
  std::filesystem::path folder_;
};

TEST_F(SceneOutputVariables, ProvokingVertexInverseWOverdrawAndMasksAsFiles) {
  // A sphere under a perspective camera, every output variable asked for at once; each file
  // is checked against what the render's own buffers and the mesh say.
  const std::string text = R"({
    "resolution": [96, 64],
    "camera": {"eye": [0, 0.5, 3], "target": [0, 0, 0], "fovy": 45, "near": 0.5, "far": 20},
    "pipeline": {"provoking": "first", "depth_test": true},
    "objects": [{"name": "ball", "mesh": {"procedural": "sphere", "radius": 1,
                 "stacks": 12, "slices": 16}}]
  })";
  std::vector<std::string> overrides;
  for (const char* name :
       {"provoking_vertex", "inverse_w", "overdraw", "quad_coverage", "helper_mask"})
    overrides.push_back(std::string("outputs.aovs.") + name + "=\"" +
                        (folder_ / (std::string(name) + ".exr")).string() + "\"");
  overrides.push_back("outputs.aovs.primitive_id=\"" + (folder_ / "id.exr").string() + "\"");
  overrides.push_back("outputs.aovs.depth=\"" + (folder_ / "z.exr").string() + "\"");
  const scene::Scene scene = scene::parse_scene(text, "sphere.json", folder_, overrides);
  Renderer renderer({.threads = 2});
  const scene::RenderResult result = scene::render_and_write(scene, renderer);
  const Mesh mesh = scene::build_mesh(scene.objects[0].mesh);

  const auto provoking = read_channel<uint32_t>(folder_ / "provoking_vertex.exr");
  const auto inverse_w = read_channel<float>(folder_ / "inverse_w.exr");
  const auto overdraw = read_channel<uint32_t>(folder_ / "overdraw.exr");
  const auto coverage = read_channel<uint32_t>(folder_ / "quad_coverage.exr");
  const auto helpers = read_channel<uint32_t>(folder_ / "helper_mask.exr");
  const auto ids = read_channel<uint32_t>(folder_ / "id.exr");
  const auto depth = read_channel<float>(folder_ / "z.exr");
  // Under a perspective projection z_clip = a z_eye + b and w = -z_eye, so the window
  // depth is affine in 1/w: z_ndc = -a + b / w. 1/w is solved for here from the depth
  // buffer, in double.
  const glm::dmat4 p(scene.camera.projection);
  const double a = p[2][2], b = p[3][2];
  int covered = 0;
  uint64_t overdraw_sum = 0;
  for (uint32_t row = 0; row < scene.height; ++row) {
    for (uint32_t x = 0; x < scene.width; ++x) {
      const size_t i = size_t(row) * scene.width + x;
      overdraw_sum += overdraw[i];
      SCOPED_TRACE("image pixel (" + std::to_string(x) + ", " + std::to_string(row) + ")");
      if (ids[i] == kNoPrimitive) {
        EXPECT_EQ(provoking[i], scene::kNoVertex);
        EXPECT_EQ(coverage[i], 0u);
        continue;
      }
      ++covered;
      ASSERT_LT(ids[i], mesh.indices.size() / 3);
      // FIRST: a listed triangle's first index.
      EXPECT_EQ(provoking[i], mesh.indices[3 * size_t(ids[i])]);
      // z_ndc = (a z_e + b) / -z_e = -a + b / w  =>  1/w = (z_ndc + a) / b.
      const double z_ndc = 2.0 * double(depth[i]) - 1.0;
      const double expected_inv_w = (z_ndc + a) / b;
      EXPECT_NEAR(inverse_w[i], expected_inv_w, 1e-5 * expected_inv_w);
      // The winning pixel's own lane is covered and not a helper; the rest of its quad
      // is either.
      const uint32_t own = quad_lane_bit(x, scene.height - 1 - row);
      EXPECT_TRUE(coverage[i] & own);
      EXPECT_FALSE(helpers[i] & own);
      EXPECT_GE(overdraw[i], 1u);
      // The same values as the render's framebuffer.
      const uint32_t wy = scene.height - 1 - row;
      EXPECT_EQ(coverage[i], result.framebuffer.quad_coverage(x, wy));
      EXPECT_EQ(helpers[i], result.framebuffer.helper_mask(x, wy));
    }
  }
  EXPECT_GT(covered, 1000);
  // Every generated fragment counted once: the shaded ones and the early depth rejects.
  EXPECT_EQ(overdraw_sum,
            result.statistics.fragment_shader_invocations + result.statistics.early_depth_rejects);
}

TEST(SceneInterpolationError, MatchesExactBarycentricsFromIntegerEdges) {
  // A plane mapped exactly onto the window grid of a 60x60 image (vertices every 15
  // pixels: on the fixed-point grid, so nothing is rounded before setup), drawn with the
  // screen-barycentric view: every colour channel is a float barycentric, and its exact
  // value is a ratio of integer edge functions computed here.
  const std::string text = R"({
    "resolution": [60, 60],
    "camera": {"view": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
               "projection": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]},
    "objects": [{"name": "grid",
                 "mesh": {"procedural": "plane", "width": 2, "depth": 2, "subdivisions": [4, 4]},
                 "transform": {"matrix": [1,0,0,0, 0,0,1,0, 0,-1,0,0, 0,0,0,1]},
                 "shader": {"name": "screen-barycentric"}}]
  })";
  const scene::Scene scene = scene::parse_scene(text, "grid.json", ".");
  Renderer renderer({.threads = 2, .tile_size = 16});
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  const scene::RenderResult render = scene::render_scene(scene, renderer, meshes);
  const scene::InterpolationError measured =
      scene::measure_interpolation_error(scene, renderer, meshes);
  ASSERT_EQ(measured.max_error.size(), size_t(60) * 60);

  const Mesh& mesh = meshes.meshes[0];
  auto window_vertex = [&](uint32_t index) {
    // (x, y, z) -> (x, -z) in NDC, then to the 60x60 window: exact in double.
    const double x = mesh.positions[3 * index], z = mesh.positions[3 * index + 2];
    return FixedPoint{int64_t((x + 1.0) * 30.0 * 256.0), int64_t((-z + 1.0) * 30.0 * 256.0)};
  };
  double largest = 0;
  int64_t most_ulps = 0;
  for (uint32_t y = 0; y < 60; ++y) {
    for (uint32_t x = 0; x < 60; ++x) {
      const uint32_t primitive = render.framebuffer.primitive_id(x, y);
      ASSERT_NE(primitive, kNoPrimitive);  // the plane fills the image
      std::array<FixedPoint, 3> v;
      for (int i = 0; i < 3; ++i) v[size_t(i)] = window_vertex(mesh.indices[3 * primitive + i]);
      const FixedPoint p{int64_t(x) * 256 + 128, int64_t(y) * 256 + 128};
      const double area = double(testing::orient(v[0], v[1], v[2]));
      const std::array<double, 3> exact{double(testing::orient(v[1], v[2], p)) / area,
                                        double(testing::orient(v[2], v[0], p)) / area,
                                        double(testing::orient(v[0], v[1], p)) / area};
      const glm::vec4 color = render.framebuffer.color(x, y);
      double error = 0;
      int64_t ulps = 0;
      for (int k = 0; k < 3; ++k) {
        error = std::max(error, std::abs(double(color[k]) - exact[size_t(k)]));
        // Both are >= 0 inside the triangle: float bit patterns order like the values.
        ulps = std::max(ulps, std::abs(int64_t(std::bit_cast<int32_t>(color[k])) -
                                       int64_t(std::bit_cast<int32_t>(float(exact[size_t(k)])))));
      }
      const size_t i = size_t(y) * 60 + x;
      EXPECT_EQ(measured.max_error[i], float(error)) << "pixel (" << x << ", " << y << ")";
      EXPECT_EQ(measured.max_ulps[i], float(ulps)) << "pixel (" << x << ", " << y << ")";
      largest = std::max(largest, error);
      most_ulps = std::max(most_ulps, ulps);
    }
  }
  // The float path is not exact here (1 / (2 * 225 * 2^16) has no float), and the report
  // names the maxima.
  EXPECT_GT(largest, 0.0);
  EXPECT_EQ(measured.largest_error.error, largest);
  EXPECT_EQ(measured.largest_ulps.ulps, most_ulps);
  EXPECT_EQ(measured.largest_error.component.substr(0, 12), "barycentric.");
  EXPECT_EQ(measured.fragments, render.statistics.fragment_shader_invocations);
}

TEST(SceneInterpolationError, FlatAndConstantVaryingsAreExact) {
  // Flat shading hands every fragment the provoking value, bit for bit: error 0 anywhere.
  const scene::Scene scene = scene::parse_scene(R"({
    "resolution": [64, 48],
    "objects": [{"name": "box", "mesh": {"procedural": "cube"},
                 "transform": {"rotate": {"angle": 30, "axis": [1, 1, 0]}, "scale": 2.5},
                 "shader": {"name": "diffuse", "flat": true}}]
  })",
                                                "flat.json", ".");
  Renderer renderer({.threads = 2});
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  const scene::InterpolationError measured =
      scene::measure_interpolation_error(scene, renderer, meshes);
  EXPECT_GT(measured.fragments, 500u);
  EXPECT_EQ(measured.largest_error.error, 0.0);
  EXPECT_EQ(measured.largest_ulps.ulps, 0);
  EXPECT_EQ(*std::max_element(measured.max_error.begin(), measured.max_error.end()), 0.0f);
}

// A 2 x 2 plane, turned about y and seen from above at an angle, at 4x: its window quad in
// double precision decides each sample's coverage, and so the centroid, where no edge
// passes within 1/1000 pixel of a sample and no diagonal through the pixel splits the
// visible fragment from its neighbour.
TEST(SceneSampleOutputs, CoverageCentroidAndPositionAgainstTheProjectedQuad) {
  const scene::Scene scene = scene::parse_scene(R"({
    "resolution": [40, 32], "samples": 4,
    "camera": {"eye": [0, 2.5, 3.2], "target": [0, 0, 0], "fovy": 45},
    "pipeline": {"qualifiers": {"eye_position": "centroid", "eye_normal": "centroid"}},
    "objects": [{"mesh": {"procedural": "plane", "width": 2, "depth": 2, "subdivisions": [1, 1]},
                 "transform": {"rotate": {"angle": 17, "axis": [0, 1, 0]}},
                 "shader": {"name": "phong"}}]
  })",
                                                "plane.json", ".");
  Renderer renderer({.threads = 2});
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  const scene::SampleView view = scene::measure_samples(scene, renderer, meshes);
  // The plane's corners in window coordinates, in order around it.
  const glm::dmat4 to_clip = glm::dmat4(scene.camera.projection) * glm::dmat4(scene.camera.view) *
                             glm::dmat4(scene.objects[0].model);
  std::vector<glm::dvec2> corner;
  for (const auto& [x, z] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}) {
    const glm::dvec4 clip = to_clip * glm::dvec4(x, 0.0, z, 1.0);
    corner.push_back(
        {(clip.x / clip.w + 1) / 2 * scene.width, (clip.y / clip.w + 1) / 2 * scene.height});
  }
  // Signed distances from the quad's edges (positive inside, whichever the winding) and from
  // its diagonals.
  const auto distance = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 p) {
    const glm::dvec2 d = b - a;
    return (d.x * (p.y - a.y) - d.y * (p.x - a.x)) / std::hypot(d.x, d.y);
  };
  const double winding = distance(corner[0], corner[1], corner[2]) > 0 ? 1.0 : -1.0;
  const double positions[4][2] = {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}};
  int checked = 0, partial = 0;
  for (uint32_t y = 0; y < scene.height; ++y)
    for (uint32_t x = 0; x < scene.width; ++x) {
      uint32_t expected = 0;
      bool clear = true;
      for (uint32_t s = 0; s < 4; ++s) {
        const glm::dvec2 p(x + positions[s][0], y + positions[s][1]);
        bool inside = true;
        for (int e = 0; e < 4; ++e) {
          const double d = winding * distance(corner[e], corner[(e + 1) % 4], p);
          clear = clear && std::abs(d) > 1e-3;
          inside = inside && d > 0;
        }
        expected |= inside ? 1u << s : 0u;
      }
      const glm::dvec2 centre(x + 0.5, y + 0.5);
      const bool near_diagonal = std::abs(distance(corner[0], corner[2], centre)) < 0.8 ||
                                 std::abs(distance(corner[1], corner[3], centre)) < 0.8;
      if (!clear) continue;
      ++checked;
      const size_t pixel = size_t(y) * scene.width + x;
      EXPECT_EQ(view.coverage[pixel], expected) << x << ", " << y;
      if (expected == 0) {
        EXPECT_EQ(view.centroid[pixel], scene::kNoVertex) << x << ", " << y;
        EXPECT_EQ(view.position[2 * pixel], -1.0f);
        continue;
      }
      if (near_diagonal) continue;
      const uint32_t centroid = expected == 0xFu ? 0u : uint32_t(std::countr_zero(expected)) + 1;
      partial += centroid != 0 ? 1 : 0;
      EXPECT_EQ(view.centroid[pixel], centroid) << x << ", " << y;
      const float px = centroid == 0 ? 0.5f : float(positions[centroid - 1][0]);
      const float py = centroid == 0 ? 0.5f : float(positions[centroid - 1][1]);
      EXPECT_EQ(view.position[2 * pixel], px) << x << ", " << y;
      EXPECT_EQ(view.position[2 * pixel + 1], py) << x << ", " << y;
    }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(partial, 25);  // partly covered pixels with a sample centroid
}

}  // namespace
}  // namespace shadelab
