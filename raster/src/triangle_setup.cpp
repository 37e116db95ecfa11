#include "triangle_setup.h"

#include <algorithm>

namespace shadelab {

SetupState make_setup_state(const PipelineState& state, uint32_t framebuffer_width,
                            uint32_t framebuffer_height, uint32_t samples, uint32_t components,
                            const Qualifier* component_qualifiers) {
  SetupState setup{};
  setup.viewport = make_viewport_transform(state);
  setup.viewport_pixels =
      draw_pixel_rect(state.viewport, std::nullopt, framebuffer_width, framebuffer_height);
  setup.draw_pixels =
      draw_pixel_rect(state.viewport, state.scissor, framebuffer_width, framebuffer_height);
  setup.front_face = state.rasterizer.front_face;
  setup.cull = state.rasterizer.cull;
  setup.samples = make_sample_pattern(samples);
  setup.components = components;
  for (uint32_t c = 0; c < components; ++c) setup.qualifier[c] = component_qualifiers[c];
  return setup;
}

}  // namespace shadelab
