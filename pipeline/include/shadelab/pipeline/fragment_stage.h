// The fragment stage: a batch of 2x2 quads at a time, each quad of one triangle.
// Takes: a batch of 2x2 quads with, for each, its set-up triangle and interpolation data,
// its coverage and its exact edge values (from raster/tile_rasterizer.h), the draw's fragment
// state. Produces: the batch's fragments shaded and, where they survive, written to the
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
  uint32_t draw_id = 0;          // written where the framebuffer has a draw-id attachment
  bool any_perspective = false;  // some component is smooth: compute perspective weights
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

// What the rasterizer hands over: up to kBatchQuads quads at different pixels, each with
// its triangle and that triangle's interpolation data, its origin (even x, y), which lanes
// are covered, and each edge function's exact value at the quad's lane 0; a lane's value
// adds its triangle's per-pixel steps (`step_x`, `step_y`) for its offset in the quad.
// Quads past quad_count repeat quad 0.
struct QuadBatch {
  uint32_t quad_count = 0;
  std::array<const TriangleSetup*, kBatchQuads> triangle{};
  std::array<const float*, kBatchQuads> interpolation{};
  std::array<int32_t, kBatchQuads> quad_x{}, quad_y{};
  uint16_t coverage = 0;                                   // bit l: lane l covered
  std::array<std::array<int64_t, kBatchQuads>, 3> edge{};  // edge[e][quad], at lane 0
  // edge e's change per pixel in x and y, for each quad's triangle
  std::array<std::array<int64_t, kBatchQuads>, 3> step_x{}, step_y{};

  // Whether a quad at (x, y) would share pixels with one of the batch's: the batch must be
  // shaded first, so that each pixel sees its fragments in primitive order.
  bool holds_quad_at(int32_t x, int32_t y) const {
    for (uint32_t quad = 0; quad < quad_count; ++quad)
      if (quad_x[quad] == x && quad_y[quad] == y) return true;
    return false;
  }
};

glm::vec4 blend_colors(const BlendState& blend, const glm::vec4& source,
                       const glm::vec4& destination);

template <class S>
class FragmentStage {
 public:
  static constexpr uint32_t N = varying_components_v<S>;
  using Uniforms = typename S::Uniforms;

  FragmentStage(const FragmentState& state, Framebuffer& framebuffer, const Uniforms& uniforms)
      : state_(state),
        uniforms_(uniforms),
        width_(framebuffer.width()),
        height_(framebuffer.height()) {
    for (uint32_t k = 0; k < state.color_attachments; ++k) color_[k] = framebuffer.color_data(k);
    depth_ = framebuffer.has_depth() ? framebuffer.depth_data() : nullptr;
    primitive_id_ = state.write_primitive_id ? framebuffer.primitive_id_data() : nullptr;
    draw_id_ = framebuffer.has_draw_id() ? framebuffer.draw_id_data() : nullptr;
  }

  void shade_batch(const QuadBatch& batch, FragmentCounters& counters) const {
    const uint32_t lanes = 4 * batch.quad_count;
    // Each lane's triangle: padding quads repeat quad 0.
    std::array<const TriangleSetup*, kBatchQuads> tri;
    std::array<const float*, kBatchQuads> interpolation;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const uint32_t source = quad < batch.quad_count ? quad : 0;
      tri[quad] = batch.triangle[source];
      interpolation[quad] = batch.interpolation[source];
    }
    // Each lane's pixel index and window position; padding quads repeat quad 0. A quad's
    // origin is always inside the framebuffer; a lane past its right or top edge (odd
    // sizes) is never covered and takes the origin's index, so every index can be read.
    std::array<uint32_t, kBatchLanes> pixel;
    FragmentBatch<N> in;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const uint32_t source = quad < batch.quad_count ? quad : 0;
      const int32_t x = batch.quad_x[source], y = batch.quad_y[source];
      const uint32_t origin = uint32_t(y) * width_ + uint32_t(x);
      const bool has_right = uint32_t(x) + 1 < width_, has_top = uint32_t(y) + 1 < height_;
      for (uint32_t i = 0; i < 4; ++i) {
        const bool right = i & 1, top = i >> 1;
        pixel[4 * quad + i] = (right && !has_right) || (top && !has_top)
                                  ? origin
                                  : origin + (right ? 1 : 0) + (top ? width_ : 0);
      }
    }

    // Exact edge values at every lane's sample, then screen-space barycentrics (edge value
    // over twice the area) and window depth.
    alignas(64) std::array<std::array<int64_t, kBatchLanes>, 3> edge;
    for (int e = 0; e < 3; ++e) {
      for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
        const uint32_t source = quad < batch.quad_count ? quad : 0;
        const int64_t origin = batch.edge[e][source];
        const int64_t step_x = batch.step_x[e][source], step_y = batch.step_y[e][source];
        edge[e][4 * quad + 0] = origin;
        edge[e][4 * quad + 1] = origin + step_x;
        edge[e][4 * quad + 2] = origin + step_y;
        edge[e][4 * quad + 3] = origin + step_x + step_y;
      }
    }
    // Each lane's triangle constants, so that what follows runs over all lanes at once.
    alignas(64) LaneArray inv_twice_area, z0, z1, z2, inv_w0, inv_w1, inv_w2;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const TriangleSetup& t = *tri[lane / 4];
      inv_twice_area[lane] = t.inv_twice_area;
      z0[lane] = t.z[0];
      z1[lane] = t.z[1];
      z2[lane] = t.z[2];
      inv_w0[lane] = t.inv_w[0];
      inv_w1[lane] = t.inv_w[1];
      inv_w2[lane] = t.inv_w[2];
    }
    alignas(64) LaneArray b0, b1, b2, depth;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      b0[lane] = float(edge[0][lane]) * inv_twice_area[lane];
      b1[lane] = float(edge[1][lane]) * inv_twice_area[lane];
      b2[lane] = float(edge[2][lane]) * inv_twice_area[lane];
      const float z =
          z0[lane] + b1[lane] * (z1[lane] - z0[lane]) + b2[lane] * (z2[lane] - z0[lane]);
      depth[lane] = std::min(std::max(z, state_.depth_min), state_.depth_max);
    }

    uint16_t live = batch.coverage;
    if (state_.early_depth) {
      live = depth_test(pixel, depth, live);
      counters.early_depth_rejects += std::popcount(unsigned(batch.coverage & ~live));
      if (live == 0) return;
    }

    // gl_FragCoord.xy, once the batch is known to have a fragment to shade (on a mesh of
    // small triangles, most batches behind the front surface end at the early depth test).
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const uint32_t source = quad < batch.quad_count ? quad : 0;
      for (uint32_t i = 0; i < 4; ++i) {
        in.frag_x[4 * quad + i] = float(batch.quad_x[source] + int32_t(i & 1)) + 0.5f;
        in.frag_y[4 * quad + i] = float(batch.quad_y[source] + int32_t(i >> 1)) + 0.5f;
      }
    }

    // Perspective-correct weights b_i / w_i, normalized; their sum is the interpolated 1/w.
    alignas(64) LaneArray p1, p2, inv_w;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const float q0 = b0[lane] * inv_w0[lane];
      const float q1 = b1[lane] * inv_w1[lane];
      const float q2 = b2[lane] * inv_w2[lane];
      inv_w[lane] = q0 + q1 + q2;
      const float normalize = 1.0f / inv_w[lane];
      p1[lane] = q1 * normalize;
      p2[lane] = q2 * normalize;
    }

    if constexpr (N > 0) {
      // Per component: each lane's f0, d1 = f1 - f0 and d2 = f2 - f0 from its triangle.
      for (uint32_t c = 0; c < N; ++c) {
        LaneArray& out = in.varyings[c];
        alignas(64) LaneArray f0, d1, d2;
        for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
          const float* data = interpolation[quad];
          for (uint32_t i = 0; i < 4; ++i) {
            f0[4 * quad + i] = data[c];
            d1[4 * quad + i] = data[N + c];
            d2[4 * quad + i] = data[2 * N + c];
          }
        }
        const InterpolationMode mode = state_.mode[c];
        if (mode == InterpolationMode::Flat) {
          out = f0;
          continue;
        }
        const LaneArray& w1 = mode == InterpolationMode::Smooth ? p1 : b1;
        const LaneArray& w2 = mode == InterpolationMode::Smooth ? p2 : b2;
        for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
          out[lane] = f0[lane] + w1[lane] * d1[lane] + w2[lane] * d2[lane];
      }
    }
    in.frag_z = depth;
    in.frag_w = inv_w;
    in.quad_count = batch.quad_count;
    in.front_facing_mask = 0;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      in.primitive_id[quad] = tri[quad]->primitive_id;
      if (tri[quad]->front_facing()) in.front_facing_mask |= uint16_t(0xFu << (4 * quad));
    }
    in.helper_mask = uint16_t(~live & ((1u << lanes) - 1u));

    BatchOutput out;
    if constexpr (PerBatchShader<S>) {
      S::fragment_batch(in, uniforms_, out);
    } else {
      constexpr uint32_t outputs = shader_color_outputs<S>();
      for (uint32_t lane = 0; lane < lanes; ++lane) {
        FragmentOutput lane_out;
        S::fragment(Fragment<N>(in, lane), uniforms_, lane_out);
        for (uint32_t k = 0; k < outputs; ++k)
          for (int channel = 0; channel < 4; ++channel)
            out.color[k][channel][lane] = lane_out.color[k][channel];
        out.depth[lane] = lane_out.depth;
        if (lane_out.discarded) out.discard_mask |= uint16_t(1u << lane);
      }
    }
    // Helpers are the other lanes of quads that have a live lane; a quad the early depth
    // test emptied is shaded only because it shares the batch, and is not counted, so the
    // counts do not depend on how quads were batched.
    const int shaded = std::popcount(unsigned(live));
    int active_quads = 0;
    for (uint32_t quad = 0; quad < batch.quad_count; ++quad)
      active_quads += (live >> (4 * quad)) & 0xFu ? 1 : 0;
    counters.invocations += shaded;
    counters.helpers += 4 * active_quads - shaded;

    if constexpr (shader_discards<S>()) {
      const uint16_t discarded = live & out.discard_mask;
      counters.discarded += std::popcount(unsigned(discarded));
      live &= uint16_t(~discarded);
    }
    if (!state_.early_depth && state_.depth_test) {
      if constexpr (shader_writes_depth<S>()) {
        for (uint32_t lane = 0; lane < lanes; ++lane)
          depth[lane] = std::min(std::max(out.depth[lane], state_.depth_min), state_.depth_max);
      }
      const uint16_t passed = depth_test(pixel, depth, live);
      counters.late_depth_rejects += std::popcount(unsigned(live & ~passed));
      live = passed;
    }
    counters.samples_passed += std::popcount(unsigned(live));
    if (live == 0) return;
    write_colors(pixel, out, live);
    if (primitive_id_) {
      for (uint32_t lane = 0; lane < lanes; ++lane)
        if (live & (1u << lane)) primitive_id_[pixel[lane]] = tri[lane / 4]->primitive_id;
    }
    if (draw_id_) {
      for (uint32_t lane = 0; lane < lanes; ++lane)
        if (live & (1u << lane)) draw_id_[pixel[lane]] = state_.draw_id;
    }
  }

 private:
  // Tests the lanes of `mask` against the depth buffer; writes the passing depths when the
  // depth mask allows. Returns the passing lanes. The comparison runs over all lanes at
  // once (every lane's pixel index can be read; see shade_batch).
  uint16_t depth_test(const std::array<uint32_t, kBatchLanes>& pixel, const LaneArray& depth,
                      uint16_t mask) const {
    alignas(64) LaneArray stored;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) stored[lane] = depth_[pixel[lane]];
    const uint16_t passed = compare_lanes(state_.depth_func, depth, stored) & mask;
    if (state_.depth_write) {
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
        if (passed & (1u << lane)) depth_[pixel[lane]] = depth[lane];
    }
    return passed;
  }

  // Bit l set where `incoming[l] func stored[l]` holds; the switch is outside the lane
  // loop so each case is one vector comparison.
  static uint16_t compare_lanes(CompareFunc func, const LaneArray& incoming,
                                const LaneArray& stored) {
    uint32_t bits = 0;
    auto each = [&](auto&& holds) {
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
        bits |= uint32_t(holds(incoming[lane], stored[lane])) << lane;
    };
    switch (func) {
      case CompareFunc::Never:
        break;
      case CompareFunc::Less:
        each([](float a, float b) { return a < b; });
        break;
      case CompareFunc::Equal:
        each([](float a, float b) { return a == b; });
        break;
      case CompareFunc::LessEqual:
        each([](float a, float b) { return a <= b; });
        break;
      case CompareFunc::Greater:
        each([](float a, float b) { return a > b; });
        break;
      case CompareFunc::NotEqual:
        each([](float a, float b) { return a != b; });
        break;
      case CompareFunc::GreaterEqual:
        each([](float a, float b) { return a >= b; });
        break;
      case CompareFunc::Always:
        bits = 0xFFFFu;
        break;
    }
    return uint16_t(bits);
  }

  void write_colors(const std::array<uint32_t, kBatchLanes>& pixel, const BatchOutput& out,
                    uint16_t live) const {
    const ColorMask& mask = state_.color_mask;
    for (uint32_t k = 0; k < state_.color_attachments; ++k) {
      glm::vec4* color = color_[k];
      const auto& channel = out.color[k];
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
        if (!(live & (1u << lane))) continue;
        glm::vec4& destination = color[pixel[lane]];
        glm::vec4 value(channel[0][lane], channel[1][lane], channel[2][lane], channel[3][lane]);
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
  uint32_t height_;
  std::array<glm::vec4*, kMaxColorAttachments> color_{};
  float* depth_ = nullptr;
  uint32_t* primitive_id_ = nullptr;
  uint32_t* draw_id_ = nullptr;
};

}  // namespace shadelab
