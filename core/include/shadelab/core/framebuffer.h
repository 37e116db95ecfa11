// The render target: RGBA float32 colour attachments, a float32 depth buffer and optional
// uint32 primitive-id and draw-id attachments, all the same size, with 1, 2, 4 or 8 samples
// per pixel; for debugging, optional per-pixel fragment counts and the quad masks of the
// fragment that won each pixel. Storage is row-major in GL window coordinates: row 0 is the
// bottom row (y up), as glReadPixels returns it; a multisample attachment holds each
// pixel's samples one after the other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// GL_MAX_FRAMEBUFFER_WIDTH/HEIGHT. 16384 keeps the 64-bit edge functions exact with room
// to spare (geometry/src/fixed_point.h has the bit budget).
inline constexpr uint32_t kMaxFramebufferSize = 16384;

// GL_MAX_DRAW_BUFFERS as far as shaders here need it: one main colour output and up to
// three more for shader-written extras (normals, ids as floats, debug views).
inline constexpr uint32_t kMaxColorAttachments = 4;

// GL_MAX_SAMPLES: a framebuffer has 1, 2, 4 or 8 samples per pixel.
inline constexpr uint32_t kMaxSamples = 8;
constexpr bool valid_sample_count(uint32_t samples) {
  return samples == 1 || samples == 2 || samples == 4 || samples == 8;
}

// A sample's place in its pixel, from the pixel's lower-left corner, in pixels (y up), as
// glGetMultisamplefv(GL_SAMPLE_POSITION) reports it.
struct SamplePosition {
  float x, y;
};

// The positions of a framebuffer's samples, in sample order: the pixel centre for 1 sample;
// for 2, 4 and 8 the standard Vulkan (and D3D) patterns, read in GL's y-up window space, which
// is where llvmpipe puts its 4 samples (docs/gl-rules.md, "Multisampling"). Every coordinate
// is a multiple of 1/16, exact in the rasterizer's 8 sub-pixel bits. Empty for another count.
std::span<const SamplePosition> sample_positions(uint32_t samples);

// Cleared value of the primitive-id attachment: "no primitive covers this pixel".
inline constexpr uint32_t kNoPrimitive = 0xFFFFFFFFu;
// Cleared value of the draw-id attachment: "no draw wrote this pixel".
inline constexpr uint32_t kNoDraw = 0xFFFFFFFFu;

// Attachments start on a cache line (64 bytes), so that a tile whose width is a multiple
// of 16 pixels owns whole cache lines of every row it covers: two threads shading
// neighbouring tiles then never write the same line.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlignment); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const {
    return true;
  }
};

template <class T>
using AttachmentStorage = std::vector<T, CacheLineAllocator<T>>;

struct FramebufferLayout {
  uint32_t color_attachments = 1;  // 0 to kMaxColorAttachments
  // Samples per pixel (1, 2, 4 or 8) of the colour, depth, primitive-id and draw-id
  // attachments; the fragment counts and quad masks are per pixel.
  uint32_t samples = 1;
  bool depth = true;
  bool primitive_id = false;
  // The draw that wrote each pixel (DrawStatistics::draw_id, low 32 bits): with the
  // primitive id it names the fragment that won the pixel when a frame has several draws.
  bool draw_id = false;
  // Overdraw: per pixel, the fragments the rasterizer generated there (covered samples,
  // whatever the depth test then did), summed over the draws until cleared (uint32).
  bool overdraw = false;
  // Per pixel, the 2x2 quad of the fragment that won it (the last one written): which of
  // the quad's lanes its triangle covers and which ran as helper invocations (uint8 each,
  // bit l for lane l; quad_lane_bit() has the order).
  bool quad_masks = false;
};

// The bit of the lane at window offset (dx, dy) in its quad (quad origins are even): 0 is
// the quad's bottom-left pixel, 1 its right neighbour, 2 the one above, 3 the top-right.
constexpr uint32_t quad_lane_bit(uint32_t x, uint32_t y) {
  return 1u << ((x & 1u) | ((y & 1u) << 1));
}

class Framebuffer {
 public:
  // Throws shadelab::Error for a zero or oversized dimension, too many attachments, a
  // sample count other than 1, 2, 4 or 8, or a size over the memory budget
  // (memory_budget.h), before allocating anything.
  Framebuffer(uint32_t width, uint32_t height, FramebufferLayout layout = {});

  // The bytes a framebuffer of this size and layout holds (its attachments).
  static uint64_t bytes_needed(uint32_t width, uint32_t height, const FramebufferLayout& layout);
  // "a 1920x1080 framebuffer (1 colour attachment, depth, primitive id)", for messages.
  static std::string describe(uint32_t width, uint32_t height, const FramebufferLayout& layout);

  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  const FramebufferLayout& layout() const { return layout_; }
  size_t pixel_count() const { return size_t(width_) * height_; }
  size_t index(uint32_t x, uint32_t y) const { return size_t(y) * width_ + x; }
  uint32_t samples() const { return layout_.samples; }
  // Where sample `sample` of pixel (x, y) is in a per-sample attachment.
  size_t sample_index(uint32_t x, uint32_t y, uint32_t sample) const {
    return index(x, y) * layout_.samples + sample;
  }

  bool has_color(uint32_t attachment) const { return attachment < color_.size(); }
  bool has_depth() const { return !depth_.empty(); }
  bool has_primitive_id() const { return !primitive_id_.empty(); }
  bool has_draw_id() const { return !draw_id_.empty(); }
  bool has_overdraw() const { return !overdraw_.empty(); }
  bool has_quad_masks() const { return !quad_coverage_.empty(); }

  // Window coordinates: (0, 0) is the bottom-left pixel. On a multisample framebuffer these
  // read sample 0; sample_*() read any sample, and resolved() gives the pixels' values.
  glm::vec4 color(uint32_t x, uint32_t y, uint32_t attachment = 0) const {
    return color_.at(attachment)[sample_index(x, y, 0)];
  }
  float depth(uint32_t x, uint32_t y) const { return depth_[sample_index(x, y, 0)]; }
  uint32_t primitive_id(uint32_t x, uint32_t y) const {
    return primitive_id_[sample_index(x, y, 0)];
  }
  uint32_t draw_id(uint32_t x, uint32_t y) const { return draw_id_[sample_index(x, y, 0)]; }
  glm::vec4 sample_color(uint32_t x, uint32_t y, uint32_t sample, uint32_t attachment = 0) const {
    return color_.at(attachment)[sample_index(x, y, sample)];
  }
  float sample_depth(uint32_t x, uint32_t y, uint32_t sample) const {
    return depth_[sample_index(x, y, sample)];
  }
  uint32_t sample_primitive_id(uint32_t x, uint32_t y, uint32_t sample) const {
    return primitive_id_[sample_index(x, y, sample)];
  }
  uint32_t overdraw(uint32_t x, uint32_t y) const { return overdraw_[index(x, y)]; }
  uint8_t quad_coverage(uint32_t x, uint32_t y) const { return quad_coverage_[index(x, y)]; }
  uint8_t helper_mask(uint32_t x, uint32_t y) const { return helper_mask_[index(x, y)]; }

  glm::vec4* color_data(uint32_t attachment = 0) { return color_.at(attachment).data(); }
  const glm::vec4* color_data(uint32_t attachment = 0) const {
    return color_.at(attachment).data();
  }
  float* depth_data() { return depth_.data(); }
  const float* depth_data() const { return depth_.data(); }
  uint32_t* primitive_id_data() { return primitive_id_.data(); }
  const uint32_t* primitive_id_data() const { return primitive_id_.data(); }
  uint32_t* draw_id_data() { return draw_id_.data(); }
  const uint32_t* draw_id_data() const { return draw_id_.data(); }
  uint32_t* overdraw_data() { return overdraw_.data(); }
  const uint32_t* overdraw_data() const { return overdraw_.data(); }
  uint8_t* quad_coverage_data() { return quad_coverage_.data(); }
  const uint8_t* quad_coverage_data() const { return quad_coverage_.data(); }
  uint8_t* helper_mask_data() { return helper_mask_.data(); }
  const uint8_t* helper_mask_data() const { return helper_mask_.data(); }

  // The framebuffer resolved to one sample per pixel, as glBlitFramebuffer resolves it: each
  // colour the average of its samples (summed in sample order), depth and the ids those of
  // sample 0 (GL leaves depth to the implementation and takes one sample of an integer
  // attachment), the fragment counts and quad masks as they are. A copy when single-sample.
  Framebuffer resolved() const;

  void clear_color(glm::vec4 value, uint32_t attachment = 0);
  void clear_depth(float value = 1.0f);
  void clear_primitive_id(uint32_t value = kNoPrimitive);
  void clear_draw_id(uint32_t value = kNoDraw);

 private:
  uint32_t width_;
  uint32_t height_;
  FramebufferLayout layout_;
  std::vector<AttachmentStorage<glm::vec4>> color_;
  AttachmentStorage<float> depth_;
  AttachmentStorage<uint32_t> primitive_id_;
  AttachmentStorage<uint32_t> draw_id_;
  AttachmentStorage<uint32_t> overdraw_;
  AttachmentStorage<uint8_t> quad_coverage_;
  AttachmentStorage<uint8_t> helper_mask_;
};

}  // namespace shadelab

SHADELAB_API_END
