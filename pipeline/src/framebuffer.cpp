#include "shadelab/pipeline/framebuffer.h"

#include <algorithm>
#include <sstream>

#include "shadelab/pipeline/types.h"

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
