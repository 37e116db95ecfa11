#include "fragment_stage.h"

#include <algorithm>
#include <bit>
#include <type_traits>
#include <variant>

#include "tile_rasterizer.h"

namespace shadelab {

namespace {

// Calls visit(lane) for each lane set in `mask`, in lane order: one loop trip per lane
// written, where a test per lane would mispredict on the scattered masks of small
// triangles. A full batch (a large triangle's) runs a fixed loop the compiler unrolls.
template <class Visit>
[[gnu::always_inline]] inline void for_each_lane(uint32_t mask, Visit&& visit) {
  if (mask == (1u << kBatchLanes) - 1) {
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) visit(lane);
    return;
  }
  for (; mask != 0; mask &= mask - 1) visit(uint32_t(std::countr_zero(mask)));
}

// Bit l set where `incoming[l] func stored[l]` holds; the switch is outside the lane loop
// so each case is one vector comparison.
[[gnu::always_inline]] inline uint16_t compare_lanes(CompareFunc func, const LaneArray& incoming,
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

// Where a component of `mode` is interpolated (trace.h).
InterpolationSite site_of(InterpolationMode mode, bool multisample, bool all_at_sample) {
  if (mode == InterpolationMode::Flat) return InterpolationSite::None;
  if (!multisample) return InterpolationSite::Centre;
  if (all_at_sample || mode == InterpolationMode::SmoothSample ||
      mode == InterpolationMode::NoPerspectiveSample)
    return InterpolationSite::Sample;
  if (mode == InterpolationMode::SmoothCentroid || mode == InterpolationMode::NoPerspectiveCentroid)
    return InterpolationSite::Centroid;
  return InterpolationSite::Centre;
}

Qualifier qualifier_of(InterpolationMode mode) {
  switch (mode) {
    case InterpolationMode::Smooth:
      return Qualifier::Smooth;
    case InterpolationMode::NoPerspective:
      return Qualifier::NoPerspective;
    case InterpolationMode::Flat:
      return Qualifier::Flat;
    case InterpolationMode::SmoothCentroid:
      return Qualifier::Centroid;
    case InterpolationMode::NoPerspectiveCentroid:
      return Qualifier::NoPerspectiveCentroid;
    case InterpolationMode::SmoothSample:
      return Qualifier::Sample;
    case InterpolationMode::NoPerspectiveSample:
      return Qualifier::NoPerspectiveSample;
  }
  return Qualifier::Smooth;
}

}  // namespace

FragmentCounters& FragmentCounters::operator+=(const FragmentCounters& other) {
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

void split_raster_time(const FragmentCounters& fragments, uint64_t pass_cycles, uint32_t threads,
                       DrawStatistics& stats) {
  const uint64_t total = stats.raster_and_fragment_ns;
  stats.rasterization_ns = total;
  stats.fragment_shading_ns = stats.output_ns = stats.raster_idle_ns = 0;
  if (fragments.tile_cycles == 0) return;
  const double tiles = double(fragments.tile_cycles);
  const double capacity = double(threads) * double(pass_cycles);
  // A pass timed as shorter than its tiles (a coarse clock) counts as all busy.
  const double busy = capacity > tiles ? tiles / capacity : 1.0;
  const uint64_t working = uint64_t(double(total) * busy);
  stats.raster_idle_ns = total - working;
  stats.rasterization_ns = working;
  if (fragments.timed_batches == 0) return;
  // The sampled batches stand for all of them.
  const double per_sample = double(fragments.batches) / double(fragments.timed_batches);
  const double shading = std::min(tiles, double(fragments.shading_cycles) * per_sample);
  const double output = std::min(tiles - shading, double(fragments.output_cycles) * per_sample);
  stats.fragment_shading_ns = uint64_t(double(working) * shading / tiles);
  stats.output_ns = uint64_t(double(working) * output / tiles);
  stats.rasterization_ns = working - stats.fragment_shading_ns - stats.output_ns;
}

// ---- The batch's lanes, as the steps compute them ----

// Multisample draws only: each lane's covered samples (bit s; after a depth test, those
// that passed it; shaded per sample, those of the sample shaded), each sample's window
// depth, clamped (depth[s][lane]), and, where a varying is centroid, where it is
// interpolated and its weights there. Where the shader runs per sample or interpolates at
// samples: the samples' screen-space barycentrics (at_sample[3 s + i], the shaded one's
// and, for interpolate_at_*, every one's), and the shaded sample's perspective weights.
template <FragmentInstrumentation I>
struct FragmentStage<I>::SampleLanes {
  std::array<uint32_t, kBatchLanes> mask;
  std::array<uint32_t, kBatchLanes> mask_in;  // gl_SampleMaskIn
  alignas(64) std::array<LaneArray, kMaxSamples> depth;
  std::array<uint8_t, kBatchLanes> centroid;       // the sample, or kCentroidAtCentre
  alignas(64) LaneArray centroid_b1, centroid_b2;  // screen-space barycentrics there
  alignas(64) LaneArray centroid_p1, centroid_p2;  // perspective weights there
  alignas(64) std::array<LaneArray, 3 * kMaxSamples> at_sample;
  alignas(64) LaneArray sample_p1, sample_p2, sample_inv_w;
};

template <FragmentInstrumentation I>
struct FragmentStage<I>::Lanes {
  uint32_t count = 0;  // 4 * quad_count
  // Each lane's pixel index. A quad's origin is always inside the framebuffer; a lane past
  // its right or top edge (odd sizes) is never covered and takes the origin's index, so
  // every index can be read.
  std::array<uint32_t, kBatchLanes> pixel;
  SampleLanes* samples = nullptr;  // a multisample draw's (in the padding before `edge`)
  alignas(64) std::array<std::array<int64_t, kBatchLanes>, 3> edge;  // exact, at each sample
  alignas(64) LaneArray b0, b1, b2;                                  // screen-space barycentrics
  alignas(64) LaneArray depth;                                       // window depth, clamped
  // Each lane's triangle's 1 / w at its vertices (batches of several triangles only).
  alignas(64) LaneArray inv_w0, inv_w1, inv_w2;
  alignas(64) LaneArray p1, p2, inv_w;  // perspective weights b_i / w_i normalized, and 1 / w
  // Each quad's barycentric planes, where the kernel interpolates at offsets (kernel.h).
  std::array<std::array<float, 9>, kBatchQuads> plane;
};

// Which lanes got how far.
template <FragmentInstrumentation I>
struct FragmentStage<I>::Masks {
  uint16_t early_passed = 0xFFFFu;  // covered lanes the early depth test passed
  uint16_t live = 0;                // lanes still alive
  uint16_t shaded = 0;              // lanes shaded as fragments (not helpers)
  uint16_t helpers = 0;             // the batch's helper lanes
  uint16_t discarded = 0;
  uint16_t late_tested = 0;  // lanes the late depth test saw
  uint16_t written = 0;
};

// What a traced batch got as far as it went (null for what it did not reach).
template <FragmentInstrumentation I>
struct FragmentStage<I>::TraceRecord {
  std::vector<FragmentTrace>* sink = nullptr;
  uint16_t lanes = 0;  // lanes on traced pixels
  alignas(64) LaneArray stored_depth;
  const QuadBatch* batch = nullptr;
  const Lanes* values = nullptr;
  const Masks* masks = nullptr;
  bool interpolated = false;  // the perspective weights were computed
  const BatchOutput* out = nullptr;
  alignas(64) std::array<LaneArray, kMaxVaryingComponents> varyings;  // as the kernel had them
  int sample_id = -1;  // the sample shaded, when the batch is shaded per sample
  // Multisample draws: each lane's covered samples and their depths before the batch.
  std::array<uint32_t, kBatchLanes> covered_samples{};
  alignas(64) std::array<LaneArray, kMaxSamples> stored_sample_depth;
};

template <FragmentInstrumentation I>
FragmentStage<I>::FragmentStage(const FragmentState& state, Framebuffer& framebuffer,
                                const ShaderKernel& kernel, const void* uniforms)
    : state_(state),
      kernel_(kernel),
      uniforms_(uniforms),
      width_(framebuffer.width()),
      height_(framebuffer.height()) {
  for (uint32_t k = 0; k < state.color_attachments; ++k) color_[k] = framebuffer.color_data(k);
  depth_ = framebuffer.has_depth() ? framebuffer.depth_data() : nullptr;
  primitive_id_ = state.write_primitive_id ? framebuffer.primitive_id_data() : nullptr;
  draw_id_ = framebuffer.has_draw_id() ? framebuffer.draw_id_data() : nullptr;
  if constexpr (I.fragment_counts) {
    overdraw_ = framebuffer.has_overdraw() ? framebuffer.overdraw_data() : nullptr;
    if (framebuffer.has_quad_masks()) {
      quad_coverage_ = framebuffer.quad_coverage_data();
      helper_mask_ = framebuffer.helper_mask_data();
    }
  }
}

// Here, not in the renderer: the tile walk and the batches' shading are then one piece of
// code, as they were when the pipeline was a template of the shader.
template <FragmentInstrumentation I>
void FragmentStage<I>::shade_tile(uint32_t tile, const PixelRect& rect,
                                  std::span<const TileBins> chunks, FragmentCounters& counters,
                                  std::vector<FragmentTrace>* trace) const {
  if (state_.samples.multisample()) [[unlikely]] {
    shade_tile_samples(tile, rect, chunks, counters, trace);
    return;
  }
  // The lanes' arrays and the kernel's input, whose pointers into them and the draw's
  // modes are set once for all the tile's batches.
  Lanes lanes;
  FragmentKernelInput in = kernel_input(lanes);
  auto shade = [&](QuadBatch& batch) { shade_batch<false>(batch, lanes, in, counters, trace); };
  rasterize_tile<1>(tile, rect, chunks, state_.samples, shade);
}

// A function of its own, so that its sample arrays leave shade_tile's stack frame, and
// the single-sample stage's memory layout, as they were.
template <FragmentInstrumentation I>
[[gnu::noinline]] void FragmentStage<I>::shade_tile_samples(
    uint32_t tile, const PixelRect& rect, std::span<const TileBins> chunks,
    FragmentCounters& counters, std::vector<FragmentTrace>* trace) const {
  Lanes lanes;
  SampleLanes samples;
  lanes.samples = &samples;
  FragmentKernelInput in = kernel_input(lanes);
  in.weights[size_t(InterpolationMode::SmoothCentroid)] = {&samples.centroid_p1,
                                                           &samples.centroid_p2};
  in.weights[size_t(InterpolationMode::NoPerspectiveCentroid)] = {&samples.centroid_b1,
                                                                  &samples.centroid_b2};
  in.sample_count = state_.samples.count;
  in.sample_positions = sample_positions(state_.samples.count).data();
  in.sample_mask_in = &samples.mask_in;
  for (size_t i = 0; i < 3 * kMaxSamples; ++i) in.at_sample[i] = &samples.at_sample[i];
  auto shade = [&](QuadBatch& batch) { shade_batch<true>(batch, lanes, in, counters, trace); };
  switch (state_.samples.count) {
    case 2:
      rasterize_tile<2>(tile, rect, chunks, state_.samples, shade);
      break;
    case 4:
      rasterize_tile<4>(tile, rect, chunks, state_.samples, shade);
      break;
    default:
      rasterize_tile<8>(tile, rect, chunks, state_.samples, shade);
      break;
  }
}

template <FragmentInstrumentation I>
FragmentKernelInput FragmentStage<I>::kernel_input(Lanes& lanes) const {
  FragmentKernelInput in;
  in.frag_z = &lanes.depth;
  in.frag_w = &lanes.inv_w;
  in.modes = state_.mode.data();
  // One sample: the centroid and the sample are the centre, and cover the pixel.
  const std::array<const LaneArray*, 2> perspective{&lanes.p1, &lanes.p2};
  const std::array<const LaneArray*, 2> linear{&lanes.b1, &lanes.b2};
  in.weights = {perspective, linear, linear, perspective, linear, perspective, linear};
  in.sample_positions = sample_positions(1).data();
  in.at_centre = {&lanes.b0, &lanes.b1, &lanes.b2};
  for (size_t i = 0; i < 3; ++i) in.at_sample[i] = in.at_centre[i];
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) in.plane[quad] = &lanes.plane[quad];
  return in;
}

template <FragmentInstrumentation I>
template <bool kMultisample>
inline void FragmentStage<I>::shade_batch(QuadBatch& batch, Lanes& lanes, FragmentKernelInput& in,
                                          FragmentCounters& counters,
                                          std::vector<FragmentTrace>* trace) const {
  batch.pad();
  // A large triangle fills whole batches by itself: its constants are then the same in
  // every lane, and read as scalars (compiled separately: broadcasts, no gathers).
  if (batch.one_triangle())
    run<true, kMultisample>(batch, lanes, in, counters, trace);
  else
    run<false, kMultisample>(batch, lanes, in, counters, trace);
}

template <FragmentInstrumentation I>
template <bool kOneTriangle, bool kMultisample>
void FragmentStage<I>::run(const QuadBatch& batch, Lanes& lanes, FragmentKernelInput& in,
                           FragmentCounters& counters, std::vector<FragmentTrace>* trace) const {
  interpolate<kOneTriangle>(batch, lanes);
  if (state_.interpolates_at) [[unlikely]]
    interpolation_planes(batch, lanes);
  if constexpr (kMultisample) interpolate_samples(batch, lanes);
  Masks masks;

  [[maybe_unused]] std::conditional_t<I.trace, TraceRecord, std::monostate> traced;
  TraceRecord* record = nullptr;
  if constexpr (I.trace)
    if (trace) [[unlikely]]
      record = begin_trace(batch, lanes, masks, *trace, traced);
  // Covered lanes are inside the framebuffer (the rasterizer's bounds), so their pixel
  // indices are their own.
  if constexpr (I.fragment_counts) {
    if (overdraw_) [[unlikely]]
      for (uint32_t lane = 0; lane < lanes.count; ++lane)
        if (batch.coverage & (1u << lane)) ++overdraw_[lanes.pixel[lane]];
  }

  bool timed = false;
  if constexpr (I.stage_times) {
    timed = state_.time_stages &&
            (counters.batches++ + counters.timing_phase) % kTimedBatchInterval == 0;
    counters.timed_batches += timed ? 1 : 0;
  }
  BatchTimer timer(timed);
  // Multisampled, the lanes the sample mask left a sample.
  const uint16_t covered = kMultisample ? sampled_lanes(lanes, batch.coverage) : batch.coverage;
  masks.live = covered;
  if (state_.early_depth) {
    masks.live = masks.early_passed = early_depth<kMultisample>(lanes, covered, counters);
    if (masks.live == 0) {
      timer.lap(counters.output_cycles);
      if (record) write_trace(*record);
      return;
    }
  }
  timer.lap(counters.output_cycles);
  if constexpr (kMultisample) {
    if (state_.sample_shading) {
      shade_per_sample<kOneTriangle>(batch, lanes, masks, in, counters, record);
      timer.lap(counters.shading_cycles);
      return;
    }
  }

  BatchOutput out;
  in.varyings_out = record ? record->varyings.data() : nullptr;
  shade<kOneTriangle>(batch, lanes, masks, in, out, counters);
  if (record) {
    record->interpolated = true;
    record->out = &out;
  }
  timer.lap(counters.shading_cycles);

  if (late_tests<kMultisample>(lanes, out, masks, counters) != 0)
    write<kMultisample>(batch, lanes, masks, out);
  timer.lap(counters.output_cycles);
  if (record) [[unlikely]]
    write_trace(*record);
}

// The record of a batch on a traced tile: which lanes are on traced pixels, and what the
// depth buffer held there before. Null when none is.
template <FragmentInstrumentation I>
auto FragmentStage<I>::begin_trace(const QuadBatch& batch, const Lanes& lanes, const Masks& masks,
                                   std::vector<FragmentTrace>& sink, TraceRecord& record) const
    -> TraceRecord* {
  record.sink = &sink;
  for (uint32_t lane = 0; lane < lanes.count; ++lane) {
    const int32_t x = batch.quad_x[lane / 4] + int32_t(lane & 1);
    const int32_t y = batch.quad_y[lane / 4] + int32_t((lane >> 1) & 1u);
    if (uint32_t(x) < width_ && uint32_t(y) < height_ && state_.trace->contains(x, y))
      record.lanes |= uint16_t(1u << lane);
    // A covered lane's only: an uncovered one never reads the buffer, and another quad of
    // its batch may be about to write there, on one tile size and not on another.
    const bool covered = batch.coverage & (1u << lane);
    const uint32_t samples = state_.samples.count;
    const size_t first = size_t(lanes.pixel[lane]) * samples;  // sample 0's
    record.stored_depth[lane] = depth_ && covered ? depth_[first] : 0.0f;
    if (!lanes.samples) continue;
    record.covered_samples[lane] = covered ? lanes.samples->mask[lane] : 0u;
    for (uint32_t s = 0; s < samples; ++s)
      record.stored_sample_depth[s][lane] =
          depth_ && ((record.covered_samples[lane] >> s) & 1u) ? depth_[first + s] : 0.0f;
  }
  record.batch = &batch;
  record.values = &lanes;
  record.masks = &masks;
  return record.lanes ? &record : nullptr;
}

// Exact edge values at every lane's sample, then screen-space barycentrics (edge value
// over twice the area) and window depth.
template <FragmentInstrumentation I>
template <bool kOneTriangle>
inline void FragmentStage<I>::interpolate(const QuadBatch& batch, Lanes& lanes) const {
  // Every value the loops read but `lanes`, read first: as far as the compiler knows, a
  // store to `lanes` could change it, and reloading it per lane kept the loops scalar.
  const std::array<const TriangleSetup*, kBatchQuads>& tri = batch.triangle;
  const uint32_t width = width_, height = height_;
  const float depth_min = state_.depth_min, depth_max = state_.depth_max;
  const TriangleSetup& first = *tri[0];
  const float first_inv_area = first.inv_twice_area;
  const float first_z0 = first.z[0], first_z1 = first.z[1], first_z2 = first.z[2];
  lanes.count = 4 * batch.quad_count;
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    const int32_t x = batch.quad_x[quad], y = batch.quad_y[quad];
    const uint32_t origin = uint32_t(y) * width + uint32_t(x);
    const bool has_right = uint32_t(x) + 1 < width, has_top = uint32_t(y) + 1 < height;
    for (uint32_t i = 0; i < 4; ++i) {
      const bool right = i & 1, top = i >> 1;
      lanes.pixel[4 * quad + i] = (right && !has_right) || (top && !has_top)
                                      ? origin
                                      : origin + (right ? 1 : 0) + (top ? width : 0);
    }
  }
  for (int e = 0; e < 3; ++e) {
    for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
      const int64_t origin = batch.edge[e][quad];
      const EdgeFunction function = shadelab::edge(*tri[quad], e);
      const int64_t step_x = function.step_x(), step_y = function.step_y();
      lanes.edge[e][4 * quad + 0] = origin;
      lanes.edge[e][4 * quad + 1] = origin + step_x;
      lanes.edge[e][4 * quad + 2] = origin + step_y;
      lanes.edge[e][4 * quad + 3] = origin + step_x + step_y;
    }
  }
  // Each lane's triangle constants, so that what follows runs over all lanes at once; a
  // batch of one triangle reads them as scalars instead.
  alignas(64) LaneArray inv_twice_area, z0, z1, z2;
  for (uint32_t quad = 0; quad < kBatchQuads && !kOneTriangle; ++quad) {
    const TriangleSetup& t = *tri[quad];
    for (uint32_t i = 4 * quad; i < 4 * quad + 4; ++i) {
      inv_twice_area[i] = t.inv_twice_area;
      z0[i] = t.z[0];
      z1[i] = t.z[1];
      z2[i] = t.z[2];
      lanes.inv_w0[i] = t.inv_w[0];
      lanes.inv_w1[i] = t.inv_w[1];
      lanes.inv_w2[i] = t.inv_w[2];
    }
  }
  const auto constant = [](const LaneArray& per_lane, float shared, uint32_t lane) {
    if constexpr (kOneTriangle)
      return shared;
    else
      return per_lane[lane];
  };
  for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
    const float inv_area = constant(inv_twice_area, first_inv_area, lane);
    const float b0 = float(lanes.edge[0][lane]) * inv_area;
    const float b1 = float(lanes.edge[1][lane]) * inv_area;
    const float b2 = float(lanes.edge[2][lane]) * inv_area;
    const float za = constant(z0, first_z0, lane), zb = constant(z1, first_z1, lane),
                zc = constant(z2, first_z2, lane);
    const float z = za + b1 * (zb - za) + b2 * (zc - za);
    lanes.b0[lane] = b0;
    lanes.b1[lane] = b1;
    lanes.b2[lane] = b2;
    lanes.depth[lane] = std::min(std::max(z, depth_min), depth_max);
  }
}

template <FragmentInstrumentation I>
template <bool kMultisample>
inline uint16_t FragmentStage<I>::early_depth(Lanes& lanes, uint16_t covered,
                                              FragmentCounters& counters) const {
  const uint16_t passed =
      kMultisample ? depth_test_samples(lanes, covered, false) : depth_test(lanes, covered);
  counters.early_depth_rejects += std::popcount(unsigned(covered & ~passed));
  return passed;
}

// The perspective weights, then the kernel; counts the invocations.
template <FragmentInstrumentation I>
template <bool kOneTriangle>
inline void FragmentStage<I>::shade(const QuadBatch& batch, Lanes& lanes, Masks& masks,
                                    FragmentKernelInput& in, BatchOutput& out,
                                    FragmentCounters& counters) const {
  // Read first, as in interpolate().
  const TriangleSetup& first = *batch.triangle[0];
  const float first_inv_w0 = first.inv_w[0], first_inv_w1 = first.inv_w[1],
              first_inv_w2 = first.inv_w[2];
  const auto constant = [](const LaneArray& per_lane, float shared, uint32_t lane) {
    if constexpr (kOneTriangle)
      return shared;
    else
      return per_lane[lane];
  };
  // Perspective-correct weights b_i / w_i, normalized; their sum is the interpolated 1/w.
  for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
    const float q0 = lanes.b0[lane] * constant(lanes.inv_w0, first_inv_w0, lane);
    const float q1 = lanes.b1[lane] * constant(lanes.inv_w1, first_inv_w1, lane);
    const float q2 = lanes.b2[lane] * constant(lanes.inv_w2, first_inv_w2, lane);
    const float inv_w = q0 + q1 + q2;
    const float normalize = 1.0f / inv_w;
    lanes.inv_w[lane] = inv_w;
    lanes.p1[lane] = q1 * normalize;
    lanes.p2[lane] = q2 * normalize;
  }

  // The batch's part of the kernel's input; the rest shade_tile set.
  in.quad_count = batch.quad_count;
  in.quad_x = batch.quad_x;
  in.quad_y = batch.quad_y;
  in.front_facing_mask = 0;
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    in.primitive_id[quad] = batch.triangle[quad]->primitive_id;
    if (batch.triangle[quad]->front_facing()) in.front_facing_mask |= uint16_t(0xFu << (4 * quad));
  }
  masks.helpers = uint16_t(~masks.live & ((1u << lanes.count) - 1u));
  in.helper_mask = masks.helpers;
  in.interpolation = batch.interpolation;
  in.one_triangle = kOneTriangle;
  masks.shaded = masks.live;
  kernel_.shade_fragments(uniforms_, in, out);

  // Helpers are the other lanes of quads that have a live lane; a quad the early depth
  // test emptied is shaded only because it shares the batch, and is not counted, so the
  // counts do not depend on how quads were batched (but for multi_triangle_batch_lanes,
  // which counts by batch).
  const int shaded = std::popcount(unsigned(masks.live));
  int active_quads = 0;
  for (uint32_t quad = 0; quad < batch.quad_count; ++quad)
    active_quads += (masks.live >> (4 * quad)) & 0xFu ? 1 : 0;
  counters.invocations += shaded;
  counters.helpers += 4 * active_quads - shaded;
  if constexpr (!kOneTriangle) counters.multi_triangle_batch_lanes += 4 * active_quads;
}

// Discard, then the depth test after shading where it did not run before. Returns the
// lanes that reach the framebuffer.
template <FragmentInstrumentation I>
template <bool kMultisample>
inline uint16_t FragmentStage<I>::late_tests(Lanes& lanes, const BatchOutput& out, Masks& masks,
                                             FragmentCounters& counters) const {
  if (state_.discards) {
    const uint16_t discarded = masks.live & out.discard_mask;
    counters.discarded += std::popcount(unsigned(discarded));
    masks.live &= uint16_t(~discarded);
  }
  masks.discarded = uint16_t(masks.shaded & ~masks.live);
  if constexpr (kMultisample)
    if (state_.alpha_to_coverage || state_.writes_sample_mask)
      masks.live = shaded_coverage(lanes, out, masks.live);
  if (!state_.early_depth && state_.depth_test) {
    if (state_.writes_depth)
      for (uint32_t lane = 0; lane < lanes.count; ++lane)
        lanes.depth[lane] = std::min(std::max(out.depth[lane], state_.depth_min), state_.depth_max);
    const uint16_t passed = kMultisample
                                ? depth_test_samples(lanes, masks.live, state_.writes_depth)
                                : depth_test(lanes, masks.live);
    counters.late_depth_rejects += std::popcount(unsigned(masks.live & ~passed));
    masks.late_tested = masks.live;
    masks.live = passed;
  }
  if constexpr (kMultisample)
    for_each_lane(masks.live, [&](uint32_t lane) {
      counters.samples_passed += uint64_t(std::popcount(lanes.samples->mask[lane]));
    });
  else
    counters.samples_passed += std::popcount(unsigned(masks.live));
  masks.written = masks.live;
  return masks.live;
}

template <FragmentInstrumentation I>
template <bool kMultisample>
inline void FragmentStage<I>::write(const QuadBatch& batch, const Lanes& lanes, const Masks& masks,
                                    const BatchOutput& out) const {
  const uint16_t live = masks.written;
  if constexpr (kMultisample) {
    write_samples(batch, lanes, out, live);
  } else {
    write_colors(lanes, out, live);
    if (primitive_id_)
      for_each_lane(live, [&](uint32_t lane) {
        primitive_id_[lanes.pixel[lane]] = batch.triangle[lane / 4]->primitive_id;
      });
    if (draw_id_)
      for_each_lane(live, [&](uint32_t lane) { draw_id_[lanes.pixel[lane]] = state_.draw_id; });
  }
  if constexpr (I.fragment_counts)
    if (quad_coverage_) [[unlikely]]
      count_fragments(batch, lanes, masks);
}

// The quad masks of each written lane's fragment.
template <FragmentInstrumentation I>
void FragmentStage<I>::count_fragments(const QuadBatch& batch, const Lanes& lanes,
                                       const Masks& masks) const {
  for (uint32_t lane = 0; lane < lanes.count; ++lane) {
    if (!(masks.written & (1u << lane))) continue;
    const uint32_t shift = 4 * (lane / 4);
    quad_coverage_[lanes.pixel[lane]] = uint8_t((batch.coverage >> shift) & 0xFu);
    helper_mask_[lanes.pixel[lane]] = uint8_t((masks.helpers >> shift) & 0xFu);
  }
}

// Tests the lanes of `mask` against the depth buffer; writes the passing depths when the
// depth mask allows. Returns the passing lanes. The comparison runs over all lanes at
// once (every lane's pixel index can be read).
template <FragmentInstrumentation I>
inline uint16_t FragmentStage<I>::depth_test(const Lanes& lanes, uint16_t mask) const {
  alignas(64) LaneArray stored;
  for (uint32_t lane = 0; lane < kBatchLanes; ++lane) stored[lane] = depth_[lanes.pixel[lane]];
  const uint16_t passed = compare_lanes(state_.depth_func, lanes.depth, stored) & mask;
  if (state_.depth_write)
    for_each_lane(passed, [&](uint32_t lane) { depth_[lanes.pixel[lane]] = lanes.depth[lane]; });
  return passed;
}

template <FragmentInstrumentation I>
inline void FragmentStage<I>::write_colors(const Lanes& lanes, const BatchOutput& out,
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
        color[lanes.pixel[lane]] =
            glm::vec4(channel[0][lane], channel[1][lane], channel[2][lane], channel[3][lane]);
      });
      continue;
    }
    for_each_lane(live, [&](uint32_t lane) {
      glm::vec4& destination = color[lanes.pixel[lane]];
      glm::vec4 value(channel[0][lane], channel[1][lane], channel[2][lane], channel[3][lane]);
      if (state_.blend.enabled) value = blend_colors(state_.blend, value, destination);
      if (mask.all())
        destination = value;
      else
        write_color_masked(mask, value, destination);
    });
  }
}

// Each lane's covered samples, and each sample's depth: its edge values are the centre's
// plus the edges' exact change to it, then the centre's formula (interpolate()).
template <FragmentInstrumentation I>
void FragmentStage<I>::interpolate_samples(const QuadBatch& batch, Lanes& lanes) const {
  const SamplePattern& pattern = state_.samples;
  const uint32_t samples = pattern.count, all = (1u << samples) - 1u;
  // The padding quads too (they repeat quad 0's triangle and cover nothing), so that the
  // kernel reads set values in every lane.
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    const TriangleSetup& tri = *batch.triangle[quad];
    const SampleSteps to_sample = sample_steps(tri, pattern);
    for (uint32_t i = 0; i < 4; ++i) {
      const uint32_t lane = 4 * quad + i;
      lanes.samples->mask[lane] =
          quad < batch.quad_count
              ? (batch.sample_coverage[quad] >> (samples * i)) & all & state_.sample_mask
              : 0u;
      lanes.samples->mask_in[lane] = lanes.samples->mask[lane];
      if (state_.any_centroid || state_.interpolates_at)
        centroid_weights(tri, to_sample, lane, lanes);
      for (uint32_t s = 0; s < samples; ++s) {
        const float b1 = float(lanes.edge[1][lane] + to_sample[1][s]) * tri.inv_twice_area;
        const float b2 = float(lanes.edge[2][lane] + to_sample[2][s]) * tri.inv_twice_area;
        const float z = tri.z[0] + b1 * (tri.z[1] - tri.z[0]) + b2 * (tri.z[2] - tri.z[0]);
        lanes.samples->depth[s][lane] = std::min(std::max(z, state_.depth_min), state_.depth_max);
      }
    }
  }
  if (state_.interpolates_at)
    for (uint32_t s = 0; s < samples; ++s) sample_weights(batch, lanes, s);
}

// The lanes of `covered` with a sample left in lanes.samples (after the sample mask).
template <FragmentInstrumentation I>
uint16_t FragmentStage<I>::sampled_lanes(const Lanes& lanes, uint16_t covered) const {
  uint16_t out = 0;
  for_each_lane(covered, [&](uint32_t lane) {
    out |= uint16_t(lanes.samples->mask[lane] != 0 ? 1u << lane : 0u);
  });
  return out;
}

// Where lane `lane`'s centroid varyings are interpolated, as llvmpipe chooses (docs/gl-rules.md,
// "Multisampling"): at the centre where every sample is covered (or none: a helper), else
// at the lowest-numbered covered sample; and the screen-space and perspective weights there,
// computed as shade() computes the centre's, so that a centre centroid is the centre bit for
// bit.
template <FragmentInstrumentation I>
void FragmentStage<I>::centroid_weights(const TriangleSetup& tri, const SampleSteps& to_sample,
                                        uint32_t lane, Lanes& lanes) const {
  SampleLanes& samples = *lanes.samples;
  const uint32_t covered = samples.mask[lane], all = (1u << state_.samples.count) - 1u;
  std::array<float, 3> b{lanes.b0[lane], lanes.b1[lane], lanes.b2[lane]};
  samples.centroid[lane] = kCentroidAtCentre;
  if (covered != 0 && covered != all) {
    const uint32_t s = uint32_t(std::countr_zero(covered));
    samples.centroid[lane] = uint8_t(s);
    for (int e = 0; e < 3; ++e)
      b[size_t(e)] = float(lanes.edge[e][lane] + to_sample[e][s]) * tri.inv_twice_area;
  }
  const float q0 = b[0] * tri.inv_w[0], q1 = b[1] * tri.inv_w[1], q2 = b[2] * tri.inv_w[2];
  const float normalize = 1.0f / (q0 + q1 + q2);
  samples.centroid_b1[lane] = b[1];
  samples.centroid_b2[lane] = b[2];
  samples.centroid_p1[lane] = q1 * normalize;
  samples.centroid_p2[lane] = q2 * normalize;
}

// Per-sample shading: the batch's fragments are shaded once per sample they cover, sample
// by sample as llvmpipe loops, each pass like a batch of its own: the lanes covering sample
// s are its invocations, the other lanes of their quads its helpers (derivatives are then
// between the same sample of neighbouring pixels), and its outputs go to sample s alone.
template <FragmentInstrumentation I>
template <bool kOneTriangle>
void FragmentStage<I>::shade_per_sample(const QuadBatch& batch, Lanes& lanes, const Masks& masks,
                                        FragmentKernelInput& in, FragmentCounters& counters,
                                        TraceRecord* record) const {
  SampleLanes& samples = *lanes.samples;
  const std::array<uint32_t, kBatchLanes> covered = samples.mask;  // after early depth
  for (uint32_t s = 0; s < state_.samples.count; ++s) {
    Masks pass = masks;
    pass.live = 0;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      samples.mask[lane] = (masks.live >> lane) & 1u ? covered[lane] & (1u << s) : 0u;
      samples.mask_in[lane] = samples.mask[lane];
      pass.live |= uint16_t(samples.mask[lane] ? 1u << lane : 0u);
    }
    BatchOutput out;
    if (pass.live != 0) {
      if (!state_.interpolates_at) sample_weights(batch, lanes, s);  // else done for all
      shade_at_sample(in, lanes, s);
      in.varyings_out = record ? record->varyings.data() : nullptr;
      shade<kOneTriangle>(batch, lanes, pass, in, out, counters);
      if (late_tests<true>(lanes, out, pass, counters) != 0) write<true>(batch, lanes, pass, out);
    }
    if (record) [[unlikely]] {
      record->interpolated = pass.live != 0;
      record->out = pass.live != 0 ? &out : nullptr;
      record->masks = &pass;
      record->sample_id = int(s);
      write_trace(*record);
    }
  }
}

// Sample s's screen-space barycentrics in every lane, and its perspective weights and
// 1 / w, computed as centroid_weights() computes a sample centroid's.
template <FragmentInstrumentation I>
void FragmentStage<I>::sample_weights(const QuadBatch& batch, Lanes& lanes, uint32_t s) const {
  SampleLanes& samples = *lanes.samples;
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    const TriangleSetup& tri = *batch.triangle[quad];
    const SampleSteps to_sample = sample_steps(tri, state_.samples);
    for (uint32_t lane = 4 * quad; lane < 4 * quad + 4; ++lane) {
      std::array<float, 3> b;
      for (int e = 0; e < 3; ++e) {
        b[size_t(e)] = float(lanes.edge[e][lane] + to_sample[e][s]) * tri.inv_twice_area;
        samples.at_sample[3 * s + uint32_t(e)][lane] = b[size_t(e)];
      }
      const float q0 = b[0] * tri.inv_w[0], q1 = b[1] * tri.inv_w[1], q2 = b[2] * tri.inv_w[2];
      const float inv_w = q0 + q1 + q2;
      const float normalize = 1.0f / inv_w;
      samples.sample_inv_w[lane] = inv_w;
      samples.sample_p1[lane] = q1 * normalize;
      samples.sample_p2[lane] = q2 * normalize;
    }
  }
}

// The kernel's input for a pass shaded at sample s: gl_SampleID, gl_FragCoord's z and w
// there, and the sample modes' weights (every mode's under minimum sample shading, as
// llvmpipe interpolates then).
template <FragmentInstrumentation I>
void FragmentStage<I>::shade_at_sample(FragmentKernelInput& in, Lanes& lanes, uint32_t s) const {
  SampleLanes& samples = *lanes.samples;
  in.sample_id = int32_t(s);
  in.frag_z = &samples.depth[s];
  in.frag_w = &samples.sample_inv_w;
  const std::array<const LaneArray*, 2> perspective{&samples.sample_p1, &samples.sample_p2};
  const std::array<const LaneArray*, 2> linear{&samples.at_sample[3 * s + 1],
                                               &samples.at_sample[3 * s + 2]};
  in.weights[size_t(InterpolationMode::SmoothSample)] = perspective;
  in.weights[size_t(InterpolationMode::NoPerspectiveSample)] = linear;
  if (state_.all_at_sample) {
    for (InterpolationMode mode : {InterpolationMode::Smooth, InterpolationMode::SmoothCentroid})
      in.weights[size_t(mode)] = perspective;
    for (InterpolationMode mode :
         {InterpolationMode::NoPerspective, InterpolationMode::NoPerspectiveCentroid})
      in.weights[size_t(mode)] = linear;
  }
}

// Each quad's barycentric planes for interpolate_at_offset (kernel.h): the screen-space
// barycentrics' change per pixel, and 1 / w at the vertices.
template <FragmentInstrumentation I>
void FragmentStage<I>::interpolation_planes(const QuadBatch& batch, Lanes& lanes) const {
  for (uint32_t quad = 0; quad < kBatchQuads; ++quad) {
    const TriangleSetup& tri = *batch.triangle[quad];
    std::array<float, 9>& plane = lanes.plane[quad];
    for (int e = 0; e < 3; ++e) {
      const EdgeFunction function = shadelab::edge(tri, e);
      plane[size_t(2 * e)] = float(function.step_x()) * tri.inv_twice_area;
      plane[size_t(2 * e + 1)] = float(function.step_y()) * tri.inv_twice_area;
      plane[size_t(6 + e)] = tri.inv_w[size_t(e)];
    }
  }
}

// The coverage the shader's outputs leave of the lanes of `live`: alpha to coverage keeps
// sample s where colour 0's alpha exceeds s / samples (llvmpipe's test, without dithering),
// and gl_SampleMask clears its zero bits. Returns the lanes with a sample left.
template <FragmentInstrumentation I>
uint16_t FragmentStage<I>::shaded_coverage(Lanes& lanes, const BatchOutput& out,
                                           uint16_t live) const {
  const uint32_t samples = state_.samples.count;
  uint16_t left = 0;
  for_each_lane(live, [&](uint32_t lane) {
    uint32_t& mask = lanes.samples->mask[lane];
    if (state_.alpha_to_coverage) {
      const float alpha = out.color[0][3][lane];
      uint32_t kept = 0;
      for (uint32_t s = 0; s < samples; ++s)
        kept |= alpha > float(s) / float(samples) ? 1u << s : 0u;
      mask &= kept;
    }
    if (state_.writes_sample_mask) mask &= out.sample_mask[lane];
    left |= uint16_t(mask ? 1u << lane : 0u);
  });
  return left;
}

// The depth test of each covered sample of the lanes of `mask`, against that sample's
// stored depth, with the sample's depth or, when `fragment_depth`, the fragment's
// (gl_FragDepth) for all of them; writes the passing depths when the depth mask allows.
// Leaves each lane's passing samples in lanes.samples; returns the lanes with one.
template <FragmentInstrumentation I>
uint16_t FragmentStage<I>::depth_test_samples(Lanes& lanes, uint16_t mask,
                                              bool fragment_depth) const {
  const uint32_t samples = state_.samples.count;
  uint16_t passed_lanes = 0;
  for_each_lane(mask, [&](uint32_t lane) {
    uint32_t passed = 0;
    for (uint32_t s = 0; s < samples; ++s) {
      if (!((lanes.samples->mask[lane] >> s) & 1u)) continue;
      float& stored = depth_[size_t(lanes.pixel[lane]) * samples + s];
      const float incoming = fragment_depth ? lanes.depth[lane] : lanes.samples->depth[s][lane];
      if (!depth_test_passes(state_.depth_func, incoming, stored)) continue;
      passed |= 1u << s;
      if (state_.depth_write) stored = incoming;
    }
    lanes.samples->mask[lane] = passed;
    passed_lanes |= uint16_t(passed ? 1u << lane : 0u);
  });
  return passed_lanes;
}

// The lanes' outputs to each of their live samples: colour (blended with the sample's,
// masked), primitive and draw ids.
template <FragmentInstrumentation I>
void FragmentStage<I>::write_samples(const QuadBatch& batch, const Lanes& lanes,
                                     const BatchOutput& out, uint16_t live) const {
  const uint32_t samples = state_.samples.count;
  for_each_lane(live, [&](uint32_t lane) {
    const size_t first = size_t(lanes.pixel[lane]) * samples;
    const uint32_t primitive = batch.triangle[lane / 4]->primitive_id;
    for (uint32_t s = 0; s < samples; ++s) {
      if (!((lanes.samples->mask[lane] >> s) & 1u)) continue;
      for (uint32_t k = 0; k < state_.color_attachments; ++k) {
        const auto& channel = out.color[k];
        glm::vec4& destination = color_[k][first + s];
        glm::vec4 value(channel[0][lane], channel[1][lane], channel[2][lane], channel[3][lane]);
        if (state_.blend.enabled) value = blend_colors(state_.blend, value, destination);
        write_color_masked(state_.color_mask, value, destination);
      }
      if (primitive_id_) primitive_id_[first + s] = primitive;
      if (draw_id_) draw_id_[first + s] = state_.draw_id;
    }
  });
}

namespace {

// The set-up triangle as a trace shows it.
void describe_triangle(const TriangleSetup& t, FragmentTrace& f) {
  f.primitive_id = t.primitive_id;
  f.fixed_x = t.x;
  f.fixed_y = t.y;
  f.window_z = t.z;
  f.inv_w = t.inv_w;
  f.front_facing = t.front_facing();
  for (int e = 0; e < 3; ++e) f.edge_inclusive[e] = t.flags & (TriangleSetup::kInclusiveEdge0 << e);
  f.twice_area =
      int64_t(t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - int64_t(t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
  f.clipped = false;
  for (int v = 0; v < 3; ++v) {
    const uint32_t source = t.source(v);
    f.setup_vertex[v] = source == TriangleSetup::kMadeByClipper ? -1 : int(source);
    f.clipped = f.clipped || f.setup_vertex[v] < 0;
  }
}

}  // namespace

// Appends the traced lanes' records: every covered lane, and the helper lanes of quads
// that were shaded (the other lanes of a batch's quads are not invocations). Out of line
// and cold: a traced tile's other batches must not pay for this code.
template <FragmentInstrumentation I>
[[gnu::noinline, gnu::cold]] void FragmentStage<I>::write_trace(const TraceRecord& r) const {
  const QuadBatch& batch = *r.batch;
  for (uint32_t lane = 0; lane < 4 * batch.quad_count; ++lane) {
    const uint16_t bit = uint16_t(1u << lane);
    const uint32_t quad = lane / 4;
    // Shaded per sample, a record per sample the lane covers.
    const bool covered = r.sample_id < 0 ? (batch.coverage & bit) != 0
                                         : ((r.covered_samples[lane] >> r.sample_id) & 1u) != 0;
    const bool quad_shaded = r.out && ((r.masks->shaded >> (4 * quad)) & 0xFu);
    if (!(r.lanes & bit) || (!covered && !quad_shaded)) continue;
    FragmentTrace f;
    f.draw_id = state_.draw_id;
    describe_triangle(*batch.triangle[quad], f);
    f.x = batch.quad_x[quad] + int32_t(lane & 1);
    f.y = batch.quad_y[quad] + int32_t((lane >> 1) & 1u);
    f.covered = covered;
    f.shaded = quad_shaded;
    f.helper = quad_shaded && !(r.masks->shaded & bit);
    f.sample_id = r.sample_id;
    trace_values(r, lane, f);
    r.sink->push_back(std::move(f));
  }
}

// What the float path computed for `lane`, and what the per-fragment operations did.
template <FragmentInstrumentation I>
void FragmentStage<I>::trace_values(const TraceRecord& r, uint32_t lane, FragmentTrace& f) const {
  const Lanes& lanes = *r.values;
  const Masks& masks = *r.masks;
  const uint16_t bit = uint16_t(1u << lane);
  const uint32_t n = kernel_.components;
  for (int e = 0; e < 3; ++e) f.edge[e] = lanes.edge[e][lane];
  f.screen_barycentric = {lanes.b0[lane], lanes.b1[lane], lanes.b2[lane]};
  // The set-up triangle's values at its vertices; the renderer replaces them with the
  // vertex shader's own where a set-up vertex is one of the primitive's.
  const float* data = r.batch->interpolation[lane / 4];
  for (uint32_t c = 0; c < n; ++c) {
    f.qualifier.push_back(qualifier_of(state_.mode[c]));
    f.site.push_back(site_of(state_.mode[c], lanes.samples != nullptr, state_.all_at_sample));
  }
  for (uint32_t v = 0; v < 3; ++v)
    for (uint32_t c = 0; c < n; ++c)
      f.vertex_varyings.push_back(v == 0 ? data[c] : data[c] + data[v * n + c]);
  // Only a shaded quad's: whether another quad of the batch was shaded depends on how
  // quads were batched, which traces must not.
  if (r.interpolated && f.shaded) {
    f.perspective_barycentric = {1.0f - lanes.p1[lane] - lanes.p2[lane], lanes.p1[lane],
                                 lanes.p2[lane]};
    f.interpolated = true;
    f.frag_w = lanes.inv_w[lane];
  }
  if (f.shaded)
    for (uint32_t c = 0; c < n; ++c) f.varyings.push_back(r.varyings[c][lane]);
  f.depth = lanes.depth[lane];
  f.stored_depth = r.stored_depth[lane];
  if (f.covered && state_.depth_test) {
    if (state_.early_depth)
      f.depth_test =
          (masks.early_passed & bit) ? DepthTestResult::Passed : DepthTestResult::FailedEarly;
    else if (masks.late_tested & bit)
      f.depth_test = (masks.written & bit) ? DepthTestResult::Passed : DepthTestResult::FailedLate;
  }
  f.discarded = masks.discarded & bit;
  if (r.out && f.shaded)
    f.shader_color = glm::vec4(r.out->color[0][0][lane], r.out->color[0][1][lane],
                               r.out->color[0][2][lane], r.out->color[0][3][lane]);
  f.written = masks.written & bit;
  const size_t first = size_t(lanes.pixel[lane]) * state_.samples.count;  // sample 0's
  if (f.written && state_.color_attachments > 0) f.written_color = color_[0][first];
  if (lanes.samples) trace_samples(r, lane, f);
  if (r.sample_id >= 0) {
    const SampleTrace& sample = f.samples[size_t(r.sample_id)];
    f.depth = sample.depth;
    f.stored_depth = sample.stored_depth;
    f.depth_test = sample.depth_test;
    f.written_color = sample.written_color;
  }
}

// Each sample of a multisample lane: its position, exact edge values, coverage, depth
// test and what was written there; and where the centroid varyings were interpolated.
template <FragmentInstrumentation I>
void FragmentStage<I>::trace_samples(const TraceRecord& r, uint32_t lane, FragmentTrace& f) const {
  const Lanes& lanes = *r.values;
  const Masks& masks = *r.masks;
  const SamplePattern& pattern = state_.samples;
  const std::span<const SamplePosition> positions = sample_positions(pattern.count);
  const SampleSteps to_sample = sample_steps(*r.batch->triangle[lane / 4], pattern);
  const uint16_t bit = uint16_t(1u << lane);
  const uint32_t passed = lanes.samples->mask[lane];  // after the depth tests
  const size_t first = size_t(lanes.pixel[lane]) * pattern.count;
  const bool late = !state_.early_depth && (masks.late_tested & bit);
  for (uint32_t s = 0; s < pattern.count; ++s) {
    SampleTrace& sample = f.samples.emplace_back();
    sample.x = float(f.x) + positions[s].x;
    sample.y = float(f.y) + positions[s].y;
    for (int e = 0; e < 3; ++e) sample.edge[e] = lanes.edge[e][lane] + to_sample[e][s];
    sample.covered = (r.covered_samples[lane] >> s) & 1u;
    // Shaded per sample, the record's tests and writes are its sample's alone.
    if (r.sample_id >= 0 && int(s) != r.sample_id) continue;
    sample.depth = late && state_.writes_depth ? lanes.depth[lane] : lanes.samples->depth[s][lane];
    sample.stored_depth = r.stored_sample_depth[s][lane];
    const bool sample_passed = (passed >> s) & 1u;
    if (sample.covered && state_.depth_test) {
      if (state_.early_depth)
        sample.depth_test = sample_passed ? DepthTestResult::Passed : DepthTestResult::FailedEarly;
      else if (late)
        sample.depth_test = sample_passed ? DepthTestResult::Passed : DepthTestResult::FailedLate;
    }
    sample.written = sample.covered && sample_passed && (masks.written & bit);
    if (sample.written && state_.color_attachments > 0) sample.written_color = color_[0][first + s];
  }
  const uint8_t centroid = lanes.samples->centroid[lane];
  f.centroid_sample = state_.any_centroid && centroid != kCentroidAtCentre ? int(centroid) : -1;
}

template class FragmentStage<kPlainFragments>;
template class FragmentStage<kInstrumentedFragments>;

}  // namespace shadelab
