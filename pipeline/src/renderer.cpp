// The draw.
// Takes: a framebuffer, the pipeline state, the vertex input, a shader kernel and its
// uniforms, and optionally the pixels to trace.
// Produces: the draw in the framebuffer, its DrawStatistics, and the traced fragments.
// Does: validates the draw and decides its per-draw state once (plan_draw), then runs the
// stages in order on the renderer's threads: the vertex stage, the primitive stage
// (assembly, clipping, setup, binning), the tile pass (rasterization and the fragment
// stage), and completes the trace and the statistics.
// Guarantees: bit-identical results for every thread count and tile size; a draw that is
// refused changes nothing in the framebuffer.
#include "shadelab/pipeline/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <variant>
#include <vector>

#include "fixed_point.h"
#include "float_mode.h"
#include "fragment_stage.h"
#include "primitive_assembly.h"
#include "primitive_stage.h"
#include "thread_pool.h"
#include "vertex_stage.h"

namespace shadelab {

// Everything decided once per draw, after validation.
struct DrawPlan {
  uint32_t vertex_count = 0;
  std::optional<uint32_t> restart_index;  // the index that restarts primitives, if any
  PrimitiveStageState primitive;
  FragmentState fragment;
};

struct Renderer::Impl {
  explicit Impl(const RendererOptions& options)
      : pool(options.threads), tile_size(options.tile_size), time_stages(options.time_stages) {}

  DrawPlan plan_draw(uint64_t draw_id, const Framebuffer& framebuffer, const PipelineState& state,
                     const DrawInput& input, const ShaderKernel& kernel) const;
  // The stages of a planned draw, `draw_index` its place in a multi-draw (gl_DrawID).
  DrawStatistics run_draw(uint64_t draw_id, uint32_t draw_index, DrawPlan& plan,
                          Framebuffer& framebuffer, const PipelineState& state,
                          const DrawInput& input, const ShaderKernel& kernel, UniformBlock uniforms,
                          DrawTrace* trace);
  // The tiles, each rasterized and shaded by one thread; fills tile_counters and returns
  // the pass's cycle_count() span.
  uint64_t run_tile_pass(const DrawPlan& plan, Framebuffer& framebuffer, const ShaderKernel& kernel,
                         const void* uniforms, DrawTrace* trace,
                         std::vector<std::vector<FragmentTrace>>& tile_traces);
  // Orders a traced draw's records and adds what only the draw knows: the vertices each
  // primitive came from, the provoking one, and the vertex shader's own values at the
  // set-up vertices that are the primitive's.
  void complete_trace(uint64_t draw_id, uint32_t instance, const PipelineState& state,
                      const DrawInput& input, const DrawAssembly& assembly,
                      std::vector<std::vector<FragmentTrace>>& tile_traces, DrawTrace& trace) const;

  ThreadPool pool;
  uint32_t tile_size;
  bool time_stages;
  std::mutex mutex;
  uint64_t next_draw_id = 0;
  // Scratch reused from draw to draw, so a steady frame loop allocates nothing.
  ShadedVertices shaded;
  std::vector<TileBins> chunks;
  std::vector<FragmentCounters> tile_counters;
};

namespace {

using Clock = std::chrono::steady_clock;

uint64_t elapsed_ns(Clock::time_point from, Clock::time_point to) {
  return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(to - from).count());
}

// glViewport's bounds: GL_MAX_VIEWPORT_DIMS for the size, and GL's viewport bounds range
// [-32768, 32767] for the offset; together they keep the viewport inside the guard band.
constexpr int32_t kMaxViewportSize = int32_t(kMaxFramebufferSize);
constexpr int32_t kViewportBoundsMin = -32768;
constexpr int32_t kViewportBoundsMax = 32767;

template <class... Parts>
[[noreturn]] void fail(uint64_t draw_id, const Parts&... parts) {
  std::ostringstream message;
  message << "draw " << draw_id << ": ";
  (message << ... << parts);
  throw Error(message.str());
}

size_t index_count(const IndexBuffer& indices) {
  if (auto* u16 = std::get_if<std::span<const uint16_t>>(&indices)) return u16->size();
  if (auto* u32 = std::get_if<std::span<const uint32_t>>(&indices)) return u32->size();
  return 0;
}

uint32_t validate_vertex_input(uint64_t draw_id, const DrawInput& input) {
  if (input.instance_count > kMaxInstances)
    fail(draw_id, "instance count ", input.instance_count, " is over the limit of ", kMaxInstances,
         " (kMaxInstances)");
  if (input.attributes.size() > kMaxVertexAttributes)
    fail(draw_id, "the draw has ", input.attributes.size(), " vertex attributes; at most ",
         kMaxVertexAttributes, " are supported (GL_MAX_VERTEX_ATTRIBS)");
  uint64_t vertex_count = kMaxAttributelessVertices;
  std::optional<size_t> first_per_vertex;
  for (size_t i = 0; i < input.attributes.size(); ++i) {
    const VertexAttribute& attribute = input.attributes[i];
    if (attribute.components < 1 || attribute.components > 4)
      fail(draw_id, "attribute ", i, " has ", attribute.components,
           " components; an attribute has 1 to 4");
    if (attribute.data.size() % attribute.components != 0)
      fail(draw_id, "attribute ", i, " holds ", attribute.data.size(),
           " floats, which is not a whole number of ", attribute.components, "-component vertices");
    const uint64_t count = attribute.data.size() / attribute.components;
    if (attribute.divisor > 0) {
      // Instance n reads element base_instance + n / divisor.
      const uint64_t needed =
          input.instance_count == 0
              ? 0
              : uint64_t(input.base_instance) + (input.instance_count - 1) / attribute.divisor + 1;
      if (count < needed)
        fail(draw_id, "attribute ", i, " (divisor ", attribute.divisor, ") holds ", count,
             " elements but ", input.instance_count, " instances from base instance ",
             input.base_instance, " read ", needed);
    } else if (!first_per_vertex) {
      first_per_vertex = i;
      vertex_count = count;
    } else if (count != vertex_count) {
      fail(draw_id, "attribute ", i, " holds ", count, " vertices but attribute ",
           *first_per_vertex, " holds ", vertex_count,
           "; every per-vertex attribute must hold the same number");
    }
  }
  if (vertex_count > 0xFFFFFFFFull)
    fail(draw_id, "the attributes hold ", vertex_count,
         " vertices; at most 2^32 - 1 are supported");

  const bool indexed = !std::holds_alternative<std::monostate>(input.indices);
  const uint64_t end = uint64_t(input.first) + input.count;
  if (!indexed && input.base_vertex != 0)
    fail(draw_id, "base vertex ", input.base_vertex,
         " is given to a draw without indices; it applies to indexed draws only");
  if (indexed) {
    const size_t available = index_count(input.indices);
    if (end > available)
      fail(draw_id, "indices ", input.first, " to ", end, " are drawn but the index buffer holds ",
           available);
  } else if (end > vertex_count) {
    fail(draw_id, "vertices ", input.first, " to ", end, " are drawn but ",
         first_per_vertex ? "the vertex buffers hold "
                          : "draws without per-vertex attributes allow ",
         vertex_count);
  }
  return uint32_t(vertex_count);
}

Viewport resolve_viewport(uint64_t draw_id, const Viewport& requested,
                          const Framebuffer& framebuffer) {
  Viewport viewport = requested;
  if (viewport.width == 0 && viewport.height == 0) {
    viewport.width = int32_t(framebuffer.width());
    viewport.height = int32_t(framebuffer.height());
  }
  if (viewport.width < 1 || viewport.width > kMaxViewportSize || viewport.height < 1 ||
      viewport.height > kMaxViewportSize)
    fail(draw_id, "viewport size ", viewport.width, "x", viewport.height, " is outside 1 to ",
         kMaxViewportSize, " (GL_MAX_VIEWPORT_DIMS)");
  if (viewport.x < kViewportBoundsMin || viewport.x > kViewportBoundsMax ||
      viewport.y < kViewportBoundsMin || viewport.y > kViewportBoundsMax)
    fail(draw_id, "viewport offset (", viewport.x, ", ", viewport.y, ") is outside [",
         kViewportBoundsMin, ", ", kViewportBoundsMax, "] (GL_VIEWPORT_BOUNDS_RANGE)");
  return viewport;
}

// The qualifier of every varying component: as the kernel declares it, then the draw's
// overrides.
std::array<Qualifier, kMaxVaryingComponents> resolve_qualifiers(uint64_t draw_id,
                                                                const PipelineState& state,
                                                                const ShaderKernel& kernel) {
  std::array<Qualifier, kMaxVaryingComponents> qualifier{};
  std::array<uint32_t, kMaxVaryingComponents> first_component{};
  uint32_t component = 0;
  for (uint32_t i = 0; i < kernel.varying_count; ++i) {
    first_component[i] = component;
    for (uint32_t c = 0; c < kernel.varyings[i].components; ++c)
      qualifier[component++] = kernel.varyings[i].qualifier;
  }
  for (const QualifierOverride& change : state.qualifier_overrides) {
    if (change.varying >= kernel.varying_count)
      fail(draw_id, "qualifier override names varying ", change.varying,
           " but the shader declares ", kernel.varying_count, " varyings");
    for (uint32_t c = 0; c < kernel.varyings[change.varying].components; ++c)
      qualifier[first_component[change.varying] + c] = change.qualifier;
  }
  return qualifier;
}

// The state resolved as GL resolves it: the viewport's default, the depth range clamped.
PipelineState resolve_state(uint64_t draw_id, const PipelineState& state,
                            const Framebuffer& framebuffer) {
  PipelineState resolved = state;
  resolved.viewport = resolve_viewport(draw_id, state.viewport, framebuffer);
  // glDepthRangef clamps both values to [0, 1].
  for (float* value : {&resolved.depth_range.near_value, &resolved.depth_range.far_value}) {
    if (!std::isfinite(*value)) fail(draw_id, "depth range value ", *value, " is not finite");
    *value = std::clamp(*value, 0.0f, 1.0f);
  }
  if (state.scissor && (state.scissor->width < 0 || state.scissor->height < 0))
    fail(draw_id, "scissor size ", state.scissor->width, "x", state.scissor->height,
         " is negative");
  return resolved;
}

InterpolationMode interpolation_mode(Qualifier qualifier) {
  switch (qualifier) {
    case Qualifier::Smooth:
      return InterpolationMode::Smooth;
    case Qualifier::NoPerspective:
      return InterpolationMode::NoPerspective;
    case Qualifier::Flat:
      return InterpolationMode::Flat;
    case Qualifier::Centroid:
      return InterpolationMode::SmoothCentroid;
    case Qualifier::NoPerspectiveCentroid:
      return InterpolationMode::NoPerspectiveCentroid;
    case Qualifier::Sample:
      return InterpolationMode::SmoothSample;
    case Qualifier::NoPerspectiveSample:
      return InterpolationMode::NoPerspectiveSample;
  }
  return InterpolationMode::Smooth;
}

FragmentState make_fragment_state(const PipelineState& state, const Framebuffer& framebuffer,
                                  const ShaderKernel& kernel,
                                  const std::array<Qualifier, kMaxVaryingComponents>& qualifier,
                                  uint64_t draw_id) {
  FragmentState fragment;
  fragment.depth_test = state.depth.test && framebuffer.has_depth();
  // GL writes depth only while the depth test is enabled.
  fragment.depth_write = fragment.depth_test && state.depth.write;
  fragment.depth_func = state.depth.func;
  fragment.discards = kernel.discards;
  fragment.writes_depth = kernel.writes_depth;
  fragment.early_depth = fragment.depth_test && !kernel.discards && !kernel.writes_depth;
  fragment.depth_min = std::min(state.depth_range.near_value, state.depth_range.far_value);
  fragment.depth_max = std::max(state.depth_range.near_value, state.depth_range.far_value);
  fragment.blend = state.blend;
  fragment.color_mask = state.color_mask;
  fragment.color_attachments =
      state.color_mask.none()
          ? 0
          : std::min(kernel.color_outputs, framebuffer.layout().color_attachments);
  fragment.write_primitive_id = framebuffer.has_primitive_id();
  fragment.draw_id = uint32_t(draw_id);
  for (uint32_t c = 0; c < kernel.components; ++c) {
    fragment.mode[c] = interpolation_mode(qualifier[c]);
    fragment.any_centroid = fragment.any_centroid || is_centroid(qualifier[c]);
    fragment.sample_shading = fragment.sample_shading || is_sample(qualifier[c]);
  }
  fragment.interpolates_at = kernel.interpolates_at;
  return fragment;
}

// The multisample part of the fragment state: how often the shader runs, and the coverage
// the fixed-function stages take away (docs/gl-rules.md, "Multisampling"). Nothing in a
// single-sample framebuffer, as in GL.
void add_multisample_state(uint64_t draw_id, const MultisampleState& state,
                           const ShaderKernel& kernel, uint32_t samples, FragmentState& fragment) {
  if (!std::isfinite(state.min_sample_shading))
    fail(draw_id, "min sample shading ", state.min_sample_shading, " is not finite");
  if (state.sample_coverage && !std::isfinite(state.sample_coverage->value))
    fail(draw_id, "sample coverage value ", state.sample_coverage->value, " is not finite");
  if (samples == 1) {
    fragment.sample_shading = false;
    return;
  }
  // glMinSampleShading clamps to [0, 1]; llvmpipe shades ceil(value * samples) samples,
  // and at every sample once that is more than one.
  const float min_sample_shading = std::clamp(state.min_sample_shading, 0.0f, 1.0f);
  fragment.all_at_sample = min_sample_shading * float(samples) > 1.0f;
  fragment.sample_shading =
      fragment.sample_shading || fragment.all_at_sample || kernel.sample_shading;
  fragment.sample_mask = state.sample_mask.value_or(~0u);
  if (state.sample_coverage) {
    const float value = std::clamp(state.sample_coverage->value, 0.0f, 1.0f);
    const uint32_t kept = uint32_t(value * float(samples));
    const uint32_t mask = (1u << kept) - 1u;
    fragment.sample_mask &= state.sample_coverage->invert ? ~mask : mask;
  }
  fragment.alpha_to_coverage = state.alpha_to_coverage;
  fragment.writes_sample_mask = kernel.writes_sample_mask;
  // Coverage decided by the shader's outputs must be known before a depth is written.
  if (fragment.alpha_to_coverage || fragment.writes_sample_mask) fragment.early_depth = false;
}

// The kernel as kernel_problem() checks it, and the uniforms it is given.
void check_kernel(uint64_t draw_id, const ShaderKernel& kernel, const UniformBlock& uniforms) {
  if (const std::optional<std::string> problem = kernel_problem(kernel)) fail(draw_id, *problem);
  if (uniforms.size != kernel.uniforms_size)
    fail(draw_id, "the shader reads ", kernel.uniforms_size, " bytes of uniforms but the draw ",
         "passes ", uniforms.size);
  if (!uniforms.data && uniforms.size > 0) fail(draw_id, "the draw's uniforms are null");
}

// The pixels of `tile` inside the draw's viewport and scissor, which bound every fragment.
PixelRect tile_pixels(const TileGrid& grid, uint32_t tile, const Framebuffer& framebuffer,
                      const PixelRect& scissor) {
  const PixelRect whole = tile_rect(grid, tile, framebuffer.width(), framebuffer.height());
  return {std::max(whole.min_x, scissor.min_x), std::max(whole.min_y, scissor.min_y),
          std::min(whole.max_x, scissor.max_x), std::min(whole.max_y, scissor.max_y)};
}

bool meets(const PixelRect& a, const PixelRect& b) {
  return a.min_x <= b.max_x && a.max_x >= b.min_x && a.min_y <= b.max_y && a.max_y >= b.min_y;
}

void add_counters(const PrimitiveCounters& primitives, const FragmentCounters& fragments,
                  DrawStatistics& stats) {
  stats.primitives_submitted = primitives.primitives_submitted;
  stats.clipping_input_primitives = primitives.clipping_input;
  stats.clipping_output_primitives = primitives.clipping_output;
  stats.clipped_primitives = primitives.clipped;
  stats.nonfinite_primitives = primitives.nonfinite;
  stats.culled_primitives = primitives.set_up(SetupResult::Culled);
  stats.degenerate_primitives = primitives.set_up(SetupResult::Degenerate);
  stats.outside_viewport_primitives = primitives.set_up(SetupResult::OutsideViewport);
  stats.between_pixel_centers_primitives = primitives.set_up(SetupResult::BetweenPixelCenters);
  stats.outside_scissor_primitives = primitives.set_up(SetupResult::OutsideScissor);
  stats.rasterized_primitives = primitives.rasterized();
  stats.tiles_touched = primitives.tiles_touched;
  stats.fragment_shader_invocations = fragments.invocations;
  stats.helper_invocations = fragments.helpers;
  stats.early_depth_rejects = fragments.early_depth_rejects;
  stats.late_depth_rejects = fragments.late_depth_rejects;
  stats.discarded_fragments = fragments.discarded;
  stats.samples_passed = fragments.samples_passed;
  stats.multi_triangle_batch_lanes = fragments.multi_triangle_batch_lanes;
}

}  // namespace

Renderer::Renderer(RendererOptions options) {
  if (options.tile_size < kMinTileSize || options.tile_size > kMaxTileSize ||
      options.tile_size % 2 != 0) {
    std::ostringstream message;
    message << "tile size " << options.tile_size << " is not an even number from " << kMinTileSize
            << " to " << kMaxTileSize;
    throw Error(message.str());
  }
  impl_ = std::make_unique<Impl>(options);
}

Renderer::~Renderer() = default;

uint32_t Renderer::threads() const {
  return impl_->pool.threads();
}

uint32_t Renderer::tile_size() const {
  return impl_->tile_size;
}

void Renderer::for_each_index(size_t count, void (*invoke)(void* context, size_t index),
                              void* context) {
  impl_->pool.for_each_index(count, [&](size_t i) { invoke(context, i); });
}

void Renderer::clear(Framebuffer& framebuffer, const ClearValues& values) {
  std::lock_guard lock(impl_->mutex);
  // Bands of rows, a few per thread, so the stores spread over all threads.
  const uint32_t height = framebuffer.height();
  const uint32_t bands = std::min(height, 4 * threads());
  const size_t width = framebuffer.width();
  impl_->pool.for_each_index(bands, [&](size_t band) {
    const size_t begin = width * (height * band / bands);
    const size_t end = width * (height * (band + 1) / bands);
    // The attachments with a value per sample.
    const size_t first = begin * framebuffer.samples(), last = end * framebuffer.samples();
    if (values.color) {
      for (uint32_t k = 0; k < framebuffer.layout().color_attachments; ++k)
        std::fill(framebuffer.color_data(k) + first, framebuffer.color_data(k) + last,
                  *values.color);
    }
    if (values.depth && framebuffer.has_depth())
      std::fill(framebuffer.depth_data() + first, framebuffer.depth_data() + last, *values.depth);
    if (values.primitive_id && framebuffer.has_primitive_id())
      std::fill(framebuffer.primitive_id_data() + first, framebuffer.primitive_id_data() + last,
                *values.primitive_id);
    if (values.draw_id && framebuffer.has_draw_id())
      std::fill(framebuffer.draw_id_data() + first, framebuffer.draw_id_data() + last,
                *values.draw_id);
    if (values.fragment_counts && framebuffer.has_overdraw())
      std::fill(framebuffer.overdraw_data() + begin, framebuffer.overdraw_data() + end, 0u);
    if (values.fragment_counts && framebuffer.has_quad_masks()) {
      std::fill(framebuffer.quad_coverage_data() + begin, framebuffer.quad_coverage_data() + end,
                uint8_t(0));
      std::fill(framebuffer.helper_mask_data() + begin, framebuffer.helper_mask_data() + end,
                uint8_t(0));
    }
  });
}

DrawStatistics Renderer::draw(Framebuffer& framebuffer, const PipelineState& state,
                              const DrawInput& input, const ShaderKernel& kernel,
                              UniformBlock uniforms, DrawTrace* trace) {
  Impl& r = *impl_;
  std::lock_guard lock(r.mutex);
  // The draw's own work on this thread (its constants, the pass's split) computes as the
  // pool's loops do.
  const PipelineFloatMode mode;
  const uint64_t draw_id = r.next_draw_id++;
  check_kernel(draw_id, kernel, uniforms);
  DrawPlan plan = r.plan_draw(draw_id, framebuffer, state, input, kernel);
  return r.run_draw(draw_id, 0, plan, framebuffer, state, input, kernel, uniforms, trace);
}

std::vector<DrawStatistics> Renderer::multi_draw(Framebuffer& framebuffer,
                                                 const PipelineState& state,
                                                 std::span<const DrawInput> draws,
                                                 const ShaderKernel& kernel, UniformBlock uniforms,
                                                 DrawTrace* trace) {
  Impl& r = *impl_;
  std::lock_guard lock(r.mutex);
  const PipelineFloatMode mode;
  // Every draw is planned (and so validated) before the first one runs.
  std::vector<uint64_t> draw_ids;
  std::vector<DrawPlan> plans;
  // Errors name the list's entry too.
  const auto in_entry = [](size_t entry, auto&& step) {
    try {
      return step();
    } catch (const Error& e) {
      throw Error("multi-draw entry " + std::to_string(entry) + ": " + e.what());
    }
  };
  for (const DrawInput& input : draws) {
    const uint64_t draw_id = r.next_draw_id++;
    plans.push_back(in_entry(plans.size(), [&] {
      check_kernel(draw_id, kernel, uniforms);
      DrawPlan plan = r.plan_draw(draw_id, framebuffer, state, input, kernel);
      check_vertex_indices(r.pool, draw_id, input, plan.restart_index, plan.vertex_count);
      return plan;
    }));
    draw_ids.push_back(draw_id);
  }
  std::vector<DrawStatistics> stats;
  for (uint32_t i = 0; i < draws.size(); ++i)
    stats.push_back(in_entry(i, [&] {
      return r.run_draw(draw_ids[i], i, plans[i], framebuffer, state, draws[i], kernel, uniforms,
                        trace);
    }));
  return stats;
}

DrawStatistics Renderer::Impl::run_draw(uint64_t draw_id, uint32_t draw_index, DrawPlan& plan,
                                        Framebuffer& framebuffer, const PipelineState& state,
                                        const DrawInput& input, const ShaderKernel& kernel,
                                        UniformBlock uniforms, DrawTrace* trace) {
  std::vector<std::vector<FragmentTrace>> tile_traces;
  if (trace) {
    plan.fragment.trace = &trace->request;
    tile_traces.resize(plan.primitive.grid.count());
  }

  DrawStatistics stats;
  stats.draw_id = draw_id;
  stats.vertices_submitted = uint64_t(input.count) * input.instance_count;
  const auto mark_start = Clock::now();
  mark_referenced_vertices(pool, draw_id, input, plan.restart_index, plan.vertex_count,
                           kernel.components, shaded);
  stats.vertex_stage_ns = elapsed_ns(mark_start, Clock::now());
  // Instance by instance, each one the whole pipeline: its primitives reach every pixel
  // after the last instance's, as GL orders them.
  PrimitiveCounters primitives;
  FragmentCounters fragments;
  uint64_t pass_cycles = 0;
  for (uint32_t instance = 0; instance < input.instance_count; ++instance) {
    const auto vertex_start = Clock::now();
    stats.vertex_shader_invocations +=
        shade_vertices(pool, input, instance, draw_index, kernel, uniforms.data,
                       {&plan.primitive.clip_planes, &plan.primitive.setup.viewport}, shaded);
    const auto setup_start = Clock::now();
    primitives += run_primitive_stage(pool, plan.primitive, input, shaded, chunks);
    const auto raster_start = Clock::now();
    pass_cycles += run_tile_pass(plan, framebuffer, kernel, uniforms.data, trace, tile_traces);
    const auto raster_end = Clock::now();
    if (trace)
      complete_trace(draw_id, instance, state, input, plan.primitive.assembly, tile_traces, *trace);
    for (const FragmentCounters& tile : tile_counters) fragments += tile;
    stats.vertex_stage_ns += elapsed_ns(vertex_start, setup_start);
    stats.setup_and_binning_ns += elapsed_ns(setup_start, raster_start);
    stats.raster_and_fragment_ns += elapsed_ns(raster_start, raster_end);
  }
  add_counters(primitives, fragments, stats);
  split_raster_time(fragments, pass_cycles,
                    tile_pass_threads(pool.threads(), plan.primitive.grid.count()), stats);
  return stats;
}

uint64_t Renderer::Impl::run_tile_pass(const DrawPlan& plan, Framebuffer& framebuffer,
                                       const ShaderKernel& kernel, const void* uniforms,
                                       DrawTrace* trace,
                                       std::vector<std::vector<FragmentTrace>>& tile_traces) {
  // The pass in cycle_count() units, from where raster_and_fragment_ns starts: what is not
  // in a tile (the counters' reset, the stages' set-up, the threads' waits) is idle.
  const uint64_t pass_start = cycle_count();
  const TileGrid& grid = plan.primitive.grid;
  tile_counters.assign(grid.count(), FragmentCounters{});
  const FragmentStage<kPlainFragments> plain(plan.fragment, framebuffer, kernel, uniforms);
  const FragmentStage<kInstrumentedFragments> instrumented(plan.fragment, framebuffer, kernel,
                                                           uniforms);
  const bool instrument_all =
      FragmentStage<kInstrumentedFragments>::needed(plan.fragment, framebuffer);
  const std::span<const TileBins> bins(chunks);
  // Tiles are handed out column by column: each thread's share (thread_pool.h) is then a
  // band of whole columns, the same band every frame, so its part of the framebuffer stays
  // in its caches; and where one thread helps with another's share, the two shade tiles
  // one above the other, which touch disjoint memory, never the two sides of one cache
  // line of a row.
  pool.for_each_index(grid.count(), [&](size_t order) {
    const uint32_t tile = uint32_t((order % grid.tiles_y) * grid.tiles_x + order / grid.tiles_y);
    const PixelRect rect = tile_pixels(grid, tile, framebuffer, plan.primitive.setup.draw_pixels);
    // Counted locally and stored once: neighbouring tiles' counters share cache lines,
    // and updating them in place from two threads would serialize the threads.
    FragmentCounters counters;
    counters.timing_phase = tile;  // phases 0, 1, ..., 31, 0, ... across the tiles
    // Only tiles that meet the traced pixels trace: the others run as an untraced draw.
    std::vector<FragmentTrace>* traces =
        trace && meets(rect, trace->request.pixels) ? &tile_traces[tile] : nullptr;
    const uint64_t tile_start = time_stages ? cycle_count() : 0;
    if (traces || instrument_all)
      instrumented.shade_tile(tile, rect, bins, counters, traces);
    else
      plain.shade_tile(tile, rect, bins, counters, nullptr);
    if (time_stages) counters.tile_cycles = cycle_count() - tile_start;
    tile_counters[tile] = counters;
  });
  return cycle_count() - pass_start;
}

DrawPlan Renderer::Impl::plan_draw(uint64_t draw_id, const Framebuffer& framebuffer,
                                   const PipelineState& state, const DrawInput& input,
                                   const ShaderKernel& kernel) const {
  DrawPlan plan;
  plan.vertex_count = validate_vertex_input(draw_id, input);
  const PipelineState resolved = resolve_state(draw_id, state, framebuffer);
  const std::array<Qualifier, kMaxVaryingComponents> qualifier =
      resolve_qualifiers(draw_id, state, kernel);

  PrimitiveStageState& primitive = plan.primitive;
  plan.restart_index = restart_index(state.primitive_restart, input.indices);
  primitive.assembly = assemble_draw(state, input);
  primitive.setup = make_setup_state(resolved, framebuffer.width(), framebuffer.height(),
                                     framebuffer.samples(), kernel.components, qualifier.data());
  primitive.grid = make_tile_grid(framebuffer.width(), framebuffer.height(), tile_size);
  // Guard-band planes: the NDC x (y) at which window x (y) reaches +-kGuardBandPixels.
  const ViewportTransform& viewport = primitive.setup.viewport;
  primitive.clip_planes =
      make_clip_planes((-kGuardBandPixels - viewport.offset_x) / viewport.scale_x,
                       (kGuardBandPixels - viewport.offset_x) / viewport.scale_x,
                       (-kGuardBandPixels - viewport.offset_y) / viewport.scale_y,
                       (kGuardBandPixels - viewport.offset_y) / viewport.scale_y);
  primitive.noperspective.fill(false);
  for (uint32_t c = 0; c < kernel.components; ++c)
    primitive.noperspective[c] = is_noperspective(qualifier[c]);

  plan.fragment = make_fragment_state(resolved, framebuffer, kernel, qualifier, draw_id);
  plan.fragment.samples = primitive.setup.samples;
  add_multisample_state(draw_id, state.multisample, kernel, framebuffer.samples(), plan.fragment);
  plan.fragment.time_stages = time_stages;
  return plan;
}

void Renderer::Impl::complete_trace(uint64_t draw_id, uint32_t instance, const PipelineState& state,
                                    const DrawInput& input, const DrawAssembly& assembly,
                                    std::vector<std::vector<FragmentTrace>>& tile_traces,
                                    DrawTrace& trace) const {
  std::vector<FragmentTrace>& out = trace.fragments;
  const size_t first = out.size();
  for (std::vector<FragmentTrace>& tile : tile_traces) {
    for (FragmentTrace& fragment : tile) out.push_back(std::move(fragment));
    tile.clear();
  }
  // Primitive order, then pixel; a tile keeps the order of a primitive's clipped pieces,
  // and a pixel lies in one tile, so the order is the same for every tile size.
  std::stable_sort(out.begin() + std::ptrdiff_t(first), out.end(),
                   [](const FragmentTrace& a, const FragmentTrace& b) {
                     if (a.primitive_id != b.primitive_id) return a.primitive_id < b.primitive_id;
                     return a.y != b.y ? a.y < b.y : a.x < b.x;
                   });
  for (size_t i = first; i < out.size(); ++i) {
    FragmentTrace& fragment = out[i];
    fragment.draw_id = draw_id;
    fragment.instance = instance;
    fragment.convention = state.provoking_vertex;
    const AssembledTriangle triangle = assembly.triangle(fragment.primitive_id);
    fragment.provoking = triangle.provoking;
    for (int k = 0; k < 3; ++k)
      fragment.vertex_index[k] = element_vertex(input, triangle.element[k]);
    // The set-up vertices that are the primitive's (setup recorded which) get the vertex
    // shader's values, flat components included.
    const uint32_t components = shaded.components;
    for (int v = 0; v < 3; ++v) {
      if (fragment.setup_vertex[v] < 0) continue;
      const float* values = shaded.varyings_of(fragment.vertex_index[fragment.setup_vertex[v]]);
      std::copy(values, values + components, fragment.vertex_varyings.begin() + v * components);
    }
  }
}

DrawStatistics& DrawStatistics::operator+=(const DrawStatistics& other) {
  vertices_submitted += other.vertices_submitted;
  primitives_submitted += other.primitives_submitted;
  vertex_shader_invocations += other.vertex_shader_invocations;
  clipping_input_primitives += other.clipping_input_primitives;
  clipping_output_primitives += other.clipping_output_primitives;
  fragment_shader_invocations += other.fragment_shader_invocations;
  clipped_primitives += other.clipped_primitives;
  nonfinite_primitives += other.nonfinite_primitives;
  culled_primitives += other.culled_primitives;
  degenerate_primitives += other.degenerate_primitives;
  outside_viewport_primitives += other.outside_viewport_primitives;
  between_pixel_centers_primitives += other.between_pixel_centers_primitives;
  outside_scissor_primitives += other.outside_scissor_primitives;
  rasterized_primitives += other.rasterized_primitives;
  tiles_touched += other.tiles_touched;
  helper_invocations += other.helper_invocations;
  early_depth_rejects += other.early_depth_rejects;
  late_depth_rejects += other.late_depth_rejects;
  discarded_fragments += other.discarded_fragments;
  samples_passed += other.samples_passed;
  multi_triangle_batch_lanes += other.multi_triangle_batch_lanes;
  vertex_stage_ns += other.vertex_stage_ns;
  setup_and_binning_ns += other.setup_and_binning_ns;
  raster_and_fragment_ns += other.raster_and_fragment_ns;
  rasterization_ns += other.rasterization_ns;
  fragment_shading_ns += other.fragment_shading_ns;
  output_ns += other.output_ns;
  raster_idle_ns += other.raster_idle_ns;
  return *this;
}

}  // namespace shadelab
