#include "shadelab/core/framebuffer.h"

#include <algorithm>
#include <sstream>

#include "shadelab/core/memory_budget.h"
#include "shadelab/core/types.h"

namespace shadelab {

Framebuffer::Framebuffer(uint32_t width, uint32_t height, FramebufferLayout layout)
    : width_(width), height_(height), layout_(layout) {
  if (width < 1 || height < 1 || width > kMaxFramebufferSize || height > kMaxFramebufferSize) {
    std::ostringstream message;
    message << "framebuffer size " << width << "x" << height << " is outside 1x1 to "
            << kMaxFramebufferSize << "x" << kMaxFramebufferSize;
    throw Error(message.str());
  }
  if (layout.color_attachments > kMaxColorAttachments) {
    std::ostringstream message;
    message << "framebuffer with " << layout.color_attachments << " colour attachments; at most "
            << kMaxColorAttachments << " are supported";
    throw Error(message.str());
  }
  check_memory_budget(bytes_needed(width, height, layout), describe(width, height, layout));
  const size_t pixels = pixel_count();
  color_.resize(layout.color_attachments);
  for (auto& attachment : color_) attachment.assign(pixels, glm::vec4(0.0f));
  if (layout.depth) depth_.assign(pixels, 1.0f);
  if (layout.primitive_id) primitive_id_.assign(pixels, kNoPrimitive);
  if (layout.draw_id) draw_id_.assign(pixels, kNoDraw);
  if (layout.overdraw) overdraw_.assign(pixels, 0);
  if (layout.quad_masks) {
    quad_coverage_.assign(pixels, 0);
    helper_mask_.assign(pixels, 0);
  }
}

uint64_t Framebuffer::bytes_needed(uint32_t width, uint32_t height,
                                   const FramebufferLayout& layout) {
  const uint64_t per_pixel =
      layout.color_attachments * sizeof(glm::vec4) + (layout.depth ? sizeof(float) : 0) +
      (layout.primitive_id ? sizeof(uint32_t) : 0) + (layout.draw_id ? sizeof(uint32_t) : 0) +
      (layout.overdraw ? sizeof(uint32_t) : 0) + (layout.quad_masks ? 2 * sizeof(uint8_t) : 0);
  return uint64_t(width) * height * per_pixel;
}

std::string Framebuffer::describe(uint32_t width, uint32_t height,
                                  const FramebufferLayout& layout) {
  std::ostringstream text;
  text << "a " << width << "x" << height << " framebuffer (" << layout.color_attachments
       << (layout.color_attachments == 1 ? " colour attachment" : " colour attachments");
  if (layout.depth) text << ", depth";
  if (layout.primitive_id) text << ", primitive id";
  if (layout.draw_id) text << ", draw id";
  if (layout.overdraw) text << ", overdraw";
  if (layout.quad_masks) text << ", quad masks";
  text << ")";
  return text.str();
}

void Framebuffer::clear_color(glm::vec4 value, uint32_t attachment) {
  auto& target = color_.at(attachment);
  std::fill(target.begin(), target.end(), value);
}

void Framebuffer::clear_depth(float value) {
  std::fill(depth_.begin(), depth_.end(), value);
}

void Framebuffer::clear_primitive_id(uint32_t value) {
  std::fill(primitive_id_.begin(), primitive_id_.end(), value);
}

void Framebuffer::clear_draw_id(uint32_t value) {
  std::fill(draw_id_.begin(), draw_id_.end(), value);
}

}  // namespace shadelab
