// The fragment stage: one batch of 2x2 quads at a time (raster/src/quad_batch.h), in five steps:
//   interpolate  each lane's pixel, exact edge values, screen-space barycentrics and depth;
//   early depth  the depth test before shading, when the shader neither discards nor
//                writes depth;
//   shade        the perspective weights, then the shader's kernel (kernel.h), which
//                interpolates the varyings and runs the shader;
//   late tests   discard, and otherwise the depth test after shading;
//   write        colour (blended, masked), primitive and draw ids, the quad masks.
// Takes: the batches of the tile rasterizer, the draw's FragmentState, a kernel and its
// uniforms. Produces: the batches' surviving fragments in the framebuffer, and the tile's
// FragmentCounters.
// Multisampling: a fragment is a pixel with a covered sample; it is shaded once, at the
// pixel's centre, and the depth test, depth and colour writes and ids are per covered sample,
// depth interpolated at the sample from its exact edge values. Shaded per sample, a batch
// is shaded once for each sample, its outputs going to that sample alone.
// Guarantees: barycentrics come from the exact edge values; smooth varyings are
// perspective-correct, noperspective linear in window space, flat the provoking value bit
// for bit; a varying equal at the three vertices interpolates to exactly that value; helper
// lanes run the shader and never write; early depth testing only when the shader neither
// discards nor writes depth; GL's order of per-fragment operations otherwise.
// Compiled once, for two FragmentInstrumentations: the plain one that draws use, and one
// that also traces, times the stages and counts fragments where a draw asks for any of it.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec4.hpp>

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#else
#include <chrono>
#endif

#include "quad_batch.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/state.h"
#include "shadelab/core/statistics.h"
#include "shadelab/core/trace.h"
#include "tile_bins.h"

namespace shadelab {

// SampleLanes::centroid of a lane whose centroid is its pixel's centre.
inline constexpr uint8_t kCentroidAtCentre = 0xFF;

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
  bool discards = false;                // the shader may discard
  bool writes_depth = false;            // the shader writes gl_FragDepth
  bool any_centroid = false;            // some component is centroid
  bool interpolates_at = false;         // the kernel calls interpolate_at_*
  bool time_stages = false;             // sample the stage split (DrawStatistics)
  const TraceRequest* trace = nullptr;  // the pixels to trace, when the draw traces
  std::array<InterpolationMode, kMaxVaryingComponents> mode{};
  SamplePattern samples;  // the framebuffer's
  // Multisample framebuffers only (renderer.cpp, add_multisample_state): the samples
  // glSampleMaski and glSampleCoverage leave (all when disabled); whether the shader runs
  // once per covered sample, and with every varying at its sample (minimum sample
  // shading) or only the sample ones; alpha to coverage; gl_SampleMask written.
  uint32_t sample_mask = ~0u;
  bool sample_shading = false;
  bool all_at_sample = false;
  bool alpha_to_coverage = false;
  bool writes_sample_mask = false;
};

// A cheap monotonic count for splitting a tile's time between stages: the time-stamp
// counter (a third of steady_clock's cost to read), else steady_clock's ticks.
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
// work is done: with RDTSC, the shading's long dependency chains ran on past the lap's end,
// were counted in the stages after it, and shading's cost per lane depended on the scene
// (docs/benchmarks.md). It is how a profiler that samples at retirement attributes time.
inline uint64_t cycle_count_after_earlier_instructions() {
#if defined(__x86_64__) || defined(__i386__)
  unsigned processor_id;  // what RDTSCP also reads (IA32_TSC_AUX); not used
  return __rdtscp(&processor_id);
#else
  return cycle_count();
#endif
}

// The stage-time split samples one batch in this many: few enough to cost almost nothing,
// and still tens of thousands of a 1080p frame's batches, enough for a split good to a
// few percent (docs/benchmarks.md).
inline constexpr uint64_t kTimedBatchInterval = 32;

struct FragmentCounters {
  uint64_t invocations = 0;
  uint64_t helpers = 0;
  uint64_t early_depth_rejects = 0;
  uint64_t late_depth_rejects = 0;
  uint64_t discarded = 0;
  uint64_t samples_passed = 0;
  uint64_t multi_triangle_batch_lanes = 0;
  // Stage times (cycle_count() units), when the draw times them: all of the tile's
  // rasterization and shading, and, in the sampled batches, what went to fragment shading
  // (interpolation and the shader) and to per-fragment operations (depth tests, blending,
  // writes).
  uint64_t batches = 0, timed_batches = 0;
  uint64_t tile_cycles = 0, shading_cycles = 0, output_cycles = 0;
  // Not a count: the tile's batch number b is timed when (b + timing_phase) is a multiple
  // of kTimedBatchInterval. Tiles get different phases, so that the first batch of every
  // tile (which finds the tile's framebuffer lines and the shader's data cold) is not
  // always one of those timed.
  uint64_t timing_phase = 0;

  FragmentCounters& operator+=(const FragmentCounters& other);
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

// What a fragment stage records besides the framebuffer's colour, depth and ids. Each part
// is compiled in or out, so the plain stage has no code for any of them; the instrumented
// one still does each only where the draw asks for it (a trace, DrawStatistics' stage
// split, a framebuffer with fragment counts).
struct FragmentInstrumentation {
  bool trace = false;            // FragmentTrace records of the traced pixels
  bool stage_times = false;      // the sampled split of the tile pass
  bool fragment_counts = false;  // the overdraw count and the winning fragment's quad masks
};
inline constexpr FragmentInstrumentation kPlainFragments{};
inline constexpr FragmentInstrumentation kInstrumentedFragments{true, true, true};

template <FragmentInstrumentation I>
class FragmentStage {
 public:
  FragmentStage(const FragmentState& state, Framebuffer& framebuffer, const ShaderKernel& kernel,
                const void* uniforms);

  // Rasterizes tile `tile` (its pixels `rect`, inside the draw's) from the binned `chunks`
  // (raster/src/tile_rasterizer.h) and shades its quads, one batch at a time. `trace`: where
  // the tile's fragment traces go, when the tile traces.
  void shade_tile(uint32_t tile, const PixelRect& rect, std::span<const TileBins> chunks,
                  FragmentCounters& counters, std::vector<FragmentTrace>* trace) const;

  // The draw asks for something only the instrumented stage does.
  static bool needed(const FragmentState& state, const Framebuffer& framebuffer) {
    return state.time_stages || framebuffer.has_overdraw() || framebuffer.has_quad_masks();
  }

 private:
  struct Lanes;
  struct SampleLanes;
  struct Masks;
  struct TraceRecord;

  // The steps, each its own function to read, compiled into run() as one (always_inline):
  // called apart, the lanes' arrays go through memory between them, and the frames slow
  // down measurably (docs/performance.md).
  void shade_tile_samples(uint32_t tile, const PixelRect& rect, std::span<const TileBins> chunks,
                          FragmentCounters& counters, std::vector<FragmentTrace>* trace) const;
  // The kernel's input with its pointers into `lanes`, and the draw's modes.
  FragmentKernelInput kernel_input(Lanes& lanes) const;
  // Shades `batch` (1 to kBatchQuads quads), after padding it (QuadBatch::pad), in the
  // tile's `lanes` and kernel input `in` (shade_tile). kMultisample: the framebuffer has
  // several samples (compiled apart, so that a single-sample draw has no code for them).
  template <bool kMultisample>
  void shade_batch(QuadBatch& batch, Lanes& lanes, FragmentKernelInput& in,
                   FragmentCounters& counters, std::vector<FragmentTrace>* trace) const;
  template <bool kOneTriangle, bool kMultisample>
  void run(const QuadBatch& batch, Lanes& lanes, FragmentKernelInput& in,
           FragmentCounters& counters, std::vector<FragmentTrace>* trace) const;
  template <bool kOneTriangle>
  [[gnu::always_inline]] void interpolate(const QuadBatch& batch, Lanes& lanes) const;
  template <bool kMultisample>
  [[gnu::always_inline]] uint16_t early_depth(Lanes& lanes, uint16_t covered,
                                              FragmentCounters& counters) const;
  template <bool kOneTriangle>
  [[gnu::always_inline]] void shade(const QuadBatch& batch, Lanes& lanes, Masks& masks,
                                    FragmentKernelInput& in, BatchOutput& out,
                                    FragmentCounters& counters) const;
  template <bool kMultisample>
  [[gnu::always_inline]] uint16_t late_tests(Lanes& lanes, const BatchOutput& out, Masks& masks,
                                             FragmentCounters& counters) const;
  template <bool kMultisample>
  [[gnu::always_inline]] void write(const QuadBatch& batch, const Lanes& lanes, const Masks& masks,
                                    const BatchOutput& out) const;

  [[gnu::always_inline]] uint16_t depth_test(const Lanes& lanes, uint16_t mask) const;
  // The multisample steps' own parts: each lane's covered samples and their depths; the
  // depth test and the writes per sample.
  void interpolate_samples(const QuadBatch& batch, Lanes& lanes) const;
  uint16_t sampled_lanes(const Lanes& lanes, uint16_t covered) const;
  void centroid_weights(const TriangleSetup& tri, const SampleSteps& to_sample, uint32_t lane,
                        Lanes& lanes) const;
  // Per-sample shading and interpolation at samples and offsets.
  template <bool kOneTriangle>
  void shade_per_sample(const QuadBatch& batch, Lanes& lanes, const Masks& masks,
                        FragmentKernelInput& in, FragmentCounters& counters,
                        TraceRecord* record) const;
  void sample_weights(const QuadBatch& batch, Lanes& lanes, uint32_t sample) const;
  void shade_at_sample(FragmentKernelInput& in, Lanes& lanes, uint32_t sample) const;
  void interpolation_planes(const QuadBatch& batch, Lanes& lanes) const;
  uint16_t shaded_coverage(Lanes& lanes, const BatchOutput& out, uint16_t live) const;
  uint16_t depth_test_samples(Lanes& lanes, uint16_t mask, bool fragment_depth) const;
  void write_samples(const QuadBatch& batch, const Lanes& lanes, const BatchOutput& out,
                     uint16_t live) const;
  [[gnu::always_inline]] void write_colors(const Lanes& lanes, const BatchOutput& out,
                                           uint16_t live) const;
  void count_fragments(const QuadBatch& batch, const Lanes& lanes, const Masks& masks) const;
  TraceRecord* begin_trace(const QuadBatch& batch, const Lanes& lanes, const Masks& masks,
                           std::vector<FragmentTrace>& sink, TraceRecord& record) const;
  void write_trace(const TraceRecord& record) const;
  void trace_values(const TraceRecord& record, uint32_t lane, FragmentTrace& trace) const;
  void trace_samples(const TraceRecord& record, uint32_t lane, FragmentTrace& trace) const;

  const FragmentState& state_;
  const ShaderKernel& kernel_;
  const void* uniforms_;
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

extern template class FragmentStage<kPlainFragments>;
extern template class FragmentStage<kInstrumentedFragments>;

}  // namespace shadelab
