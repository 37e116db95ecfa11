// Per-draw counters, after GL_ARB_pipeline_statistics_query, plus the counters a person
// debugging a draw asks for next. All counts are exact and independent of thread count
// and tile size, except tiles_touched (which counts tiles), multi_triangle_batch_lanes
// (a batch of quads never spans two tiles) and the stage times.
#pragma once

#include <cstdint>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

struct DrawStatistics {
  // The renderer's number for the draw (0 for its first), as error messages name it and
  // as the draw-id attachment stores it. Summing statistics keeps the left side's.
  uint64_t draw_id = 0;

  // GL_ARB_pipeline_statistics_query
  uint64_t vertices_submitted = 0;           // GL_VERTICES_SUBMITTED_ARB
  uint64_t primitives_submitted = 0;         // GL_PRIMITIVES_SUBMITTED_ARB
  uint64_t vertex_shader_invocations = 0;    // GL_VERTEX_SHADER_INVOCATIONS_ARB
  uint64_t clipping_input_primitives = 0;    // GL_CLIPPING_INPUT_PRIMITIVES_ARB
  uint64_t clipping_output_primitives = 0;   // GL_CLIPPING_OUTPUT_PRIMITIVES_ARB
  uint64_t fragment_shader_invocations = 0;  // GL_FRAGMENT_SHADER_INVOCATIONS_ARB, helpers excluded

  // Where primitives went.
  uint64_t clipped_primitives = 0;    // primitives that needed the clipper (not trivially accepted)
  uint64_t nonfinite_primitives = 0;  // dropped: a NaN or infinite clip-space coordinate
  uint64_t culled_primitives = 0;     // dropped by face culling
  uint64_t degenerate_primitives = 0;  // dropped: zero area after snapping to the sub-pixel grid
  // Set up but making no fragment, each for the first reason that applies: bounds that miss
  // the viewport's pixels in the framebuffer (outside the viewport, where GL's clipping
  // drops a triangle and the rasterizer here does it within its guard band, or past the
  // framebuffer's edge), that meet them but hold none of their pixel centres, or whose
  // centres all lie outside the scissor.
  uint64_t outside_viewport_primitives = 0;
  uint64_t between_pixel_centers_primitives = 0;
  uint64_t outside_scissor_primitives = 0;
  uint64_t rasterized_primitives = 0;  // set up, whether or not a sample is covered
  // (primitive, tile) pairs binned. A triangle within 2x2 pixels that covers no sample is
  // rasterized at setup and binned nowhere (raster/src/triangle_setup.h).
  uint64_t tiles_touched = 0;

  // Where fragments went.
  uint64_t helper_invocations = 0;   // the other lanes (uncovered, outside the viewport or
                                     // rejected by early depth) of quads with a shaded fragment
  uint64_t early_depth_rejects = 0;  // covered samples that failed the depth test before shading
  uint64_t late_depth_rejects = 0;   // samples that failed the depth test after shading
  uint64_t discarded_fragments = 0;  // samples the fragment shader discarded
  uint64_t samples_passed = 0;       // GL_SAMPLES_PASSED: samples that reached the framebuffer
  // Of fragment_shader_invocations + helper_invocations, those shaded in a batch of quads
  // from more than one triangle (fragment_stage.h), which cost more per lane than a batch
  // of one triangle's (docs/benchmarks.md, "Shading by the kind of batch"). Depends on the
  // tile size as well as the scene: a batch ends at its tile's edge.
  uint64_t multi_triangle_batch_lanes = 0;

  // Wall-clock time of each stage, in nanoseconds (cheap enough to leave on).
  uint64_t vertex_stage_ns = 0;
  uint64_t setup_and_binning_ns = 0;
  uint64_t raster_and_fragment_ns = 0;
  // raster_and_fragment_ns split in four (split_raster_time, fragment_stage.h). The threads
  // that had tiles to work on share the tile pass's wall time: what they spent on tiles
  // goes to the three stages, in proportion to each stage's time as sampled on one batch
  // of quads in 32, each time stamp taken once the work before it has executed (a stage's
  // latency is its own, as a profiler sampling at retirement counts it): an estimate,
  // good to a few percent on a frame of thousands of batches. The rest is idle. Each is
  // an average over those threads, so on n threads a stage's time is its thread time / n,
  // and load imbalance shows as idle rather than as every stage running slower. The four
  // add up to raster_and_fragment_ns.
  uint64_t rasterization_ns = 0;     // coverage, quads, barycentrics and depth
  uint64_t fragment_shading_ns = 0;  // interpolation and the fragment shader, helpers included
  uint64_t output_ns = 0;            // per-fragment operations: depth tests, blending, writes
  uint64_t raster_idle_ns = 0;       // outside the tiles: setting up the pass, waiting for
                                     // another thread's last tiles, being woken, taking
                                     // the next tile

  DrawStatistics& operator+=(const DrawStatistics& other);
};

}  // namespace shadelab

SHADELAB_API_END
