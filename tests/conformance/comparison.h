// The comparison of llvmpipe's and shadelab's images of a scene, as rows: each row is one
// check of a scene (its coverage, one varying, the flat values...), with
//  - violations: the row's rules that do not hold, which fail whatever the expectations file
//    says (an exact match where one is expected; a difference outside its bound; a reference
//    that no longer reproduces llvmpipe, so that its explanations would not hold);
//  - deviations: the differences between the two images that the rules allow, by kind,
//    which fail unless the expectations file lists them (expectations.h).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "references.h"
#include "scene.h"

namespace shadelab::conformance {

// The kinds of known deviation (expectations.txt explains each).
enum class DeviationKind { GuardBand, Coverage, SnappedInterpolation, ClipperNan, ExactConstant };

struct Row {
  std::string name;  // "scene" or "scene: check", unique within its case
  uint64_t compared = 0;
  std::string measure;               // what was measured, for the messages
  std::vector<std::string> details;  // the first differing pixels, notes
  std::vector<std::string> violations;
  std::map<DeviationKind, uint64_t> deviations;  // only kinds found, with their counts

  void violate(const std::string& rule) { violations.push_back(rule); }
  void deviate(DeviationKind kind, uint64_t count) {
    if (count) deviations[kind] += count;
  }
};

// Hit counts of additive scenes, with a diagnosis of each differing pixel from the snapping
// models and the tie rule.
struct CountRow {
  Row row;
  uint64_t mismatches = 0;        // pixels whose counts differ
  uint64_t over_hits = 0;         // pixels, GL's and shadelab's, hit more than max_expected_hits
  uint64_t llvmpipe_clipped = 0;  // differing pixels explained by llvmpipe's x/y clipping: the
                                  // same snapped vertices, no tie, a triangle it clips
  std::vector<std::array<int, 2>> pixels;  // the differing pixels
};

CountRow count_row(const std::string& name, const Rendered& r,
                   const std::vector<ClipTriangle>& triangles, const sl::Viewport& vp,
                   size_t report_limit, int max_expected_hits = std::numeric_limits<int>::max());

// The triangle behind a one-hit difference, from the flat-id sums (id + 1 per hit), or -1.
int differing_triangle(const Rendered& r, int x, int y);

// Pixels (of the whole framebuffer) whose counts differ between two images or models.
uint64_t count_differences(const std::vector<int>& model, const Image& image);

// Non-blended scenes: which primitive covers each pixel. `allowed` differing pixels are
// deviations of kind Coverage (0: an exact match is expected; kUnbounded: any number).
constexpr uint64_t kUnbounded = std::numeric_limits<uint64_t>::max();
Row coverage_row(const std::string& name, const Rendered& r, uint64_t allowed, size_t report_limit);

// Whether both cover pixel (x, y) with the same primitive: there the values are compared.
bool same_primitive(const Rendered& r, int x, int y);

// Smooth and noperspective varyings, depth, gl_FragCoord.z and .w, flat values and
// constant varyings over the pixels both cover with the same primitive of a one-draw list
// scene. Every GL - SL difference must be explained:
//  - unclipped: at most twice the difference snapping makes to the exact value
//    (|exact(unsnapped) - exact(snapped)|: llvmpipe interpolates from the unsnapped
//    positions, shadelab from the snapped ones) plus the float error of both evaluations
//    (llvmpipe: 4 ulp of the magnitude of its plane-equation terms, which cancel for steep
//    planes far from pixel (0, 0); shadelab: 1e-6 relative);
//  - clipped (no snapped reference): 3 |gradient| / 256 (the value change of half a
//    snapping step) plus 1e-5 of the value's size.
// The llvmpipe model must reproduce GL bit for bit wherever it covers the pixel, flat
// values must match bit for bit, and a varying equal at the three vertices must be exactly
// that value in shadelab.
std::vector<Row> value_rows(const std::string& name, const Rendered& r, const Scene& scene,
                            bool unclipped);

}  // namespace shadelab::conformance
