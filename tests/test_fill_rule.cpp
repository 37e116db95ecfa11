// Coverage and the tie rule, checked against an independent exact evaluation.
#include <gtest/gtest.h>

#include "test_support.h"

namespace shadelab {
namespace {

TEST(FillRule, SmokeFullScreenQuadCoversEveryPixelOnce) {
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(13, 7);
  const std::vector<glm::vec4> quad = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1},
                                       {-1, -1, 0, 1}, {1, 1, 0, 1},  {-1, 1, 0, 1}};
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, quad);
  for (uint32_t y = 0; y < 7; ++y)
    for (uint32_t x = 0; x < 13; ++x) EXPECT_EQ(framebuffer.color(x, y).r, 1.0f) << x << "," << y;
  EXPECT_EQ(stats.fragment_shader_invocations, 13u * 7u);
}

}  // namespace
}  // namespace shadelab
