#include "shadelab/raster/triangle_setup.h"

#include <algorithm>

namespace shadelab {

PixelRect draw_pixel_rect(const Viewport& viewport, const std::optional<ScissorRect>& scissor,
                          uint32_t framebuffer_width, uint32_t framebuffer_height) {
  // Clipping to -w <= x, y <= w is what limits fragments to the viewport in GL; the
  // rasterizer does it with this rectangle instead, with the scissor and the framebuffer's
  // edges.
  PixelRect rect{
      std::max(viewport.x, 0), std::max(viewport.y, 0),
      int32_t(std::min<int64_t>(int64_t(viewport.x) + viewport.width, framebuffer_width) - 1),
      int32_t(std::min<int64_t>(int64_t(viewport.y) + viewport.height, framebuffer_height) - 1)};
  if (scissor) {
    rect.min_x = std::max(rect.min_x, scissor->x);
    rect.min_y = std::max(rect.min_y, scissor->y);
    rect.max_x = int32_t(std::min<int64_t>(rect.max_x, int64_t(scissor->x) + scissor->width - 1));
    rect.max_y = int32_t(std::min<int64_t>(rect.max_y, int64_t(scissor->y) + scissor->height - 1));
  }
  return rect;
}

SetupState make_setup_state(const PipelineState& state, uint32_t framebuffer_width,
                            uint32_t framebuffer_height, uint32_t components,
                            const Qualifier* component_qualifiers) {
  SetupState setup{};
  const Viewport& viewport = state.viewport;
  const float width = float(viewport.width);
  const float height = float(viewport.height);
  setup.viewport_scale_x = width / 2;
  setup.viewport_scale_y = height / 2;
  setup.viewport_offset_x = float(viewport.x) + width / 2;
  setup.viewport_offset_y = float(viewport.y) + height / 2;
  setup.depth_scale = (state.depth_range.far_value - state.depth_range.near_value) / 2;
  setup.depth_offset = (state.depth_range.near_value + state.depth_range.far_value) / 2;

  setup.scissor = draw_pixel_rect(viewport, state.scissor, framebuffer_width, framebuffer_height);
  setup.front_face = state.rasterizer.front_face;
  setup.cull = state.rasterizer.cull;
  setup.components = components;
  for (uint32_t c = 0; c < components; ++c) setup.qualifier[c] = component_qualifiers[c];
  return setup;
}

}  // namespace shadelab
