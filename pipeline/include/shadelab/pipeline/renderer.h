// The entry point: a Renderer owns the threads and scratch memory, and draws.
//
//   shadelab::Renderer renderer({.threads = 2});
//   shadelab::Framebuffer framebuffer(640, 480);
//   shadelab::DrawStatistics stats =
//       renderer.draw<MyShader>(framebuffer, state, input, uniforms);
//
// A draw runs the whole pipeline: vertex stage -> primitive assembly, clipping, setup and
// binning -> tiles rasterized and shaded in parallel. The result is bit-identical for
// every thread count and tile size. One Renderer draws one draw at a time (concurrent
// calls are serialized); use one Renderer per thread to draw in parallel.
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/pipeline/float_mode.h"
#include "shadelab/pipeline/fragment_stage.h"
#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/primitive_stage.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/pipeline/statistics.h"
#include "shadelab/pipeline/thread_pool.h"
#include "shadelab/pipeline/vertex_stage.h"
#include "shadelab/raster/tile_rasterizer.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Measured in bench/ on 2 threads at 1920x1080 (README, Benchmarks): 128 and 256 beat
// llvmpipe's 64 by 5-10 % on both frame benchmarks (fewer bin entries, less per-tile
// setup of each triangle), 16 and 32 lose 10-30 %. 128 rather than 256 keeps 135 tiles at
// 1080p, enough to balance many more than two threads.
inline constexpr uint32_t kDefaultTileSize = 128;
inline constexpr uint32_t kMinTileSize = 8;
inline constexpr uint32_t kMaxTileSize = 1024;

// gl_VertexID bound for draws without attributes (vertex shaders that generate geometry
// from gl_VertexID); it bounds the per-draw vertex storage at 2^24 vertices.
inline constexpr uint32_t kMaxAttributelessVertices = 1u << 24;

// glClear's values; an attachment whose value is absent is left alone.
struct ClearValues {
  std::optional<glm::vec4> color{};  // every colour attachment
  std::optional<float> depth{};
  std::optional<uint32_t> primitive_id{};
  std::optional<uint32_t> draw_id{};
  bool fragment_counts = false;  // overdraw and the quad masks to 0
};

struct RendererOptions {
  uint32_t threads = 0;                   // 0: one per hardware thread; 1: the calling thread only
  uint32_t tile_size = kDefaultTileSize;  // even, kMinTileSize to kMaxTileSize
};

// What the pipeline needs to know of a shader, taken off its type once per draw.
struct ShaderInterface {
  uint32_t components = 0;
  std::array<Qualifier, kMaxVaryingComponents> component_qualifier{};
  uint32_t varying_count = 0;  // declared varyings (the indices overrides name)
  std::array<uint32_t, kMaxVaryingComponents> varying_first_component{};
  std::array<uint32_t, kMaxVaryingComponents> varying_components{};
  bool discards = false;
  bool writes_depth = false;
  uint32_t color_outputs = 1;
};

template <class S>
ShaderInterface describe_shader() {
  ShaderInterface info;
  info.discards = shader_discards<S>();
  info.writes_depth = shader_writes_depth<S>();
  info.color_outputs = shader_color_outputs<S>();
  for (const Varying& varying : S::varyings) {
    info.varying_first_component[info.varying_count] = info.components;
    info.varying_components[info.varying_count] = varying.components;
    ++info.varying_count;
    for (uint32_t c = 0; c < varying.components; ++c)
      info.component_qualifier[info.components++] = varying.qualifier;
  }
  return info;
}

// Everything decided once per draw, after validation.
struct DrawPlan {
  uint32_t vertex_count = 0;
  PrimitiveStageState primitive;
  FragmentState fragment;
};

class Renderer {
 public:
  explicit Renderer(RendererOptions options = {});

  uint32_t threads() const { return pool_.threads(); }
  uint32_t tile_size() const { return tile_size_; }
  // The renderer's threads, for work that should share them (the cross-check's ray cast).
  ThreadPool& thread_pool() { return pool_; }

  // Draws with shader S. Throws shadelab::Error, naming the draw, for invalid input;
  // exceptions a shader throws propagate, with the renderer still usable. With `trace`,
  // records every fragment generated on trace->request's pixels into trace->fragments
  // (pipeline/trace.h); without, the draw does no tracing work at all.
  template <Shader S>
  DrawStatistics draw(Framebuffer& framebuffer, const PipelineState& state, const DrawInput& input,
                      const typename S::Uniforms& uniforms, DrawTrace* trace = nullptr);

  // glClear on the renderer's threads (a 1080p colour + depth clear is 40 MB of stores).
  void clear(Framebuffer& framebuffer, const ClearValues& values);

 private:
  // Validates a draw and decides its per-draw state.
  DrawPlan plan_draw(uint64_t draw_id, const Framebuffer& framebuffer, const PipelineState& state,
                     const DrawInput& input, const ShaderInterface& shader) const;
  // Orders a traced draw's records and adds what only the draw knows: the vertices each
  // primitive came from, the provoking one, and which set-up vertices the clipper made.
  void complete_trace(uint64_t draw_id, const PipelineState& state, const DrawInput& input,
                      std::vector<std::vector<FragmentTrace>>& tile_traces, DrawTrace& trace) const;

  using Clock = std::chrono::steady_clock;
  static uint64_t elapsed_ns(Clock::time_point from, Clock::time_point to) {
    return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(to - from).count());
  }

  ThreadPool pool_;
  uint32_t tile_size_;
  std::mutex mutex_;
  uint64_t next_draw_id_ = 0;
  // Scratch reused from draw to draw, so a steady frame loop allocates nothing.
  ShadedVertices shaded_;
  std::vector<TileBins> chunks_;
  std::vector<FragmentCounters> tile_counters_;
};

template <Shader S>
DrawStatistics Renderer::draw(Framebuffer& framebuffer, const PipelineState& state,
                              const DrawInput& input, const typename S::Uniforms& uniforms,
                              DrawTrace* trace) {
  std::lock_guard lock(mutex_);
  // The draw's own work on this thread (its constants, the pass's split) computes as the
  // pool's loops do.
  const PipelineFloatMode mode;
  const uint64_t draw_id = next_draw_id_++;
  const ShaderInterface shader = describe_shader<S>();
  DrawPlan plan = plan_draw(draw_id, framebuffer, state, input, shader);
  std::vector<std::vector<FragmentTrace>> tile_traces;
  if (trace) {
    plan.fragment.trace = &trace->request;
    tile_traces.resize(plan.primitive.grid.count());
  }

  DrawStatistics stats;
  stats.draw_id = draw_id;
  stats.vertices_submitted = input.count;

  const auto vertex_start = Clock::now();
  mark_referenced_vertices(pool_, draw_id, input, plan.vertex_count, shader.components, shaded_);
  stats.vertex_shader_invocations = shade_vertices<S>(
      pool_, input, uniforms, {&plan.primitive.clip_planes, &plan.primitive.setup}, shaded_);
  const auto setup_start = Clock::now();

  const PrimitiveCounters primitives =
      run_primitive_stage(pool_, plan.primitive, input, shaded_, chunks_);
  const auto raster_start = Clock::now();
  // The pass in cycle_count() units, from where raster_and_fragment_ns starts: what is not
  // in a tile (the counters' reset, the fragment stage's set-up, the threads' waits) is idle.
  const uint64_t pass_start = cycle_count();

  const TileGrid& grid = plan.primitive.grid;
  tile_counters_.assign(grid.count(), FragmentCounters{});
  const FragmentStage<S> stage(plan.fragment, framebuffer, uniforms);
  const std::span<const TileBins> chunks(chunks_);
  // Tiles are handed out column by column: each thread's share (thread_pool.h) is then a
  // band of whole columns, the same band every frame, so its part of the framebuffer stays
  // in its caches; and where one thread helps with another's share, the two shade tiles
  // one above the other, which touch disjoint memory, never the two sides of one cache
  // line of a row.
  pool_.for_each_index(grid.count(), [&](size_t order) {
    const size_t tile = (order % grid.tiles_y) * grid.tiles_x + order / grid.tiles_y;
    // The tile's pixels inside the draw's viewport and scissor, which bound every fragment.
    const PixelRect whole =
        tile_rect(grid, uint32_t(tile), framebuffer.width(), framebuffer.height());
    const PixelRect& scissor = plan.primitive.setup.scissor;
    const PixelRect rect{std::max(whole.min_x, scissor.min_x), std::max(whole.min_y, scissor.min_y),
                         std::min(whole.max_x, scissor.max_x),
                         std::min(whole.max_y, scissor.max_y)};
    // Counted locally and stored once: neighbouring tiles' counters share cache lines,
    // and updating them in place from two threads would serialize the threads.
    FragmentCounters counters;
    counters.timing_phase = tile;  // phases 0, 1, ..., 31, 0, ... across the tiles
    // Only tiles that meet the traced pixels trace: the others run as an untraced draw.
    const bool traced = trace && rect.min_x <= trace->request.pixels.max_x &&
                        rect.max_x >= trace->request.pixels.min_x &&
                        rect.min_y <= trace->request.pixels.max_y &&
                        rect.max_y >= trace->request.pixels.min_y;
    const uint64_t tile_start = cycle_count();
    rasterize_tile(uint32_t(tile), rect, chunks, stage, counters,
                   traced ? &tile_traces[tile] : nullptr);
    counters.tile_cycles = cycle_count() - tile_start;
    tile_counters_[tile] = counters;
  });
  const uint64_t pass_cycles = cycle_count() - pass_start;
  const auto raster_end = Clock::now();
  if (trace) complete_trace(draw_id, state, input, tile_traces, *trace);

  FragmentCounters fragments;
  for (const FragmentCounters& tile : tile_counters_) fragments += tile;

  stats.primitives_submitted = primitives.primitives_submitted;
  stats.clipping_input_primitives = primitives.clipping_input;
  stats.clipping_output_primitives = primitives.clipping_output;
  stats.clipped_primitives = primitives.clipped;
  stats.nonfinite_primitives = primitives.nonfinite;
  stats.culled_primitives = primitives.culled;
  stats.degenerate_primitives = primitives.degenerate;
  stats.outside_scissor_primitives = primitives.outside_scissor;
  stats.rasterized_primitives = primitives.rasterized;
  stats.tiles_touched = primitives.tiles_touched;
  stats.fragment_shader_invocations = fragments.invocations;
  stats.helper_invocations = fragments.helpers;
  stats.early_depth_rejects = fragments.early_depth_rejects;
  stats.late_depth_rejects = fragments.late_depth_rejects;
  stats.discarded_fragments = fragments.discarded;
  stats.samples_passed = fragments.samples_passed;
  stats.multi_triangle_batch_lanes = fragments.multi_triangle_batch_lanes;
  stats.vertex_stage_ns = elapsed_ns(vertex_start, setup_start);
  stats.setup_and_binning_ns = elapsed_ns(setup_start, raster_start);
  stats.raster_and_fragment_ns = elapsed_ns(raster_start, raster_end);
  split_raster_time(fragments, pass_cycles, tile_pass_threads(pool_.threads(), grid.count()),
                    stats);
  return stats;
}

}  // namespace shadelab

SHADELAB_API_END
