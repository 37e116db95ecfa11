// GL's rules that both the rasterizer and the ray cast apply.
#include "shadelab/core/state.h"

#include <algorithm>

namespace shadelab {

namespace {

// A blend factor as four weights: GL applies the RGB factor's first three to R, G, B and
// the alpha factor's fourth to A.
glm::vec4 blend_factor(BlendFactor factor, const glm::vec4& source, const glm::vec4& destination) {
  switch (factor) {
    case BlendFactor::Zero:
      return glm::vec4(0.0f);
    case BlendFactor::One:
      return glm::vec4(1.0f);
    case BlendFactor::SrcColor:
      return source;
    case BlendFactor::OneMinusSrcColor:
      return glm::vec4(1.0f) - source;
    case BlendFactor::DstColor:
      return destination;
    case BlendFactor::OneMinusDstColor:
      return glm::vec4(1.0f) - destination;
    case BlendFactor::SrcAlpha:
      return glm::vec4(source.a);
    case BlendFactor::OneMinusSrcAlpha:
      return glm::vec4(1.0f - source.a);
    case BlendFactor::DstAlpha:
      return glm::vec4(destination.a);
    case BlendFactor::OneMinusDstAlpha:
      return glm::vec4(1.0f - destination.a);
  }
  return glm::vec4(0.0f);
}

float blend_equation(BlendEquation equation, float source, float source_factor, float destination,
                     float destination_factor) {
  switch (equation) {
    case BlendEquation::Add:
      return source * source_factor + destination * destination_factor;
    case BlendEquation::Subtract:
      return source * source_factor - destination * destination_factor;
    case BlendEquation::ReverseSubtract:
      return destination * destination_factor - source * source_factor;
    case BlendEquation::Min:
      return std::min(source, destination);  // factors unused, as in GL
    case BlendEquation::Max:
      return std::max(source, destination);
  }
  return source;
}

}  // namespace

bool depth_test_passes(CompareFunc func, float incoming, float stored) {
  switch (func) {
    case CompareFunc::Never:
      return false;
    case CompareFunc::Less:
      return incoming < stored;
    case CompareFunc::Equal:
      return incoming == stored;
    case CompareFunc::LessEqual:
      return incoming <= stored;
    case CompareFunc::Greater:
      return incoming > stored;
    case CompareFunc::NotEqual:
      return incoming != stored;
    case CompareFunc::GreaterEqual:
      return incoming >= stored;
    case CompareFunc::Always:
      return true;
  }
  return false;
}

glm::vec4 blend_colors(const BlendState& blend, const glm::vec4& source,
                       const glm::vec4& destination) {
  const glm::vec4 src_rgb = blend_factor(blend.src_rgb, source, destination);
  const glm::vec4 dst_rgb = blend_factor(blend.dst_rgb, source, destination);
  const float src_alpha = blend_factor(blend.src_alpha, source, destination).a;
  const float dst_alpha = blend_factor(blend.dst_alpha, source, destination).a;
  glm::vec4 result;
  for (int c = 0; c < 3; ++c)
    result[c] =
        blend_equation(blend.equation_rgb, source[c], src_rgb[c], destination[c], dst_rgb[c]);
  result.a = blend_equation(blend.equation_alpha, source.a, src_alpha, destination.a, dst_alpha);
  return result;
}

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

}  // namespace shadelab
