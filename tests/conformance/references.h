// The references every difference between llvmpipe and shadelab is explained against:
//  - models of the two rasterizers' snapping and coverage for unclipped triangles;
//  - exact values in double at a pixel centre (from the unsnapped vertices, or from
//    shadelab's snapped ones);
//  - a model of llvmpipe, float operation for float operation, which reproduces its images
//    bit for bit (the suite checks that it does wherever it relies on it).
// They must be compiled with the project's options (-ffp-contract=off): the models reproduce
// shadelab's and llvmpipe's float arithmetic operation by operation. The llvmpipe model
// assumes a CPU with FMA (llvmpipe's LLVM code fuses where it can).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "scene.h"

namespace shadelab::conformance {

// ---- Snapping and coverage of unclipped triangles ----
//
// shadelab (triangle_setup.cpp): x_w = fma(x_c * (1/w), W/2, X0 + W/2), rounded once, then
//   fx = round_half_even(x_w * 256); pixel centres at 256 i + 128.
// llvmpipe: the draw module's LLVM vertex code computes the same fused x_w when the CPU has
//   FMA (lp_build_fmuladd -> llvm.fmuladd), and setup snaps
//   fx' = round_half_even((x_w - 0.5f) * 256) (lp_setup_tri.c, calc_fixed_position), with
//   pixel centres at 256 i; fx' + 128 is shadelab's fx when the float arithmetic agrees.
// LlvmpipeNoFma rounds the multiply and the add separately (llvmpipe on a CPU without FMA):
//   where it snaps elsewhere, the fusing decides the vertex, which tells whether a scene
//   exercises it.
enum class SnapModel { Shadelab, LlvmpipeFma, LlvmpipeNoFma };

int32_t snap(float clip, float inv_w, float scale, float offset, SnapModel model);

struct FixedTriangle {
  std::array<int32_t, 3> x{}, y{};
  int64_t twice_area = 0;  // signed, before reordering
  bool ccw = true;         // as given
};

FixedTriangle fix_triangle(const ClipTriangle& p, SnapModel model,
                           const sl::Viewport& vp = kFullViewport);

// Snapped coordinates (x and y of every vertex) on which two models disagree.
uint64_t snap_differences(const std::vector<ClipTriangle>& triangles, SnapModel a, SnapModel b,
                          const sl::Viewport& vp = kFullViewport);

// Edge classes of a counter-clockwise triangle in window coordinates (y up); bottom:
// horizontal, interior above.
enum EdgeClass { kLeft, kRight, kBottom, kTop, kEdgeClasses };
constexpr std::array<const char*, kEdgeClasses> kEdgeClassName = {
    "left", "right", "bottom(horiz, interior above)", "top(horiz, interior below)"};

struct EdgeEval {
  std::array<int64_t, 3> e{};
  std::array<EdgeClass, 3> cls{};
  bool covered = false;
};

// The tie rule (docs/gl-rules.md): left edges and bottom edges are inclusive.
EdgeEval evaluate(const FixedTriangle& t, int px, int py);

// Pixel centres exactly on one edge (inside the others), by edge class, and on two.
struct TieStats {
  std::array<uint64_t, kEdgeClasses> on_edge{};
  uint64_t on_vertex = 0;
  std::string summary() const;
};

// A model's hit counts, per pixel, for a list of unclipped triangles; `ties` gets the tie
// pixels the scene exercises.
std::vector<int> model_counts(const std::vector<ClipTriangle>& triangles, SnapModel model,
                              TieStats* ties, const sl::Viewport& vp = kFullViewport);

std::string describe_fixed(const FixedTriangle& t);
std::string describe_edges(const EdgeEval& r);

// ---- Exact interpolation ----
//
// Double precision at the pixel centre over the clip-space triangle. The clip-space
// barycentrics l of the point that projects to the centre (X, Y) solve
// sum l_i (x_i - X w_i) = 0, sum l_i (y_i - Y w_i) = 0, sum l_i = 1, which holds for any
// sign of w and for every piece of a clipped triangle; then smooth = sum l_i f_i,
// 1/w = 1 / sum l_i w_i, z_ndc = sum l_i z_i / sum l_i w_i, and the screen-space
// barycentrics (noperspective) are l_i w_i / sum l_j w_j. `snapped` moves the vertices to
// shadelab's snapped window positions first (what shadelab's barycentrics describe).
struct Exact {
  bool noperspective_valid = false;  // every w > 0: the screen-space barycentrics exist
  std::array<double, 3> smooth{}, noperspective{};
  double z = 0, inv_w = 0;
};

Exact exact_at(const TriangleVertices& v, int px, int py, const sl::Viewport& vp, bool snapped);

// ---- A model of llvmpipe ----
//
// From Mesa's sources (draw_llvm.c, draw_pipe_clip.c, lp_setup_tri.c, lp_state_setup.c,
// lp_bld_interp.c):
// - vertex stage (LLVM): oow = 1 / w; x_w = fma(x * oow, W/2, X0 + W/2), likewise y and
//   z (fma(z * oow, 1/2, 1/2));
// - clipping in float against x <= w, x >= -w, y <= w, y >= -w, z >= -w, z <= w in that
//   order (no guard band), each new vertex interpolated from the endpoint nearer the plane,
//   its window position computed in C without fma, noperspective varyings with t
//   recomputed on the first of x, y whose clip coordinates differ; the polygon fanned from
//   its first vertex;
// - setup: snap (x_w - 0.5f) * 256 to nearest even; triangles that are counter-clockwise
//   on screen (y up) get v0/v1 (LAST) or v1/v2 (FIRST) swapped; same tie rule as shadelab;
// - interpolation: plane equations from the unsnapped float window positions relative to
//   the centre of pixel (0, 0) (perspective varyings premultiplied by 1/w), evaluated as
//   fma(dady, y, fma(dadx, x, a0)) at the pixel's integer coordinates; perspective
//   divide a * (1 / w_interp).
struct LpPlane {
  float a0 = 0, dadx = 0, dady = 0;
  float at(int x, int y) const;
  double magnitude(int x, int y) const;  // of the terms, which cancel for steep planes
};

struct LpTriangle {
  bool valid = false;
  FixedTriangle fixed;  // in shadelab's convention (pixel centres at 256 i + 128)
  LpPlane z, inv_w;
  std::array<LpPlane, 3> smooth, noperspective;  // smooth planes interpolate attr / w
  float smooth_at(int k, int x, int y) const;
  bool covers(int x, int y) const;
};

// The triangles llvmpipe rasterizes for one input triangle (the pieces of the clipped
// polygon, or the triangle itself).
std::vector<LpTriangle> lp_pipeline(const TriangleVertices& in, sl::ProvokingVertex pv,
                                    const sl::Viewport& viewport);

// The piece covering pixel (x, y), if any.
const LpTriangle* lp_covering(const std::vector<LpTriangle>& pieces, int x, int y);

// The model's hit counts, per pixel, for a list of triangles (clipped as llvmpipe clips
// them, and limited to the viewport).
std::vector<int> lp_model_counts(const std::vector<ClipTriangle>& triangles,
                                 const sl::Viewport& vp);

}  // namespace shadelab::conformance
