// The fragment stage: one 2x2 quad of one triangle at a time.
// Takes: a set-up triangle, its interpolation data, a quad's coverage and exact edge
// values at its four samples (from raster/tile_rasterizer.h), the draw's fragment state.
// Produces: the quad's fragments shaded and, where they survive, written to the
// framebuffer: colour (blended, masked), depth, primitive id.
// Guarantees: barycentrics come from the exact edge values; smooth varyings are
// perspective-correct, noperspective linear in window space, flat the provoking value bit
// for bit; a varying equal at the three vertices interpolates to exactly that value;
// helper lanes run the shader and never write; early depth testing only when the shader
// neither discards nor writes depth; GL's order of per-fragment operations otherwise.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

#include <glm/vec4.hpp>

#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/raster/triangle_setup.h"

namespace shadelab {

// How each varying component interpolates, decided at setup from the shader's qualifiers
// and the draw's overrides.
enum class InterpolationMode : uint8_t { Smooth = 0, NoPerspective = 1, Flat = 2 };

struct FragmentState {
  bool depth_test = false;
  bool depth_write = false;
  bool early_depth = false;
  CompareFunc depth_func = CompareFunc::Less;
  float depth_min = 0.0f, depth_max = 1.0f;  // the depth range, ordered, for clamping
  BlendState blend;
  ColorMask color_mask;
  uint32_t color_attachments = 0;  // outputs written: min(shader outputs, attachments)
  bool write_primitive_id = false;
  bool any_perspective = false;    // some component is smooth: compute perspective weights
  std::array<InterpolationMode, kMaxVaryingComponents> mode{};
};

struct FragmentCounters {
  uint64_t invocations = 0;
  uint64_t helpers = 0;
  uint64_t early_depth_rejects = 0;
  uint64_t late_depth_rejects = 0;
  uint64_t discarded = 0;
  uint64_t samples_passed = 0;

  FragmentCounters& operator+=(const FragmentCounters& other) {
    invocations += other.invocations;
    helpers += other.helpers;
    early_depth_rejects += other.early_depth_rejects;
    late_depth_rejects += other.late_depth_rejects;
    discarded += other.discarded;
    samples_passed += other.samples_passed;
    return *this;
  }
};

// What the rasterizer hands over for one quad: its origin (even x, y), which lanes are
// covered, and each edge function's exact value at each lane's sample.
struct QuadSamples {
  int32_t x, y;
  uint8_t coverage;                             // bit i: lane i covered
  std::array<std::array<int64_t, 4>, 3> edge;   // edge[e][lane]
};

glm::vec4 blend_colors(const BlendState& blend, const glm::vec4& source, const glm::vec4& destination);

template <class S>
class FragmentStage {
 public:
  static constexpr uint32_t N = varying_components_v<S>;
  using Uniforms = typename S::Uniforms;

  FragmentStage(const FragmentState& state, Framebuffer& framebuffer, const Uniforms& uniforms)
      : state_(state), uniforms_(uniforms), width_(framebuffer.width()) {
    for (uint32_t k = 0; k < state.color_attachments; ++k) color_[k] = framebuffer.color_data(k);
    depth_ = framebuffer.has_depth() ? framebuffer.depth_data() : nullptr;
    primitive_id_ = state.write_primitive_id ? framebuffer.primitive_id_data() : nullptr;
  }

  void shade_quad(const TriangleSetup& tri, const float* interpolation, const QuadSamples& quad,
                  FragmentCounters& counters) const {
    // Screen-space barycentrics and window depth at the four samples.
    std::array<float, 4> b0, b1, b2, depth;
    for (int lane = 0; lane < 4; ++lane) {
      b0[lane] = float(quad.edge[0][lane]) * tri.inv_twice_area;
      b1[lane] = float(quad.edge[1][lane]) * tri.inv_twice_area;
      b2[lane] = float(quad.edge[2][lane]) * tri.inv_twice_area;
      const float z = tri.z[0] + b1[lane] * (tri.z[1] - tri.z[0]) + b2[lane] * (tri.z[2] - tri.z[0]);
      depth[lane] = std::clamp(z, state_.depth_min, state_.depth_max);
    }

    uint8_t live = quad.coverage;
    if (state_.early_depth) {
      live = depth_test(quad, depth, live);
      counters.early_depth_rejects += std::popcount(unsigned(quad.coverage & ~live));
      if (live == 0) return;
    }

    // Perspective-correct weights: b_i / w_i normalized; their sum is the interpolated 1/w.
    std::array<float, 4> p1{}, p2{}, inv_w{};
    for (int lane = 0; lane < 4; ++lane) {
      const float q0 = b0[lane] * tri.inv_w[0];
      const float q1 = b1[lane] * tri.inv_w[1];
      const float q2 = b2[lane] * tri.inv_w[2];
      inv_w[lane] = q0 + q1 + q2;
      if (state_.any_perspective) {
        p1[lane] = q1 / inv_w[lane];
        p2[lane] = q2 / inv_w[lane];
      }
    }

    FragmentQuad<N> in;
    if constexpr (N > 0) {
      const float* f0 = interpolation;
      const float* d1 = f0 + N;
      const float* d2 = d1 + N;
      for (int lane = 0; lane < 4; ++lane) {
        const float weight1[2] = {p1[lane], b1[lane]};
        const float weight2[2] = {p2[lane], b2[lane]};
        for (uint32_t c = 0; c < N; ++c) {
          const InterpolationMode mode = state_.mode[c];
          const int set = mode == InterpolationMode::Smooth ? 0 : 1;
          const float value = f0[c] + weight1[set] * d1[c] + weight2[set] * d2[c];
          in.varyings[lane][c] = mode == InterpolationMode::Flat ? f0[c] : value;
        }
      }
    }
    for (int lane = 0; lane < 4; ++lane) {
      in.frag_coord[lane] = glm::vec4(float(quad.x + (lane & 1)) + 0.5f,
                                      float(quad.y + (lane >> 1)) + 0.5f, depth[lane], inv_w[lane]);
    }
    in.primitive_id = tri.primitive_id;
    in.front_facing = tri.front_facing;
    in.helper_mask = uint8_t(~live & 0xFu);

    QuadOutput out;
    if constexpr (PerQuadShader<S>) {
      S::fragment_quad(in, uniforms_, out);
    } else {
      for (int lane = 0; lane < 4; ++lane) {
        FragmentOutput lane_out;
        S::fragment(Fragment<N>(in, lane), uniforms_, lane_out);
        for (uint32_t k = 0; k < kMaxColorAttachments; ++k) out.color[k][lane] = lane_out.color[k];
        out.depth[lane] = lane_out.depth;
        if (lane_out.discarded) out.discard_mask |= uint8_t(1u << lane);
      }
    }
    const int shaded = std::popcount(unsigned(live));
    counters.invocations += shaded;
    counters.helpers += 4 - shaded;

    if constexpr (shader_discards<S>()) {
      const uint8_t discarded = live & out.discard_mask;
      counters.discarded += std::popcount(unsigned(discarded));
      live &= uint8_t(~discarded);
    }
    if (!state_.early_depth && state_.depth_test) {
      if constexpr (shader_writes_depth<S>()) {
        for (int lane = 0; lane < 4; ++lane)
          depth[lane] = std::clamp(out.depth[lane], state_.depth_min, state_.depth_max);
      }
      const uint8_t passed = depth_test(quad, depth, live);
      counters.late_depth_rejects += std::popcount(unsigned(live & ~passed));
      live = passed;
    }
    counters.samples_passed += std::popcount(unsigned(live));
    if (live == 0) return;
    write_colors(quad, out, live);
    if (primitive_id_) {
      for (int lane = 0; lane < 4; ++lane)
        if (live & (1u << lane)) primitive_id_[pixel_index(quad, lane)] = tri.primitive_id;
    }
  }

 private:
  size_t pixel_index(const QuadSamples& quad, int lane) const {
    return size_t(quad.y + (lane >> 1)) * width_ + size_t(quad.x + (lane & 1));
  }

  // Tests the lanes of `mask` against the depth buffer; writes the passing depths when the
  // depth mask allows. Returns the passing lanes.
  uint8_t depth_test(const QuadSamples& quad, const std::array<float, 4>& depth, uint8_t mask) const {
    uint8_t passed = 0;
    for (int lane = 0; lane < 4; ++lane) {
      if (!(mask & (1u << lane))) continue;
      float& stored = depth_[pixel_index(quad, lane)];
      if (compare(state_.depth_func, depth[lane], stored)) {
        passed |= uint8_t(1u << lane);
        if (state_.depth_write) stored = depth[lane];
      }
    }
    return passed;
  }

  void write_colors(const QuadSamples& quad, const QuadOutput& out, uint8_t live) const {
    const ColorMask& mask = state_.color_mask;
    for (uint32_t k = 0; k < state_.color_attachments; ++k) {
      glm::vec4* color = color_[k];
      for (int lane = 0; lane < 4; ++lane) {
        if (!(live & (1u << lane))) continue;
        glm::vec4& destination = color[pixel_index(quad, lane)];
        glm::vec4 value = out.color[k][lane];
        if (state_.blend.enabled) value = blend_colors(state_.blend, value, destination);
        if (mask.all()) {
          destination = value;
        } else {
          if (mask.r) destination.r = value.r;
          if (mask.g) destination.g = value.g;
          if (mask.b) destination.b = value.b;
          if (mask.a) destination.a = value.a;
        }
      }
    }
  }

  const FragmentState& state_;
  const Uniforms& uniforms_;
  uint32_t width_;
  std::array<glm::vec4*, kMaxColorAttachments> color_{};
  float* depth_ = nullptr;
  uint32_t* primitive_id_ = nullptr;
};

}  // namespace shadelab
