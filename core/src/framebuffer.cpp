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
  if (!valid_sample_count(layout.samples)) {
    std::ostringstream message;
    message << "framebuffer with " << layout.samples
            << " samples per pixel; a framebuffer has 1, 2, 4 or 8 (GL_MAX_SAMPLES is "
            << kMaxSamples << ")";
    throw Error(message.str());
  }
  check_memory_budget(bytes_needed(width, height, layout), describe(width, height, layout));
  const size_t pixels = pixel_count();
  const size_t samples = pixels * layout.samples;
  color_.resize(layout.color_attachments);
  for (auto& attachment : color_) attachment.assign(samples, glm::vec4(0.0f));
  if (layout.depth) depth_.assign(samples, 1.0f);
  if (layout.primitive_id) primitive_id_.assign(samples, kNoPrimitive);
  if (layout.draw_id) draw_id_.assign(samples, kNoDraw);
  if (layout.overdraw) overdraw_.assign(pixels, 0);
  if (layout.quad_masks) {
    quad_coverage_.assign(pixels, 0);
    helper_mask_.assign(pixels, 0);
  }
}

uint64_t Framebuffer::bytes_needed(uint32_t width, uint32_t height,
                                   const FramebufferLayout& layout) {
  const uint64_t per_sample =
      layout.color_attachments * sizeof(glm::vec4) + (layout.depth ? sizeof(float) : 0) +
      (layout.primitive_id ? sizeof(uint32_t) : 0) + (layout.draw_id ? sizeof(uint32_t) : 0);
  const uint64_t per_pixel = uint64_t(layout.samples) * per_sample +
                             (layout.overdraw ? sizeof(uint32_t) : 0) +
                             (layout.quad_masks ? 2 * sizeof(uint8_t) : 0);
  return uint64_t(width) * height * per_pixel;
}

std::string Framebuffer::describe(uint32_t width, uint32_t height,
                                  const FramebufferLayout& layout) {
  std::ostringstream text;
  text << "a " << width << "x" << height << " framebuffer (" << layout.color_attachments
       << (layout.color_attachments == 1 ? " colour attachment" : " colour attachments");
  if (layout.samples > 1) text << ", " << layout.samples << " samples";
  if (layout.depth) text << ", depth";
  if (layout.primitive_id) text << ", primitive id";
  if (layout.draw_id) text << ", draw id";
  if (layout.overdraw) text << ", overdraw";
  if (layout.quad_masks) text << ", quad masks";
  text << ")";
  return text.str();
}

namespace {

// Sample 0 of each pixel of a per-sample attachment.
template <class T>
void copy_first_samples(const AttachmentStorage<T>& from, uint32_t samples,
                        AttachmentStorage<T>& to) {
  for (size_t pixel = 0; pixel < to.size(); ++pixel) to[pixel] = from[pixel * samples];
}

}  // namespace

Framebuffer Framebuffer::resolved() const {
  FramebufferLayout single = layout_;
  single.samples = 1;
  Framebuffer out(width_, height_, single);
  const uint32_t samples = layout_.samples;
  for (size_t k = 0; k < color_.size(); ++k) {
    for (size_t pixel = 0; pixel < out.pixel_count(); ++pixel) {
      glm::vec4 sum = color_[k][pixel * samples];
      for (uint32_t s = 1; s < samples; ++s) sum += color_[k][pixel * samples + s];
      // 1 / samples is a power of two: multiplying by it is dividing, exactly.
      out.color_[k][pixel] = sum * (1.0f / float(samples));
    }
  }
  if (has_depth()) copy_first_samples(depth_, samples, out.depth_);
  if (has_primitive_id()) copy_first_samples(primitive_id_, samples, out.primitive_id_);
  if (has_draw_id()) copy_first_samples(draw_id_, samples, out.draw_id_);
  out.overdraw_ = overdraw_;
  out.quad_coverage_ = quad_coverage_;
  out.helper_mask_ = helper_mask_;
  return out;
}

std::span<const SamplePosition> sample_positions(uint32_t samples) {
  // Vulkan's standard sample locations (VkPhysicalDeviceLimits::standardSampleLocations),
  // which are D3D's; 4x is also llvmpipe's, which it reports in GL's y-up convention.
  static constexpr SamplePosition kOne[] = {{0.5f, 0.5f}};
  static constexpr SamplePosition kTwo[] = {{0.75f, 0.75f}, {0.25f, 0.25f}};
  static constexpr SamplePosition kFour[] = {
      {0.375f, 0.125f}, {0.875f, 0.375f}, {0.125f, 0.625f}, {0.625f, 0.875f}};
  static constexpr SamplePosition kEight[] = {
      {0.5625f, 0.3125f}, {0.4375f, 0.6875f}, {0.8125f, 0.5625f}, {0.3125f, 0.1875f},
      {0.1875f, 0.8125f}, {0.0625f, 0.4375f}, {0.6875f, 0.9375f}, {0.9375f, 0.0625f}};
  switch (samples) {
    case 1:
      return kOne;
    case 2:
      return kTwo;
    case 4:
      return kFour;
    case 8:
      return kEight;
    default:
      return {};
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
