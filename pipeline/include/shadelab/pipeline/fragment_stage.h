// The fragment stage: a batch of 2x2 quads at a time, each quad of one triangle.
// Takes: a batch of 2x2 quads with, for each, its set-up triangle and interpolation data,
// its coverage and its exact edge values (from raster/tile_rasterizer.h), the draw's fragment
// state. Produces: the batch's fragments shaded and, where they survive, written to the
// framebuffer: colour (blended, masked), depth, primitive id, draw id, and where the
// framebuffer keeps them, the overdraw count and the winning fragment's quad masks.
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

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#else
#include <chrono>
#endif

#include "shadelab/api.h"
#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/pipeline/statistics.h"
#include "shadelab/pipeline/trace.h"
#include "shadelab/raster/triangle_setup.h"

SHADELAB_API_BEGIN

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
  uint32_t draw_id = 0;                 // written where the framebuffer has a draw-id attachment
  bool any_perspective = false;         // some component is smooth: compute perspective weights
  const TraceRequest* trace = nullptr;  // the pixels to trace, when the draw traces
  std::array<InterpolationMode, kMaxVaryingComponents> mode{};
};

// A cheap monotonic count for splitting a tile's time between stages: the time-stamp
// counter (about 13 ns to read here, a third of steady_clock), else steady_clock's ticks.
// Only ratios of counts are used, so its unit never matters.
inline uint64_t cycle_count() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

// cycle_count() once every instruction before it has executed: RDTSCP waits for them, RDTSC
// does not, and is read as soon as it is issued, up to a reorder buffer of work ahead of the
// instructions before it. The split's laps end with it, so that a lap ends when its stage's
// work is done: with RDTSC, the shading's long dependency chains (a division for the
// perspective weights, square roots and divisions to normalize) ran on past the lap's end,
// were counted in the stages after it, and shading's cost per lane depended on the scene
// (docs/benchmarks.md has the figures). It is how a profiler that samples at retirement
// attributes time: a stage's latency that other work could have overlapped is the stage's.
// Elsewhere, steady_clock, which orders nothing.
inline uint64_t cycle_count_after_earlier_instructions() {
#if defined(__x86_64__) || defined(__i386__)
  unsigned processor_id;  // what RDTSCP also reads (IA32_TSC_AUX); not used
  return __rdtscp(&processor_id);
#else
  return cycle_count();
#endif
}

// The stage-time split samples one batch in this many. Reading the counter four times per
// batch costs about 50 ns, 3.5 % of the overdraw frame when one batch in 8 is sampled
// (measured with RDTSC, bench_pipeline; the RDTSCP laps measured no slower); one in 32
// costs under 1 %, and still samples 65k batches of that frame and 10k of the dragon's,
// enough for a split good to a few percent.
inline constexpr uint64_t kTimedBatchInterval = 32;

struct FragmentCounters {
  uint64_t invocations = 0;
  uint64_t helpers = 0;
  uint64_t early_depth_rejects = 0;
  uint64_t late_depth_rejects = 0;
  uint64_t discarded = 0;
  uint64_t samples_passed = 0;
  uint64_t multi_triangle_batch_lanes = 0;
  // Stage times (cycle_count() units): all of the tile's rasterization and shading, and,
  // in the sampled batches, what went to fragment shading (interpolation and the shader)
  // and to per-fragment operations (depth tests, blending, writes).
  uint64_t batches = 0, timed_batches = 0;
  uint64_t tile_cycles = 0, shading_cycles = 0, output_cycles = 0;
  // Not a count: the tile's batch number b is timed when (b + timing_phase) is a multiple
  // of kTimedBatchInterval. Tiles get different phases, so that the first batch of every
  // tile (which finds the tile's framebuffer lines and the shader's data cold) is not
  // always one of those timed: with hundreds of tiles of a few batches each it would be
  // most of them, and the split would overstate shading on small draws.
  uint64_t timing_phase = 0;

  FragmentCounters& operator+=(const FragmentCounters& other) {
    invocations += other.invocations;
    helpers += other.helpers;
    early_depth_rejects += other.early_depth_rejects;
    late_depth_rejects += other.late_depth_rejects;
    discarded += other.discarded;
    samples_passed += other.samples_passed;
    multi_triangle_batch_lanes += other.multi_triangle_batch_lanes;
    batches += other.batches;
    timed_batches += other.timed_batches;
    tile_cycles += other.tile_cycles;
    shading_cycles += other.shading_cycles;
    output_cycles += other.output_cycles;
    return *this;
  }
};

// Splits stats.raster_and_fragment_ns, the tile pass's wall time, into its four parts
// (statistics.h). `pass_cycles`: the pass's wall time in cycle_count() units; `threads`:
// how many threads could take a tile (the pool's, at most one per tile). The threads'
// busy share is their tiles' cycles over threads x pass_cycles; each stage gets the busy
// time in proportion to its sampled cycles, scaled up by batches / timed_batches.
void split_raster_time(const FragmentCounters& fragments, uint64_t pass_cycles, uint32_t threads,
                       DrawStatistics& stats);

// split_raster_time's `threads` for a pass of `tiles` tiles on a pool of `pool_threads`:
// one per tile at most, and one for a single tile, which ThreadPool::for_each_index runs
// on the calling thread alone.
inline uint32_t tile_pass_threads(uint32_t pool_threads, uint64_t tiles) {
  return tiles <= 1 ? 1u : uint32_t(std::min<uint64_t>(tiles, std::max(1u, pool_threads)));
}

// Times the parts of one sampled batch: each lap() adds the cycles since the last to a
// counter, each mark taken once the work before it has executed. Does nothing for a batch
// that is not sampled.
class BatchTimer {
 public:
  explicit BatchTimer(bool on)
      : on_(on), mark_(on ? cycle_count_after_earlier_instructions() : 0) {}
  void lap(uint64_t& into) {
    if (!on_) return;
    const uint64_t now = cycle_count_after_earlier_instructions();
    into += now - mark_;
    mark_ = now;
  }

 private:
  bool on_;
  uint64_t mark_;
};

// What the rasterizer hands over: up to kBatchQuads quads, no two covering one pixel, each with
// its triangle and that triangle's interpolation data, its origin (even x, y), which lanes
// are covered, and each edge function's exact value at the quad's lane 0; a lane's value
// adds the edge's per-pixel steps (from the triangle, edge()) for its offset in the quad.
// Shading pads a partial batch first: the quads past quad_count repeat quad 0.
struct QuadBatch {
  uint32_t quad_count = 0;
  std::array<const TriangleSetup*, kBatchQuads> triangle{};
  std::array<const float*, kBatchQuads> interpolation{};
  std::array<int32_t, kBatchQuads> quad_x{}, quad_y{};
  uint16_t coverage = 0;                                   // bit l: lane l covered
  std::array<std::array<int64_t, kBatchQuads>, 3> edge{};  // edge[e][quad], at lane 0

  // Whether a quad at (x, y) covering `lanes` would cover a pixel one of the batch's quads
  // covers: the batch must be shaded first, so that each pixel sees its fragments in
  // primitive order. Quads that only share a place do not conflict: the triangles of a mesh
  // meet along edges, so consecutive small triangles often cover different pixels of one
  // quad, and every per-fragment operation touches only the covered lanes' pixels (helper
  // lanes write nothing). Without branches: the answer is a coin toss on such meshes.
  bool covers_pixels_of(int32_t x, int32_t y, uint32_t lanes) const {
    uint32_t shared = 0;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const uint32_t same_place =
          uint32_t(quad < quad_count) & uint32_t(quad_x[quad] == x) & uint32_t(quad_y[quad] == y);
      shared |= same_place ? (uint32_t(coverage) >> (4 * quad)) & lanes : 0u;
    }
    return shared != 0;
  }

  // Copies quad 0 into the quads past quad_count, so that shading reads every quad's data
  // with plain loads: selecting quad 0 per quad made the compiler gather from the batch,
  // and the gathers were a fifth of the small-triangle shading path.
  void pad() {
    for (uint32_t quad = quad_count; quad < kBatchQuads; ++quad) {
      triangle[quad] = triangle[0];
      interpolation[quad] = interpolation[0];
      quad_x[quad] = quad_x[0];
      quad_y[quad] = quad_y[0];
      for (int e = 0; e < 3; ++e) edge[e][quad] = edge[e][0];
    }
  }

  void clear() {
    quad_count = 0;
    coverage = 0;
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
    overdraw_ = framebuffer.has_overdraw() ? framebuffer.overdraw_data() : nullptr;
    if (framebuffer.has_quad_masks()) {
      quad_coverage_ = framebuffer.quad_coverage_data();
      helper_mask_ = framebuffer.helper_mask_data();
    }
  }

  // Shades `batch` (1 to kBatchQuads quads), after padding it (QuadBatch::pad). `trace`:
  // where this tile's fragment traces go, when the draw traces.
  void shade_batch(QuadBatch& batch, FragmentCounters& counters,
                   std::vector<FragmentTrace>* trace = nullptr) const {
    batch.pad();
    // A large triangle fills whole batches by itself: its constants are then the same in
    // every lane, and read as scalars (compiled separately: broadcasts, no gathers).
    bool one_triangle = true;
    for (uint32_t quad = 1; quad < batch.quad_count; ++quad)
      one_triangle = one_triangle && batch.triangle[quad] == batch.triangle[0];
    if (one_triangle)
      shade<true>(batch, counters, trace);
    else
      shade<false>(batch, counters, trace);
  }

 private:
  template <bool kOneTriangle>
  void shade(const QuadBatch& batch, FragmentCounters& counters,
             std::vector<FragmentTrace>* trace) const {
    const uint32_t lanes = 4 * batch.quad_count;
    // Every quad's data, padding quads' included (they repeat quad 0).
    const std::array<const TriangleSetup*, kBatchQuads>& tri = batch.triangle;
    const std::array<const float*, kBatchQuads>& interpolation = batch.interpolation;
    // Each lane's pixel index and window position. A quad's origin is always inside the
    // framebuffer; a lane past its right or top edge (odd sizes) is never covered and takes
    // the origin's index, so every index can be read.
    std::array<uint32_t, kBatchLanes> pixel;
    FragmentBatch<N> in;
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const int32_t x = batch.quad_x[quad], y = batch.quad_y[quad];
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
        const int64_t origin = batch.edge[e][quad];
        const EdgeFunction function = shadelab::edge(*tri[quad], e);
        const int64_t step_x = function.step_x(), step_y = function.step_y();
        edge[e][4 * quad + 0] = origin;
        edge[e][4 * quad + 1] = origin + step_x;
        edge[e][4 * quad + 2] = origin + step_y;
        edge[e][4 * quad + 3] = origin + step_x + step_y;
      }
    }
    // Each lane's triangle constants, so that what follows runs over all lanes at once.
    alignas(64) LaneArray inv_twice_area, z0, z1, z2, inv_w0, inv_w1, inv_w2;
    const TriangleSetup& first = *tri[0];
    // Lane `lane`'s value of a triangle constant: its own, or the one triangle's.
    const auto constant = [](const LaneArray& per_lane, float shared, uint32_t lane) {
      if constexpr (kOneTriangle)
        return shared;
      else
        return per_lane[lane];
    };
    for (uint32_t quad = 0; quad < kBatchQuads && !kOneTriangle; ++quad) {
      const TriangleSetup& t = *tri[quad];
      for (uint32_t i = 4 * quad; i < 4 * quad + 4; ++i) {
        inv_twice_area[i] = t.inv_twice_area;
        z0[i] = t.z[0];
        z1[i] = t.z[1];
        z2[i] = t.z[2];
        inv_w0[i] = t.inv_w[0];
        inv_w1[i] = t.inv_w[1];
        inv_w2[i] = t.inv_w[2];
      }
    }
    alignas(64) LaneArray b0, b1, b2, depth;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const float inv_area = constant(inv_twice_area, first.inv_twice_area, lane);
      b0[lane] = float(edge[0][lane]) * inv_area;
      b1[lane] = float(edge[1][lane]) * inv_area;
      b2[lane] = float(edge[2][lane]) * inv_area;
      const float za = constant(z0, first.z[0], lane), zb = constant(z1, first.z[1], lane),
                  zc = constant(z2, first.z[2], lane);
      const float z = za + b1[lane] * (zb - za) + b2[lane] * (zc - za);
      depth[lane] = std::min(std::max(z, state_.depth_min), state_.depth_max);
    }

    // Tracing: the lanes on traced pixels, and what the depth buffer held there before.
    TraceRecord record;
    if (trace) [[unlikely]] {
      record.sink = trace;
      for (uint32_t lane = 0; lane < lanes; ++lane) {
        const int32_t x = batch.quad_x[lane / 4] + int32_t(lane & 1);
        const int32_t y = batch.quad_y[lane / 4] + int32_t((lane >> 1) & 1u);
        if (uint32_t(x) < width_ && uint32_t(y) < height_ && state_.trace->contains(x, y))
          record.lanes |= uint16_t(1u << lane);
        record.stored_depth[lane] = depth_ ? depth_[pixel[lane]] : 0.0f;
      }
      record.batch = &batch;
      record.tri = &tri;
      record.interpolation = &interpolation;
      record.edge = &edge;
      record.b0 = &b0;
      record.b1 = &b1;
      record.b2 = &b2;
      record.depth = &depth;
      record.pixel = &pixel;
    }

    // Covered lanes are inside the framebuffer (the rasterizer's bounds), so their pixel
    // indices are their own.
    if (overdraw_) [[unlikely]] {
      for (uint32_t lane = 0; lane < lanes; ++lane)
        if (batch.coverage & (1u << lane)) ++overdraw_[pixel[lane]];
    }

    const bool timed = (counters.batches++ + counters.timing_phase) % kTimedBatchInterval == 0;
    counters.timed_batches += timed ? 1 : 0;
    BatchTimer timer(timed);
    uint16_t live = batch.coverage;
    if (state_.early_depth) {
      live = depth_test(pixel, depth, live);
      counters.early_depth_rejects += std::popcount(unsigned(batch.coverage & ~live));
      record.early_passed = live;
      if (live == 0) {
        timer.lap(counters.output_cycles);
        if (record.lanes) write_trace(record);
        return;
      }
    }
    timer.lap(counters.output_cycles);

    // gl_FragCoord.xy, once the batch is known to have a fragment to shade (on a mesh of
    // small triangles, most batches behind the front surface end at the early depth test).
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      for (uint32_t i = 0; i < 4; ++i) {
        in.frag_x[4 * quad + i] = float(batch.quad_x[quad] + int32_t(i & 1)) + 0.5f;
        in.frag_y[4 * quad + i] = float(batch.quad_y[quad] + int32_t(i >> 1)) + 0.5f;
      }
    }

    // Perspective-correct weights b_i / w_i, normalized; their sum is the interpolated 1/w.
    alignas(64) LaneArray p1, p2, inv_w;
    record.p1 = &p1;
    record.p2 = &p2;
    record.inv_w = &inv_w;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const float q0 = b0[lane] * constant(inv_w0, first.inv_w[0], lane);
      const float q1 = b1[lane] * constant(inv_w1, first.inv_w[1], lane);
      const float q2 = b2[lane] * constant(inv_w2, first.inv_w[2], lane);
      inv_w[lane] = q0 + q1 + q2;
      const float normalize = 1.0f / inv_w[lane];
      p1[lane] = q1 * normalize;
      p2[lane] = q2 * normalize;
    }

    if constexpr (N > 0) {
      if constexpr (kOneTriangle) {
        const float* f0 = interpolation[0];
        const float* d1 = f0 + N;
        const float* d2 = d1 + N;
        for (uint32_t c = 0; c < N; ++c) {
          LaneArray& out = in.varyings[c];
          const InterpolationMode mode = state_.mode[c];
          if (mode == InterpolationMode::Flat) {
            out.fill(f0[c]);
            continue;
          }
          const LaneArray& w1 = mode == InterpolationMode::Smooth ? p1 : b1;
          const LaneArray& w2 = mode == InterpolationMode::Smooth ? p2 : b2;
          // Read once: `out` could alias the arena as far as the compiler knows.
          const float base = f0[c], step1 = d1[c], step2 = d2[c];
          for (uint32_t lane = 0; lane < kBatchLanes; ++lane)
            out[lane] = base + w1[lane] * step1 + w2[lane] * step2;
        }
      }
      // Otherwise per component: each lane's f0, d1 = f1 - f0 and d2 = f2 - f0 from its
      // triangle. A flat component needs only f0, and is done before d1 and d2 are read:
      // read ahead of that test, GCC loads them as scalars and spreads each with a
      // shuffle; read after it, each is a broadcast load. On AVX2 the shuffles are what
      // limit these batches (2 to 5 % of their shading, docs/benchmarks.md).
      for (uint32_t c = 0; c < N && !kOneTriangle; ++c) {
        LaneArray& out = in.varyings[c];
        const InterpolationMode mode = state_.mode[c];
        alignas(64) LaneArray f0, d1, d2;
        for (uint32_t quad = 0; quad < kBatchQuads; ++quad)
          for (uint32_t i = 0; i < 4; ++i) f0[4 * quad + i] = interpolation[quad][c];
        if (mode == InterpolationMode::Flat) {
          out = f0;
          continue;
        }
        for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
          const float* data = interpolation[quad];
          for (uint32_t i = 0; i < 4; ++i) {
            d1[4 * quad + i] = data[N + c];
            d2[4 * quad + i] = data[2 * N + c];
          }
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
    record.in = &in;
    record.out = &out;
    record.shaded = live;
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
    timer.lap(counters.shading_cycles);
    // Helpers are the other lanes of quads that have a live lane; a quad the early depth
    // test emptied is shaded only because it shares the batch, and is not counted, so the
    // counts do not depend on how quads were batched (but for multi_triangle_batch_lanes,
    // which counts by batch).
    const int shaded = std::popcount(unsigned(live));
    int active_quads = 0;
    for (uint32_t quad = 0; quad < batch.quad_count; ++quad)
      active_quads += (live >> (4 * quad)) & 0xFu ? 1 : 0;
    counters.invocations += shaded;
    counters.helpers += 4 * active_quads - shaded;
    if constexpr (!kOneTriangle) counters.multi_triangle_batch_lanes += 4 * active_quads;

    if constexpr (shader_discards<S>()) {
      const uint16_t discarded = live & out.discard_mask;
      counters.discarded += std::popcount(unsigned(discarded));
      live &= uint16_t(~discarded);
    }
    record.discarded = uint16_t(record.shaded & ~live);
    if (!state_.early_depth && state_.depth_test) {
      if constexpr (shader_writes_depth<S>()) {
        for (uint32_t lane = 0; lane < lanes; ++lane)
          depth[lane] = std::min(std::max(out.depth[lane], state_.depth_min), state_.depth_max);
      }
      const uint16_t passed = depth_test(pixel, depth, live);
      counters.late_depth_rejects += std::popcount(unsigned(live & ~passed));
      record.late_tested = live;
      live = passed;
    }
    counters.samples_passed += std::popcount(unsigned(live));
    record.written = live;
    if (live == 0) {
      timer.lap(counters.output_cycles);
      if (record.lanes) write_trace(record);
      return;
    }
    write_colors(pixel, out, live);
    if (primitive_id_)
      for_each_lane(
          live, [&](uint32_t lane) { primitive_id_[pixel[lane]] = tri[lane / 4]->primitive_id; });
    if (draw_id_)
      for_each_lane(live, [&](uint32_t lane) { draw_id_[pixel[lane]] = state_.draw_id; });
    if (quad_coverage_) [[unlikely]] {
      for (uint32_t lane = 0; lane < lanes; ++lane) {
        if (!(live & (1u << lane))) continue;
        const uint32_t shift = 4 * (lane / 4);
        quad_coverage_[pixel[lane]] = uint8_t((batch.coverage >> shift) & 0xFu);
        helper_mask_[pixel[lane]] = uint8_t((in.helper_mask >> shift) & 0xFu);
      }
    }
    timer.lap(counters.output_cycles);
    if (record.lanes) [[unlikely]]
      write_trace(record);
  }

  // What a traced batch got as far as it went: pointers to the batch's arrays (null for
  // what it did not reach) and the lane masks of each step.
  struct TraceRecord {
    std::vector<FragmentTrace>* sink = nullptr;
    uint16_t lanes = 0;  // lanes on traced pixels
    alignas(64) LaneArray stored_depth;
    const QuadBatch* batch = nullptr;
    const std::array<const TriangleSetup*, kBatchQuads>* tri = nullptr;
    const std::array<const float*, kBatchQuads>* interpolation = nullptr;
    const std::array<std::array<int64_t, kBatchLanes>, 3>* edge = nullptr;
    const LaneArray *b0 = nullptr, *b1 = nullptr, *b2 = nullptr, *depth = nullptr;
    const LaneArray *p1 = nullptr, *p2 = nullptr, *inv_w = nullptr;
    const std::array<uint32_t, kBatchLanes>* pixel = nullptr;
    const FragmentBatch<N>* in = nullptr;
    const BatchOutput* out = nullptr;
    uint16_t early_passed = 0xFFFFu;  // covered lanes the early depth test passed
    uint16_t shaded = 0;              // lanes shaded as fragments (not helpers)
    uint16_t discarded = 0;
    uint16_t late_tested = 0;  // lanes the late depth test saw
    uint16_t written = 0;
  };

  // Appends the traced lanes' records: every covered lane, and the helper lanes of quads
  // that were shaded (the other lanes of a batch's quads are not invocations).
  // Out of line and cold: a draw without a trace must not pay for this code in its loop.
  [[gnu::noinline, gnu::cold]] void write_trace(const TraceRecord& r) const {
    const QuadBatch& batch = *r.batch;
    for (uint32_t lane = 0; lane < 4 * batch.quad_count; ++lane) {
      const uint16_t bit = uint16_t(1u << lane);
      if (!(r.lanes & bit)) continue;
      const uint32_t quad = lane / 4;
      const bool covered = batch.coverage & bit;
      const bool quad_shaded = r.in && ((r.shaded >> (4 * quad)) & 0xFu);
      if (!covered && !quad_shaded) continue;
      const TriangleSetup& t = *(*r.tri)[quad];
      FragmentTrace f;
      f.draw_id = state_.draw_id;
      f.primitive_id = t.primitive_id;
      f.x = batch.quad_x[quad] + int32_t(lane & 1);
      f.y = batch.quad_y[quad] + int32_t((lane >> 1) & 1u);
      f.covered = covered;
      f.shaded = quad_shaded;
      f.helper = quad_shaded && !(r.shaded & bit);
      f.fixed_x = t.x;
      f.fixed_y = t.y;
      f.window_z = t.z;
      f.inv_w = t.inv_w;
      f.front_facing = t.front_facing();
      for (int e = 0; e < 3; ++e) {
        f.edge[e] = (*r.edge)[e][lane];
        f.edge_inclusive[e] = t.flags & (TriangleSetup::kInclusiveEdge0 << e);
      }
      f.twice_area = int64_t(t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) -
                     int64_t(t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
      f.screen_barycentric = {(*r.b0)[lane], (*r.b1)[lane], (*r.b2)[lane]};
      const float* data = (*r.interpolation)[quad];
      for (uint32_t c = 0; c < N; ++c)
        f.qualifier.push_back(state_.mode[c] == InterpolationMode::Smooth ? Qualifier::Smooth
                              : state_.mode[c] == InterpolationMode::NoPerspective
                                  ? Qualifier::NoPerspective
                                  : Qualifier::Flat);
      for (uint32_t v = 0; v < 3; ++v)
        for (uint32_t c = 0; c < N; ++c)
          f.vertex_varyings.push_back(v == 0 ? data[c] : data[c] + data[v * N + c]);
      if (r.p1) {
        const float p1 = (*r.p1)[lane], p2 = (*r.p2)[lane];
        f.perspective_barycentric = {1.0f - p1 - p2, p1, p2};
        f.interpolated = true;
        f.frag_w = (*r.inv_w)[lane];
      }
      if (r.in && quad_shaded)
        for (uint32_t c = 0; c < N; ++c) f.varyings.push_back(r.in->varyings[c][lane]);
      f.depth = (*r.depth)[lane];
      f.stored_depth = r.stored_depth[lane];
      if (covered && state_.depth_test) {
        if (state_.early_depth)
          f.depth_test =
              (r.early_passed & bit) ? DepthTestResult::Passed : DepthTestResult::FailedEarly;
        else if (r.late_tested & bit)
          f.depth_test = (r.written & bit) ? DepthTestResult::Passed : DepthTestResult::FailedLate;
      }
      f.discarded = r.discarded & bit;
      if (r.out && quad_shaded)
        f.shader_color = glm::vec4(r.out->color[0][0][lane], r.out->color[0][1][lane],
                                   r.out->color[0][2][lane], r.out->color[0][3][lane]);
      f.written = r.written & bit;
      if (f.written && state_.color_attachments > 0) f.written_color = color_[0][(*r.pixel)[lane]];
      r.sink->push_back(std::move(f));
    }
  }

  // Calls visit(lane) for each lane set in `mask`, in lane order: one loop trip per lane
  // written, where a test per lane would mispredict on the scattered masks of small
  // triangles. A full batch (a large triangle's) runs a fixed loop the compiler unrolls.
  template <class Visit>
  static void for_each_lane(uint32_t mask, Visit&& visit) {
    if (mask == (1u << kBatchLanes) - 1) {
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane) visit(lane);
      return;
    }
    for (; mask != 0; mask &= mask - 1) visit(uint32_t(std::countr_zero(mask)));
  }

  // Tests the lanes of `mask` against the depth buffer; writes the passing depths when the
  // depth mask allows. Returns the passing lanes. The comparison runs over all lanes at
  // once (every lane's pixel index can be read; see shade_batch).
  uint16_t depth_test(const std::array<uint32_t, kBatchLanes>& pixel, const LaneArray& depth,
                      uint16_t mask) const {
    alignas(64) LaneArray stored;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) stored[lane] = depth_[pixel[lane]];
    const uint16_t passed = compare_lanes(state_.depth_func, depth, stored) & mask;
    if (state_.depth_write)
      for_each_lane(passed, [&](uint32_t lane) { depth_[pixel[lane]] = depth[lane]; });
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
    // Read once: as far as the compiler knows, a colour store could change the state, so
    // testing it per lane reloaded it per lane (the overdraw frame's writes).
    const bool replace = !state_.blend.enabled && mask.all();
    for (uint32_t k = 0; k < state_.color_attachments; ++k) {
      glm::vec4* color = color_[k];
      const auto& channel = out.color[k];
      if (replace) {
        for_each_lane(live, [&](uint32_t lane) {
          color[pixel[lane]] =
              glm::vec4(channel[0][lane], channel[1][lane], channel[2][lane], channel[3][lane]);
        });
        continue;
      }
      for_each_lane(live, [&](uint32_t lane) {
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
      });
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
  uint32_t* overdraw_ = nullptr;
  uint8_t* quad_coverage_ = nullptr;
  uint8_t* helper_mask_ = nullptr;
};

}  // namespace shadelab

SHADELAB_API_END
