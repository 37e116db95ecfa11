// Bit-identical output for every thread count and tile size: the same scene, rendered
// with 1, 2, 4 and 8 threads and tile sizes 8, 24, 64 and 256, gives the same colour,
// depth and primitive-id bytes. The scene mixes what could expose an ordering bug:
// depth-tested lit geometry, blended overlapping triangles drawn without depth test
// (order-dependent results), near-plane-clipped triangles, and big and tiny triangles.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/mesh/procedural.h"
#include "shadelab/shaders/phong.h"
#include "test_support.h"

namespace shadelab {
namespace {

constexpr uint32_t kWidth = 203, kHeight = 157;  // not multiples of any tile size

struct Images {
  std::vector<glm::vec4> color;
  std::vector<float> depth;
  std::vector<uint32_t> primitive_id;
  DrawStatistics stats;
};

Images render_scene(RendererOptions options) {
  Renderer renderer(options);
  Framebuffer framebuffer(kWidth, kHeight,
                          {.color_attachments = 1, .depth = true, .primitive_id = true});
  framebuffer.clear_color(glm::vec4(0.1f, 0.2f, 0.3f, 1.0f));
  Images images;

  // 1. A lit sphere, depth tested, partly through the near plane.
  const Mesh sphere = make_uv_sphere(1.0f, 40, 40);
  const std::vector<VertexAttribute> attributes = sphere.attributes();
  shaders::ShadingUniforms phong;
  const glm::mat4 projection =
      glm::perspective(glm::radians(60.0f), float(kWidth) / kHeight, 0.5f, 10.0f);
  phong.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(0.2f, 0.0f, -1.3f));
  phong.normal_matrix = glm::mat3(glm::transpose(glm::inverse(phong.model_view)));
  phong.model_view_projection = projection * phong.model_view;
  phong.light.position = glm::vec4(2.0f, 3.0f, 1.0f, 1.0f);
  PipelineState lit;
  lit.depth.test = true;
  lit.rasterizer.cull = CullMode::Back;
  const DrawInput input = indexed_draw(attributes, sphere.indices);
  images.stats += renderer.draw<shaders::PhongPerFragmentShader<>>(framebuffer, lit, input, phong);

  // 2. Random overlapping translucent triangles, blended in primitive order (the result
  //    depends on that order), some tiny, some larger than the screen.
  std::mt19937 random(42);
  std::uniform_real_distribution<float> coordinate(-1.5f, 1.5f), unit(0.0f, 1.0f),
      tiny(-0.01f, 0.01f);
  std::vector<float> positions, colors;
  for (int t = 0; t < 400; ++t) {
    const float cx = coordinate(random), cy = coordinate(random);
    for (int k = 0; k < 3; ++k) {
      const bool small = t % 2 == 0;
      positions.insert(positions.end(), {small ? cx + tiny(random) : coordinate(random),
                                         small ? cy + tiny(random) : coordinate(random),
                                         unit(random) * 2 - 1, 1.0f});
      colors.insert(colors.end(), {unit(random), unit(random), unit(random), 0.5f});
    }
  }
  const std::array<VertexAttribute, 2> blended_attributes{VertexAttribute{positions, 4},
                                                          VertexAttribute{colors, 4}};
  PipelineState blend;
  blend.blend.enabled = true;
  blend.blend.src_rgb = BlendFactor::SrcAlpha;
  blend.blend.dst_rgb = BlendFactor::OneMinusSrcAlpha;
  DrawInput blended;
  blended.attributes = blended_attributes;
  blended.count = uint32_t(positions.size() / 4);
  images.stats += renderer.draw<shaders::VertexColorShader>(framebuffer, blend, blended, {});

  images.color.assign(framebuffer.color_data(),
                      framebuffer.color_data() + framebuffer.pixel_count());
  images.depth.assign(framebuffer.depth_data(),
                      framebuffer.depth_data() + framebuffer.pixel_count());
  images.primitive_id.assign(framebuffer.primitive_id_data(),
                             framebuffer.primitive_id_data() + framebuffer.pixel_count());
  return images;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(Determinism, BitIdenticalAcrossThreadCountsAndTileSizes) {
  const Images reference = render_scene({.threads = 1, .tile_size = 64});
  // The scene must actually draw: the sphere and the triangles cover most of the image.
  size_t drawn = 0;
  for (uint32_t id : reference.primitive_id) drawn += id != kNoPrimitive;
  ASSERT_GT(drawn, size_t(kWidth) * kHeight / 2);
  ASSERT_GT(reference.stats.clipped_primitives, 0u) << "the scene should exercise the clipper";
  ASSERT_GT(reference.stats.multi_triangle_batch_lanes, 0u);

  for (uint32_t tile_size : {8u, 24u, 64u, 256u}) {
    // The lanes shaded in batches of several triangles depend on the tile size (a batch
    // ends at its tile's edge), not on the thread count: 1 thread's, at this tile size.
    uint64_t multi_triangle_lanes = 0;
    for (uint32_t threads : {1u, 2u, 4u, 8u}) {
      SCOPED_TRACE(::testing::Message() << threads << " threads, tile size " << tile_size);
      const Images images = render_scene({.threads = threads, .tile_size = tile_size});
      if (threads == 1) multi_triangle_lanes = images.stats.multi_triangle_batch_lanes;
      EXPECT_EQ(images.stats.multi_triangle_batch_lanes, multi_triangle_lanes);
      EXPECT_TRUE(same_bytes(images.color, reference.color));
      EXPECT_TRUE(same_bytes(images.depth, reference.depth));
      EXPECT_TRUE(same_bytes(images.primitive_id, reference.primitive_id));
      // The other counters, but for the tile count and the timings, do not depend on the
      // tiling at all.
      EXPECT_EQ(images.stats.fragment_shader_invocations,
                reference.stats.fragment_shader_invocations);
      EXPECT_EQ(images.stats.helper_invocations, reference.stats.helper_invocations);
      EXPECT_EQ(images.stats.early_depth_rejects, reference.stats.early_depth_rejects);
      EXPECT_EQ(images.stats.samples_passed, reference.stats.samples_passed);
      EXPECT_EQ(images.stats.vertex_shader_invocations, reference.stats.vertex_shader_invocations);
      EXPECT_EQ(images.stats.clipping_output_primitives,
                reference.stats.clipping_output_primitives);
    }
  }
}

TEST(Determinism, BitIdenticalUnderLoadWithRandomThreadsAndTiles) {
  // The same frame again and again, each time with a random thread count and tile size,
  // while two other threads keep drawing frames of their own on their own renderers (so
  // the machine's cores are contended and the pools interleave): every image must be the
  // reference's, bit for bit.
  const Images reference = render_scene({.threads = 1, .tile_size = 64});
  std::atomic<bool> stop{false};
  std::atomic<int> background_frames{0};
  std::vector<std::thread> background;
  for (uint32_t b = 0; b < 2; ++b)
    background.emplace_back([&, b] {
      while (!stop) {
        render_scene({.threads = 1 + b, .tile_size = 16 + 16 * b});
        ++background_frames;
      }
    });
  std::mt19937 random(2026);
  std::uniform_int_distribution<uint32_t> threads(1, 8), half_tile(kMinTileSize / 2, 128);
  constexpr int kFrames = 12;
  for (int frame = 0; frame < kFrames; ++frame) {
    const RendererOptions options{.threads = threads(random), .tile_size = 2 * half_tile(random)};
    SCOPED_TRACE(::testing::Message()
                 << options.threads << " threads, tile size " << options.tile_size);
    const Images images = render_scene(options);
    EXPECT_TRUE(same_bytes(images.color, reference.color));
    EXPECT_TRUE(same_bytes(images.depth, reference.depth));
    EXPECT_TRUE(same_bytes(images.primitive_id, reference.primitive_id));
  }
  stop = true;
  for (std::thread& thread : background) thread.join();
  // The load was there: the other threads drew while the frames above were drawn.
  EXPECT_GT(background_frames.load(), 0);
}

}  // namespace
}  // namespace shadelab
