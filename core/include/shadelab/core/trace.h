// Fragment traces: what the pipeline did at a few pixels, fragment by fragment, with the
// exact arithmetic of the rasterizer (a GPU debugger's pixel history, down to the edge
// functions).
// Takes: a rectangle of window pixels to trace, given to Renderer::draw.
// Produces: for every fragment the draw generated there (helper invocations included), in
// primitive order: the set-up triangle as the rasterizer saw it (snapped vertices, the tie
// rule per edge, exact edge values and twice the area), the float path's barycentrics, the
// varyings at its vertices and interpolated, the depth test, discard and what was written;
// and, filled in after the draw, which vertices of the draw the triangle came from, which
// was provoking, and whether clipping made the triangle.
// Guarantees: a draw without a trace request runs exactly as before (one pointer test per
// batch of quads); the records are the same for every thread count and tile size.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/types.h"

SHADELAB_API_BEGIN

namespace shadelab {

enum class DepthTestResult : uint8_t {
  NotTested,    // no depth test (disabled, or no depth buffer), or the fragment was discarded
  Passed,       // passed (early or late)
  FailedEarly,  // failed before shading: the fragment became a helper lane
  FailedLate,   // failed after shading (the shader discards or writes depth)
};
const char* to_string(DepthTestResult result);

// Where a varying component was interpolated, and why: at the pixel's centre (no auxiliary
// qualifier, or a single-sample framebuffer), at the centroid (`centroid`: the centre or
// FragmentTrace::centroid_sample), at the shaded sample (`sample`, or every varying under
// minimum sample shading: FragmentTrace::sample_id), or nowhere (flat).
enum class InterpolationSite : uint8_t { Centre, Centroid, Sample, None };
const char* to_string(InterpolationSite site);

// One sample of a traced fragment's pixel, in a multisample framebuffer.
struct SampleTrace {
  float x = 0, y = 0;             // its window position (sample_positions() in its pixel)
  std::array<int64_t, 3> edge{};  // exact edge values there, fixed units^2
  bool covered = false;           // every edge test passed there (the tie rule)
  float depth = 0;                // the depth tested there (interpolated, or gl_FragDepth)
  float stored_depth = 0;         // the sample's depth before this fragment (0 where not covered)
  DepthTestResult depth_test = DepthTestResult::NotTested;
  bool written = false;           // this fragment's outputs reached the sample
  glm::vec4 written_color{0.0f};  // colour 0 of the sample after this fragment
};

struct FragmentTrace {
  uint64_t draw_id = 0;
  uint32_t instance = 0;  // gl_InstanceID of the primitive's instance
  uint32_t primitive_id = 0;
  int32_t x = 0, y = 0;  // window pixel (y up)
  // Helper invocation: shaded for derivatives, never written (not covered, or rejected
  // by the early depth test).
  bool helper = false;
  bool covered = false;  // every edge test passed at the centre (multisample: at a sample)

  // The set-up triangle, counter-clockwise, edge i opposite vertex i (triangle_setup.h).
  std::array<int32_t, 3> fixed_x{}, fixed_y{};  // snapped window vertices, 1/256 pixel
  std::array<float, 3> window_z{}, inv_w{};
  std::array<int64_t, 3> edge{};         // exact edge values at the sample, fixed units^2
  std::array<bool, 3> edge_inclusive{};  // the tie rule: E >= 0 covers (else E > 0)
  int64_t twice_area = 0;                // exact, fixed units^2: edge[i] / twice_area = b_i
  bool front_facing = false;
  // For each set-up vertex, which of vertex_index it is (setup records it), or -1 for a
  // vertex the clipper made.
  std::array<int, 3> setup_vertex{-1, -1, -1};
  bool clipped = false;  // the set-up triangle is a piece of the clipped primitive

  // The float path, as the fragment stage computed it.
  std::array<float, 3> screen_barycentric{};       // b_i = edge_i * (1 / twice_area)
  std::array<float, 3> perspective_barycentric{};  // b_i / w_i, normalized
  bool interpolated = false;         // perspective weights and frag_w computed (past early depth)
  std::vector<Qualifier> qualifier;  // per varying component, after overrides
  // 3 x components, vertex-major: at the set-up vertices, the vertex shader's values where
  // a set-up vertex is one of the primitive's (flat components too: the three real values,
  // of which the provoking one is taken), the clipped values at a vertex the clipper made
  // (and there, a flat component's provoking value).
  std::vector<float> vertex_varyings;
  std::vector<float> varyings;  // interpolated (empty when the shader did not run)
  float frag_w = 0;             // gl_FragCoord.w, the interpolated 1 / w

  // Multisample draws: the pixel's samples in sample order, and where centroid varyings
  // were interpolated (a sample of `samples`, or -1: the pixel's centre). Empty and -1 in a
  // single-sample framebuffer, where `covered`, `depth` and the rest are the centre's.
  std::vector<SampleTrace> samples;
  int centroid_sample = -1;
  // Shaded per sample (a `sample` varying, minimum sample shading, or a shader reading
  // gl_SampleID): the invocation's sample (gl_SampleID), of which `covered`, `depth` and
  // the depth test are; a fragment has one record per sample it covers. -1 per pixel.
  int sample_id = -1;
  std::vector<InterpolationSite> site;  // per varying component

  // Per-fragment operations (in a multisample framebuffer: the centre's depth and sample
  // 0's stored depth and colour; `samples` has each sample's).
  float depth = 0;         // the fragment's depth (gl_FragDepth when written)
  float stored_depth = 0;  // the depth buffer's value before this fragment (0 where not covered)
  DepthTestResult depth_test = DepthTestResult::NotTested;
  bool shaded = false;  // the fragment shader ran for this lane
  bool discarded = false;
  glm::vec4 shader_color{0.0f};   // colour 0 as the shader wrote it
  bool written = false;           // reached the framebuffer
  glm::vec4 written_color{0.0f};  // colour 0 in the framebuffer after this fragment

  // From the draw, after it ran.
  std::array<uint32_t, 3> vertex_index{};  // the primitive's vertices (gl_VertexID), assembled
  uint32_t provoking = 0;                  // which of vertex_index is provoking
  ProvokingVertex convention = ProvokingVertex::Last;
};

// The set-up vertex whose flat values a fragment takes: the provoking one, or, when the
// clipper cut it away, one the clipper made (they carry its values).
int provoking_setup_vertex(const FragmentTrace& fragment);

struct TraceRequest {
  PixelRect pixels{0, 0, -1, -1};  // window coordinates, inclusive
  bool contains(int32_t x, int32_t y) const {
    return x >= pixels.min_x && x <= pixels.max_x && y >= pixels.min_y && y <= pixels.max_y;
  }
};

struct DrawTrace {
  TraceRequest request;
  std::vector<FragmentTrace> fragments;  // in instance order, then primitive, then pixel
};

// The exact reference of a traced fragment: its barycentrics from the snapped integer
// vertices as exact ratios, and its varyings recomputed in double precision from the
// set-up vertices' values, with the float path's error. Each component is recomputed where
// it was interpolated (FragmentTrace::site).
struct ExactReference {
  std::array<int64_t, 3> numerator{};  // screen barycentric i = numerator[i] / denominator
  int64_t denominator = 0;
  std::array<double, 3> screen_barycentric{}, perspective_barycentric{};
  std::vector<double> varyings;     // per component, interpolated in double
  std::vector<double> error;        // |float path - double| per component
  std::vector<int64_t> error_ulps;  // that distance in float ulps (0: exact)
  double depth = 0;                 // window depth in double
};
ExactReference exact_reference(const FragmentTrace& fragment);

// The name of every varying component in order, as traces and reports write them: a
// varying's name, with ".x" to ".w" after it when it has more than one component.
std::vector<std::string> varying_component_names(std::span<const Varying> varyings);

// The distance between two floats in units in the last place (0 when equal; counts the
// floats between them, across zero too).
int64_t ulp_distance(float a, float b);

}  // namespace shadelab

SHADELAB_API_END
