// Clipping: clip_triangle() against positions and varyings computed here in double, and
// whole draws with vertices far beyond the guard band or behind the eye against an
// independent double-precision coverage of the unclipped triangle.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "clipping.h"
#include "fixed_point.h"
#include "reference_homogeneous.h"
#include "test_support.h"

namespace shadelab {
namespace {

// ---- Unit-test helpers ----

// Guard band of +-4 NDC for the unit tests, so x/y planes are easy to reach by hand.
ClipPlanes unit_planes() {
  return make_clip_planes(-4.0f, 4.0f, -4.0f, 4.0f);
}

ClipVertex make_vertex(const glm::vec4& position, std::initializer_list<float> varyings) {
  ClipVertex v{};
  v.position = position;
  std::copy(varyings.begin(), varyings.end(), v.varyings.begin());
  return v;
}

NoPerspectiveMask mask(std::initializer_list<bool> flags) {
  NoPerspectiveMask m{};
  std::copy(flags.begin(), flags.end(), m.begin());
  return m;
}

bool same_bits(const ClipVertex& a, const ClipVertex& b, uint32_t components) {
  for (int c = 0; c < 4; ++c)
    if (std::bit_cast<uint32_t>(a.position[c]) != std::bit_cast<uint32_t>(b.position[c]))
      return false;
  for (uint32_t c = 0; c < components; ++c)
    if (std::bit_cast<uint32_t>(a.varyings[c]) != std::bit_cast<uint32_t>(b.varyings[c]))
      return false;
  return true;
}

// A vertex as the test expects it, in double.
struct Expected {
  glm::dvec4 position;
  std::vector<double> varyings;
};

Expected expected_of(const ClipVertex& v, uint32_t components) {
  Expected e{glm::dvec4(v.position), {}};
  for (uint32_t c = 0; c < components; ++c) e.varyings.push_back(v.varyings[c]);
  return e;
}

// The new vertex on segment inside -> outside for near plane z >= -w, by hand: the
// distances d = z + w, t = d_in / (d_in - d_out), P = in + t (out - in), and smooth
// varyings with the same t. (Noperspective components are filled in separately.)
Expected near_intersection(const ClipVertex& in, const ClipVertex& out, uint32_t components) {
  const glm::dvec4 a(in.position), b(out.position);
  const double d_in = a.z + a.w, d_out = b.z + b.w;
  const double t = d_in / (d_in - d_out);
  Expected e{a + t * (b - a), {}};
  for (uint32_t c = 0; c < components; ++c)
    e.varyings.push_back(double(in.varyings[c]) +
                         t * (double(out.varyings[c]) - double(in.varyings[c])));
  return e;
}

double tolerance(double expected) {
  return 1e-6 * std::max(1.0, std::fabs(expected));
}

bool close_to(const ClipVertex& actual, const Expected& expected) {
  for (int c = 0; c < 4; ++c)
    if (std::fabs(actual.position[c] - expected.position[c]) > tolerance(expected.position[c]))
      return false;
  for (size_t c = 0; c < expected.varyings.size(); ++c)
    if (std::fabs(actual.varyings[c] - expected.varyings[c]) > tolerance(expected.varyings[c]))
      return false;
  return true;
}

std::string describe(const ClippedPolygon& polygon, uint32_t components) {
  std::ostringstream text;
  text.precision(9);
  for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
    const ClipVertex& v = polygon.vertex[i];
    text << "\n  (" << v.position.x << ", " << v.position.y << ", " << v.position.z << ", "
         << v.position.w << ") varyings";
    for (uint32_t c = 0; c < components; ++c) text << " " << v.varyings[c];
  }
  return text.str();
}

// The polygon must be `expected` in this cyclic order (the input's winding), starting
// anywhere.
void expect_polygon(const ClippedPolygon& polygon, const std::vector<Expected>& expected,
                    uint32_t components) {
  ASSERT_EQ(polygon.vertex_count, expected.size()) << describe(polygon, components);
  const uint32_t n = polygon.vertex_count;
  bool found = false;
  for (uint32_t start = 0; start < n && !found; ++start) {
    bool all = true;
    for (uint32_t i = 0; i < n && all; ++i)
      all = close_to(polygon.vertex[(start + i) % n], expected[i]);
    found = all;
  }
  EXPECT_TRUE(found) << "polygon:" << describe(polygon, components);
}

// Screen-space (NDC) barycentrics of point p in the projected triangle (a, b, c), all w > 0.
std::array<double, 3> ndc_barycentrics(const std::array<glm::dvec4, 3>& v, const glm::dvec2& p) {
  std::array<glm::dvec2, 3> s;
  for (int i = 0; i < 3; ++i) s[i] = glm::dvec2(v[i].x / v[i].w, v[i].y / v[i].w);
  auto cross = [](glm::dvec2 u, glm::dvec2 w) { return u.x * w.y - u.y * w.x; };
  const double area = cross(s[1] - s[0], s[2] - s[0]);
  return {cross(s[1] - p, s[2] - p) / area, cross(s[2] - p, s[0] - p) / area,
          cross(s[0] - p, s[1] - p) / area};
}

// ---- Independent coverage for the end-to-end tests ----

using testing::Cover;
using testing::ReferenceTriangle;

// Per-pixel comparison of a counting draw (red = times covered) with the reference.
struct CoverageReport {
  uint32_t inside = 0, outside = 0, near = 0;  // reference classification counts
  uint32_t mismatches = 0;                     // certain pixels covered the wrong number of times
  uint32_t double_hits = 0;                    // any pixel covered more than once
  std::string first_mismatch;
};

CoverageReport compare_coverage(const Framebuffer& framebuffer,
                                const std::vector<ReferenceTriangle>& triangles) {
  CoverageReport report;
  for (uint32_t y = 0; y < framebuffer.height(); ++y) {
    for (uint32_t x = 0; x < framebuffer.width(); ++x) {
      const float count = framebuffer.color(x, y).r;
      if (count > 1.0f) ++report.double_hits;
      bool near = false;
      float expected = 0.0f;
      for (const ReferenceTriangle& tri : triangles) {
        const Cover cover = tri.classify(x, y);
        near |= cover == Cover::Near;
        if (cover == Cover::Inside) expected += 1.0f;
      }
      if (near) {
        ++report.near;
        continue;
      }
      ++(expected > 0 ? report.inside : report.outside);
      if (count != expected) {
        if (report.mismatches++ == 0)
          report.first_mismatch = "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                  ") covered " + std::to_string(count) + " times, expected " +
                                  std::to_string(expected);
      }
    }
  }
  return report;
}

constexpr uint32_t kSize = 32;

// Draws one triangle (clip space) into a fresh kSize x kSize framebuffer and compares.
CoverageReport draw_and_compare(const std::array<glm::vec4, 3>& tri,
                                DrawStatistics* stats = nullptr) {
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  const DrawStatistics s = testing::draw_counting(renderer, framebuffer, {tri[0], tri[1], tri[2]});
  if (stats) *stats = s;
  return compare_coverage(framebuffer, {ReferenceTriangle(tri, kSize, kSize)});
}

std::string describe(const std::array<glm::vec4, 3>& tri) {
  std::ostringstream text;
  text.precision(9);
  for (const glm::vec4& v : tri)
    text << "(" << v.x << ", " << v.y << ", " << v.z << ", " << v.w << ") ";
  return text.str();
}

// ---- make_clip_planes / clip_outcode ----

TEST(ClipPlanes, OutcodesNameThePlanesAVertexIsOutside) {
  // Planes in the documented order: near, far, left, right, bottom, top; guard band
  // left -3, right 5, bottom -2, top 7 (asymmetric, to catch a swapped pair).
  const ClipPlanes planes = make_clip_planes(-3.0f, 5.0f, -2.0f, 7.0f);
  struct Case {
    glm::vec4 position;
    uint32_t code;
  };
  const std::array<Case, 14> cases{{
      {{0, 0, 0, 1}, 0},
      {{0, 0, -1, 1}, 0},  // on the near plane: inside (distance 0)
      {{0, 0, 1, 1}, 0},   // on the far plane
      {{0, 0, -1.5f, 1}, 1u << 0},
      {{0, 0, 2, 1}, 1u << 1},
      {{-3, 0, 0, 1}, 0},           // on the left guard plane
      {{-6.5f, 0, 0, 2}, 1u << 2},  // x < -3 w, with w = 2
      {{5, 0, 0, 1}, 0},
      {{10.5f, 0, 0, 2}, 1u << 3},
      {{0, -2.5f, 0, 1}, 1u << 4},
      {{0, 7.5f, 0, 1}, 1u << 5},
      {{-4, 8, 3, 1}, (1u << 1) | (1u << 2) | (1u << 5)},
      // Behind the eye: no z satisfies -w <= z <= w with w < 0, so near or far is set.
      {{0, 0, 0, -1}, 0x3Fu},
      {{0, 0, 5, -1}, 1u << 1 | 1u << 2 | 1u << 3 | 1u << 4 | 1u << 5},
  }};
  for (const Case& c : cases) {
    EXPECT_EQ(clip_outcode(planes, c.position), c.code)
        << c.position.x << ", " << c.position.y << ", " << c.position.z << ", " << c.position.w;
  }
}

TEST(ClipPlanes, ViewportGuardBandPlanesAreWhereWindowCoordinatesReachTheGuardBand) {
  // The renderer's planes for a 32 x 32 viewport: NDC x = (+-2^21 - 16) / 16. A vertex
  // just inside window x = 2^21 must be accepted and one just past it clipped; checked
  // through the statistics of a draw, so this is the planes the renderer really uses.
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  const double guard = kGuardBandPixels;
  for (double window_x : {guard - 64.0, guard + 64.0, -guard + 64.0, -guard - 64.0}) {
    const glm::vec4 far_vertex = testing::clip_from_window(window_x, 16.0, 0.5, 1.0, kSize, kSize);
    const std::vector<glm::vec4> tri{{-0.5f, -0.5f, 0, 1}, far_vertex, {-0.5f, 0.5f, 0, 1}};
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, tri);
    EXPECT_EQ(stats.clipped_primitives, std::fabs(window_x) > guard ? 1u : 0u) << window_x;
  }
}

// ---- clip_triangle ----

TEST(ClipTriangle, TriangleInsideIsUnchanged) {
  const ClipVertex a = make_vertex({0.1f, 0.2f, 0.3f, 1.0f}, {1.0f, 2.0f, 3.0f});
  const ClipVertex b = make_vertex({-0.7f, 0.4f, -0.9f, 1.5f}, {4.0f, 5.0f, 6.0f});
  const ClipVertex c = make_vertex({3.9f, -3.9f, 0.99f, 1.0f}, {7.0f, 8.0f, 9.0f});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 3, mask({false, true, false}), polygon);
  ASSERT_EQ(polygon.vertex_count, 3u);
  // Bit for bit and in order: an unclipped triangle must not be touched at all.
  EXPECT_TRUE(same_bits(polygon.vertex[0], a, 3));
  EXPECT_TRUE(same_bits(polygon.vertex[1], b, 3));
  EXPECT_TRUE(same_bits(polygon.vertex[2], c, 3));
}

TEST(ClipTriangle, OneVertexBehindTheNearPlaneGivesAQuadrilateral) {
  // c has z + w = -1.3 < 0; a and b are inside. Sutherland-Hodgman keeps a, b and adds
  // the crossings of b -> c and c -> a, in the input's winding: a, b, I(b, c), I(a, c).
  // All varyings smooth: they take the clip-space t.
  const ClipVertex a = make_vertex({0.1f, 0.2f, 0.3f, 1.0f}, {1.0f, -2.0f, 0.5f});
  const ClipVertex b = make_vertex({0.5f, -0.3f, 0.2f, 1.5f}, {4.0f, 3.0f, -0.25f});
  const ClipVertex c = make_vertex({-0.2f, 0.4f, -2.5f, 1.2f}, {-6.0f, 8.0f, 2.0f});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 3, mask({}), polygon);
  expect_polygon(polygon,
                 {expected_of(a, 3), expected_of(b, 3), near_intersection(b, c, 3),
                  near_intersection(a, c, 3)},
                 3);
  // The new vertices lie on the near plane.
  for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
    const glm::vec4& p = polygon.vertex[i].position;
    EXPECT_GE(p.z + p.w, -1e-6f) << i;
  }
}

TEST(ClipTriangle, TwoVerticesBehindTheNearPlaneGiveATriangle) {
  const ClipVertex a = make_vertex({0.3f, -0.1f, 0.5f, 2.0f}, {10.0f, 0.0f});
  const ClipVertex b = make_vertex({-0.4f, 0.6f, -3.0f, 1.0f}, {-5.0f, 1.0f});
  const ClipVertex c = make_vertex({0.8f, 0.7f, -1.75f, 1.25f}, {2.5f, -7.0f});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 2, mask({}), polygon);
  expect_polygon(polygon,
                 {expected_of(a, 2), near_intersection(a, b, 2), near_intersection(a, c, 2)}, 2);
}

TEST(ClipTriangle, TriangleEntirelyBehindTheNearPlaneLeavesNothing) {
  const ClipVertex a = make_vertex({0.3f, -0.1f, -2.5f, 2.0f}, {});
  const ClipVertex b = make_vertex({-0.4f, 0.6f, -3.0f, 1.0f}, {});
  const ClipVertex c = make_vertex({0.8f, 0.7f, -1.75f, 1.25f}, {});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 0, mask({}), polygon);
  EXPECT_EQ(polygon.vertex_count, 0u);
}

TEST(ClipTriangle, VerticesFarBeyondEveryPlaneAreCutExactlyAtThePlanes) {
  // (-r, -r), (r, -r), (0, r) with r = 10^30 contains the whole guard-band square
  // [-4, 4]^2, so clipping must leave exactly that square, counter-clockwise like the
  // input. Every edge here joins two vertices of size 10^30 on opposite sides of a plane
  // at 4: a new vertex computed as in + t (out - in) in float keeps nothing of the
  // plane's position (the float spacing at 10^30 is 7.6e22), unless the coordinate the
  // plane fixes is set on the plane itself.
  const float r = 1e30f;
  const ClipVertex a = make_vertex({-r, -r, 0.0f, 1.0f}, {});
  const ClipVertex b = make_vertex({r, -r, 0.0f, 1.0f}, {});
  const ClipVertex c = make_vertex({0.0f, r, 0.0f, 1.0f}, {});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 0, mask({}), polygon);
  auto corner = [](double x, double y) { return Expected{glm::dvec4(x, y, 0.0, 1.0), {}}; };
  expect_polygon(polygon, {corner(4, -4), corner(4, 4), corner(-4, 4), corner(-4, -4)}, 0);
}

TEST(ClipTriangle, GuardBandPlaneCutsAtTheGuardBand) {
  // b is beyond the right guard plane x <= 4 w. The crossings on a -> b and b -> c: by
  // hand, d = 4 w - x, t = d_in / (d_in - d_out).
  const ClipVertex a = make_vertex({0.0f, 0.0f, 0.0f, 1.0f}, {0.0f});
  const ClipVertex b = make_vertex({12.0f, 1.0f, 0.0f, 2.0f}, {8.0f});
  const ClipVertex c = make_vertex({0.0f, 1.0f, 0.0f, 1.0f}, {2.0f});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), a, b, c, 1, mask({}), polygon);
  auto cut = [](const ClipVertex& in, const ClipVertex& out) {
    const glm::dvec4 p(in.position), q(out.position);
    const double d_in = 4 * p.w - p.x, d_out = 4 * q.w - q.x;
    const double t = d_in / (d_in - d_out);
    return Expected{p + t * (q - p),
                    {in.varyings[0] + t * (double(out.varyings[0]) - in.varyings[0])}};
  };
  // a -> b: t = 4 / (4 + 4) = 0.5, so (6, 0.5, 0, 1.5) with varying 4; c -> b: the same t.
  EXPECT_EQ(cut(a, b).position, glm::dvec4(6.0, 0.5, 0.0, 1.5));
  expect_polygon(polygon, {expected_of(a, 1), cut(a, b), cut(c, b), expected_of(c, 1)}, 1);
}

// Noperspective components must equal the window-space linear interpolation of the
// original triangle at the new vertex's window position: screen barycentrics of the
// projected triangle there, computed from scratch (not from the edge's parameter).
void expect_noperspective_in_window_space(const std::array<ClipVertex, 3>& tri) {
  // Components: 0 smooth, 1 noperspective, 2 noperspective, 3 smooth.
  const NoPerspectiveMask noperspective = mask({false, true, true, false});
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), tri[0], tri[1], tri[2], 4, noperspective, polygon);
  ASSERT_GE(polygon.vertex_count, 3u);
  const std::array<glm::dvec4, 3> original{glm::dvec4(tri[0].position), glm::dvec4(tri[1].position),
                                           glm::dvec4(tri[2].position)};
  uint32_t new_vertices = 0;
  for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
    const ClipVertex& v = polygon.vertex[i];
    const glm::dvec4 p(v.position);
    const std::array<double, 3> screen =
        ndc_barycentrics(original, glm::dvec2(p.x / p.w, p.y / p.w));
    for (uint32_t c : {1u, 2u}) {
      double expected = 0.0;
      for (int k = 0; k < 3; ++k) expected += screen[k] * tri[k].varyings[c];
      EXPECT_NEAR(v.varyings[c], expected, 1e-5 * std::max(1.0, std::fabs(expected)))
          << "vertex " << i << " component " << c << describe(polygon, 4);
    }
    bool original_vertex = false;
    for (const ClipVertex& o : tri) original_vertex |= same_bits(v, o, 4);
    new_vertices += original_vertex ? 0 : 1;
  }
  EXPECT_GE(new_vertices, 2u) << "test geometry: the triangle must be clipped";
}

std::array<ClipVertex, 3> noperspective_case() {
  // c behind the near plane; every w different, so window- and clip-space t differ.
  return {make_vertex({0.2f, -0.3f, 0.1f, 1.0f}, {1.0f, 1.0f, -3.0f, 5.0f}),
          make_vertex({1.5f, 0.9f, 0.4f, 3.0f}, {2.0f, 9.0f, 4.0f, 6.0f}),
          make_vertex({-0.8f, 1.1f, -3.2f, 2.0f}, {3.0f, -5.0f, 0.5f, 7.0f})};
}

TEST(ClipTriangle, SmoothVaryingsUseTheClipSpaceParameter) {
  const std::array<ClipVertex, 3> tri = noperspective_case();
  ClippedPolygon polygon;
  clip_triangle(unit_planes(), tri[0], tri[1], tri[2], 4, mask({false, true, true, false}),
                polygon);
  // Smooth components 0 and 3 follow near_intersection's t; 1 and 2 are checked below.
  std::vector<Expected> expected{expected_of(tri[0], 4), expected_of(tri[1], 4),
                                 near_intersection(tri[1], tri[2], 4),
                                 near_intersection(tri[0], tri[2], 4)};
  ASSERT_EQ(polygon.vertex_count, 4u) << describe(polygon, 4);
  // Compare position and the smooth components only, in order a, b, I(b, c), I(a, c).
  for (uint32_t i = 0; i < 4; ++i) {
    const ClipVertex& v = polygon.vertex[i];
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR(v.position[c], expected[i].position[c], tolerance(expected[i].position[c])) << i;
    for (uint32_t c : {0u, 3u})
      EXPECT_NEAR(v.varyings[c], expected[i].varyings[c], tolerance(expected[i].varyings[c]))
          << i << "," << c;
  }
  // The clip-space and window-space parameters really differ here: the noperspective
  // component is far from what the clip-space t gives, so an implementation that used one
  // t for both would fail NoPerspectiveVaryingsAreLinearInWindowSpace.
  EXPECT_GT(std::fabs(polygon.vertex[2].varyings[1] - expected[2].varyings[1]), 1e-2);
}

TEST(ClipTriangle, NoPerspectiveVaryingsAreLinearInWindowSpace) {
  expect_noperspective_in_window_space(noperspective_case());
  // Two vertices out, and a triangle cut by near and by the right guard plane.
  expect_noperspective_in_window_space({make_vertex({0.1f, 0.1f, 0.5f, 1.0f}, {0, 2, 4, 0}),
                                        make_vertex({0.9f, -0.6f, -4.0f, 2.5f}, {0, -6, 1, 0}),
                                        make_vertex({-0.7f, 0.8f, -2.0f, 1.5f}, {0, 3, -8, 0})});
  expect_noperspective_in_window_space({make_vertex({0.1f, 0.1f, 0.5f, 1.0f}, {0, 2, 4, 0}),
                                        make_vertex({9.0f, -0.6f, 0.0f, 1.5f}, {0, -6, 1, 0}),
                                        make_vertex({-0.7f, 0.8f, -2.0f, 1.25f}, {0, 3, -8, 0})});
}

TEST(ClipTriangle, NoPerspectiveOnAnEdgeVerticalOnScreen) {
  // Edge a -> b crosses the near plane and is vertical on screen (x / w = 0.5 at both
  // ends) although x differs in clip space (0.5 vs 1). The window-space parameter must
  // then come from y: P = (0.75, 0.25, -1.5, 1.5) is at NDC y 1/6, two thirds of the way
  // from a (y 0) to b (y 0.25), so the noperspective value is 0 + 2/3 * 3 = 2, while
  // the clip-space t is 1/2 (value 1.5). Fails at the time of writing: window_space_t()
  // picks the axis by comparing clip-space x, finds 0 / 0 in NDC and falls back to the
  // clip-space t.
  const std::array<ClipVertex, 3> tri{make_vertex({0.5f, 0.0f, 0.0f, 1.0f}, {0, 0, 0, 0}),
                                      make_vertex({1.0f, 0.5f, -3.0f, 2.0f}, {0, 3, 3, 0}),
                                      make_vertex({-0.5f, 0.5f, 0.0f, 1.0f}, {0, 6, -6, 0})};
  expect_noperspective_in_window_space(tri);
}

TEST(ClipTriangle, VerticesBehindTheEyeNeverSurvive) {
  // Triangles with vertices at w < 0 and w = 0, in general position: every output vertex
  // must have w > 0 and lie in the view volume (within rounding), whichever planes cut it.
  const std::vector<std::array<glm::vec4, 3>> cases{
      {{{0.2f, 0.1f, 0.0f, 1.0f}, {0.5f, -0.4f, 0.0f, -1.0f}, {-0.3f, 0.6f, 0.0f, 2.0f}}},
      {{{0.2f, 0.1f, 0.3f, 1.0f}, {0.5f, -0.4f, 0.3f, -1.0f}, {-0.3f, 0.6f, -0.5f, -2.0f}}},
      {{{0.2f, 0.1f, 0.3f, 1.0f}, {1.0f, 0.5f, 0.0f, 0.0f}, {-0.3f, 0.6f, -0.5f, 1.5f}}},
      {{{0.2f, 0.1f, 0.3f, 1.0f}, {-3.0f, 2.0f, 7.0f, -4.0f}, {9.0f, -8.0f, 0.5f, 3.0f}}},
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    const auto& p = cases[k];
    ClippedPolygon polygon;
    clip_triangle(unit_planes(), make_vertex(p[0], {1.0f}), make_vertex(p[1], {2.0f}),
                  make_vertex(p[2], {3.0f}), 1, mask({}), polygon);
    // Each case has a vertex strictly inside, so a part of it must be left.
    EXPECT_GE(polygon.vertex_count, 3u) << "case " << k;
    for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
      const glm::vec4& v = polygon.vertex[i].position;
      const float eps = 1e-5f * std::max(1.0f, std::fabs(v.w));
      EXPECT_GT(v.w, 0.0f) << "case " << k << describe(polygon, 1);
      EXPECT_GE(v.z, -v.w - eps) << "case " << k << describe(polygon, 1);
      EXPECT_LE(v.z, v.w + eps) << "case " << k << describe(polygon, 1);
      EXPECT_LE(std::fabs(v.x), 4.0f * v.w + eps) << "case " << k << describe(polygon, 1);
      EXPECT_LE(std::fabs(v.y), 4.0f * v.w + eps) << "case " << k << describe(polygon, 1);
    }
  }
}

// The polygon vertex that is none of `originals`.
std::vector<ClipVertex> new_vertices(const ClippedPolygon& polygon,
                                     std::initializer_list<ClipVertex> originals,
                                     uint32_t components) {
  std::vector<ClipVertex> out;
  for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
    bool original = false;
    for (const ClipVertex& o : originals) original |= same_bits(polygon.vertex[i], o, components);
    if (!original) out.push_back(polygon.vertex[i]);
  }
  return out;
}

TEST(ClipTriangle, SharedEdgeGetsBitIdenticalNewVertices) {
  // Triangles (a, b, c) and (b, a, d) share edge a-b, which crosses the near plane (a in,
  // b out); each meets it in the opposite direction. The new vertex on it must be the
  // same bits in both, or the two pieces would crack or overlap after snapping.
  const ClipVertex a = make_vertex({0.31f, -0.23f, 0.41f, 1.13f}, {0.7f, 1.9f, -2.3f});
  const ClipVertex b = make_vertex({-0.71f, 0.63f, -2.93f, 1.71f}, {-3.1f, 0.37f, 5.3f});
  const ClipVertex c = make_vertex({0.93f, 0.81f, 0.17f, 1.37f}, {2.0f, 2.0f, 2.0f});
  const ClipVertex d = make_vertex({-0.43f, -0.97f, 0.23f, 0.91f}, {-1.0f, -1.0f, -1.0f});
  const NoPerspectiveMask noperspective = mask({false, true, false});

  // The test data must make direction matter: the crossing computed from b (the outside
  // end) differs in some bit from the one computed from a.
  {
    const float d_a = a.position.z + a.position.w, d_b = b.position.z + b.position.w;
    const float t_a = d_a / (d_a - d_b), t_b = d_b / (d_b - d_a);
    const glm::vec4 from_a = a.position + t_a * (b.position - a.position);
    const glm::vec4 from_b = b.position + t_b * (a.position - b.position);
    bool differs = false;
    for (int k = 0; k < 4; ++k)
      differs |= std::bit_cast<uint32_t>(from_a[k]) != std::bit_cast<uint32_t>(from_b[k]);
    ASSERT_TRUE(differs) << "test geometry: direction makes no difference here";
  }

  ClippedPolygon first, second;
  clip_triangle(unit_planes(), a, b, c, 3, noperspective, first);
  clip_triangle(unit_planes(), b, a, d, 3, noperspective, second);
  const Expected on_edge = near_intersection(a, b, 3);
  auto find_on_edge = [&](const ClippedPolygon& polygon) -> const ClipVertex* {
    for (uint32_t i = 0; i < polygon.vertex_count; ++i) {
      const glm::vec4& p = polygon.vertex[i].position;
      bool close = true;
      for (int k = 0; k < 4; ++k)
        close &= std::fabs(p[k] - on_edge.position[k]) <= tolerance(on_edge.position[k]);
      if (close) return &polygon.vertex[i];
    }
    return nullptr;
  };
  const ClipVertex* in_first = find_on_edge(first);
  const ClipVertex* in_second = find_on_edge(second);
  ASSERT_NE(in_first, nullptr) << describe(first, 3);
  ASSERT_NE(in_second, nullptr) << describe(second, 3);
  EXPECT_TRUE(same_bits(*in_first, *in_second, 3))
      << describe(first, 3) << "\nvs" << describe(second, 3);
  // Two new vertices each, one of them shared.
  EXPECT_EQ(new_vertices(first, {a, c}, 3).size(), 2u);
  EXPECT_EQ(new_vertices(second, {a, d}, 3).size(), 2u);
}

TEST(ClipTriangle, SharedEdgeThroughTheGuardBandGetsBitIdenticalNewVertices) {
  // The same through the right guard plane x <= 4 w, the edge met both ways.
  const ClipVertex a = make_vertex({0.37f, 0.11f, 0.2f, 1.07f}, {0.3f});
  const ClipVertex b = make_vertex({13.3f, -1.9f, 0.1f, 1.93f}, {-7.7f});
  const ClipVertex c = make_vertex({0.5f, 1.3f, 0.0f, 1.0f}, {1.0f});
  const ClipVertex d = make_vertex({0.7f, -1.7f, 0.0f, 1.1f}, {2.0f});
  ClippedPolygon first, second;
  clip_triangle(unit_planes(), a, b, c, 1, mask({}), first);
  clip_triangle(unit_planes(), b, a, d, 1, mask({}), second);
  const std::vector<ClipVertex> new_first = new_vertices(first, {a, c}, 1);
  const std::vector<ClipVertex> new_second = new_vertices(second, {a, d}, 1);
  ASSERT_EQ(new_first.size(), 2u) << describe(first, 1);
  ASSERT_EQ(new_second.size(), 2u) << describe(second, 1);
  uint32_t shared = 0;
  for (const ClipVertex& u : new_first)
    for (const ClipVertex& v : new_second) shared += same_bits(u, v, 1) ? 1 : 0;
  EXPECT_EQ(shared, 1u) << describe(first, 1) << "\nvs" << describe(second, 1);
}

// ---- End to end: coverage of clipped triangles ----

void expect_coverage(const std::array<glm::vec4, 3>& tri, uint32_t min_inside) {
  SCOPED_TRACE(describe(tri));
  DrawStatistics stats;
  const CoverageReport report = draw_and_compare(tri, &stats);
  EXPECT_EQ(report.mismatches, 0u) << report.first_mismatch;
  EXPECT_EQ(report.double_hits, 0u);
  // The reference must have something certain to compare: pixels inside and (unless the
  // triangle covers everything) outside.
  EXPECT_GE(report.inside, min_inside);
  EXPECT_GE(report.outside, 100u);
  EXPECT_EQ(stats.clipping_input_primitives, 1u);
}

TEST(ClipEndToEnd, VerticesFarBeyondTheGuardBandRenderTheRightPixels) {
  // One vertex at x = 10^7 w: a wedge from the left half of the screen to the right edge.
  for (float w : {1.0f, 3.5f}) {
    expect_coverage({glm::vec4(-0.8f, -0.6f, 0.0f, 1.0f), glm::vec4(1e7f * w, 2e6f * w, 0.0f, w),
                     glm::vec4(-0.2f, 0.9f, 0.0f, 1.0f)},
                    100);
  }
  // 10^30: the two edges to it are horizontal on screen to any precision.
  expect_coverage({glm::vec4(-0.5f, -0.5f, 0.0f, 1.0f), glm::vec4(1e30f, 0.0f, 0.0f, 1.0f),
                   glm::vec4(-0.5f, 0.5f, 0.0f, 1.0f)},
                  100);
  expect_coverage({glm::vec4(-0.6f, 0.7f, 0.2f, 1.0f), glm::vec4(0.4f, 0.8f, -0.2f, 1.0f),
                   glm::vec4(0.3f, -1e30f, 0.0f, 1.0f)},
                  100);
  // Two vertices far away in different directions, with perspective.
  expect_coverage({glm::vec4(-3e9f, 1e9f, 0.0f, 0.5f), glm::vec4(0.1f, -0.2f, 0.3f, 1.0f),
                   glm::vec4(2e8f, 5e8f, 0.0f, 2.0f)},
                  100);
}

// All three vertices far outside: the clipper leaves a polygon cut by four guard planes,
// drawn as a fan whose inner edges cross the screen. Every pixel must be hit once.
void expect_huge_triangle_covers_every_pixel_once(float reach) {
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  const DrawStatistics stats = testing::draw_counting(
      renderer, framebuffer, {{-reach, -reach, 0, 1}, {reach, -reach, 0, 1}, {0, reach, 0, 1}});
  uint32_t wrong = 0;
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      if (framebuffer.color(x, y).r == 1.0f) continue;
      if (wrong++ == 0)
        ADD_FAILURE() << "pixel " << x << "," << y << " covered " << framebuffer.color(x, y).r
                      << " times";
    }
  }
  EXPECT_EQ(wrong, 0u) << "of " << kSize * kSize << " pixels";
  EXPECT_EQ(stats.clipped_primitives, 1u);
  EXPECT_GE(stats.clipping_output_primitives, 2u);
}

TEST(ClipEndToEnd, HugeTriangleAt1e7CoversEveryPixelExactlyOnce) {
  expect_huge_triangle_covers_every_pixel_once(1e7f);
}

TEST(ClipEndToEnd, HugeTriangleAt1e30CoversEveryPixelExactlyOnce) {
  // Fails at the time of writing: half the screen (window y < 16) is left empty. See
  // ClipTriangle.VerticesFarBeyondEveryPlaneAreCutExactlyAtThePlanes for the cause.
  expect_huge_triangle_covers_every_pixel_once(1e30f);
}

TEST(ClipEndToEnd, VertexBehindTheEyeRendersTheVisiblePart) {
  // z = 0 everywhere, so the near plane is w = 0 itself: the visible part runs off to
  // infinity on screen, where c's projection (which lies inside the viewport) is not part
  // of it at all.
  expect_coverage({glm::vec4(-0.5f, -0.5f, 0.0f, 1.0f), glm::vec4(0.5f, -0.5f, 0.0f, 1.0f),
                   glm::vec4(0.2f, 0.6f, 0.0f, -1.0f)},
                  50);
  // A perspective projection (near 1, far 100, 90 degrees): clip = (x, y, -(101 z + 200)
  // / 99, -z) of eye-space points. c is 2 units behind the eye: the near plane (eye
  // z = -1, where NDC = eye x, y) cuts a -> c and b -> c three quarters of the way, at
  // (-+2, 0.5), so the visible part is the trapezoid a (-0.8, -0.6), b (0.8, -0.6),
  // (2, 0.5), (-2, 0.5) in NDC; c itself projects to (0, -4/3), below the screen.
  auto project = [](double x, double y, double z) {
    return glm::vec4(float(x), float(y), float(-(101.0 * z + 200.0) / 99.0), float(-z));
  };
  expect_coverage(
      {project(-8.0, -6.0, -10.0), project(8.0, -6.0, -10.0), project(0.0, 8.0 / 3.0, 2.0)}, 200);
  // Two vertices behind the eye: a just in front of the near plane at NDC (-0.82, -0.82),
  // b and c behind it; the near plane cuts a -> b at NDC (0.9, -0.8) and a -> c at
  // (-0.8, 0.9), a triangle of about a third of the screen.
  expect_coverage({project(-0.9, -0.9, -1.1), project(36.9, 1.2, 1.0), project(1.2, 36.9, 1.0)},
                  200);
}

TEST(ClipEndToEnd, TriangleEntirelyBehindTheEyeRendersNothing) {
  // Projected naively (dividing by w) each of these lands inside the viewport; all of it
  // is behind the eye, so nothing may be drawn.
  auto project = [](double x, double y, double z) {
    return glm::vec4(float(x), float(y), float(-(101.0 * z + 200.0) / 99.0), float(-z));
  };
  const std::vector<std::array<glm::vec4, 3>> cases{
      {glm::vec4(0.5f, 0.5f, 0.0f, -1.0f), glm::vec4(-0.5f, 0.5f, 0.0f, -1.0f),
       glm::vec4(0.0f, -0.5f, 0.0f, -1.0f)},
      {project(-1.0, -1.0, 3.0), project(2.0, -0.5, 2.0), project(0.5, 1.0, 4.0)},
  };
  for (const auto& tri : cases) {
    SCOPED_TRACE(describe(tri));
    Renderer renderer({.threads = 1});
    Framebuffer framebuffer(kSize, kSize);
    const DrawStatistics stats =
        testing::draw_counting(renderer, framebuffer, {tri[0], tri[1], tri[2]});
    EXPECT_EQ(stats.fragment_shader_invocations, 0u);
    EXPECT_EQ(stats.clipping_input_primitives, 1u);
    EXPECT_EQ(stats.clipped_primitives, 1u);
    EXPECT_EQ(stats.clipping_output_primitives, 0u);
    for (uint32_t y = 0; y < kSize; ++y)
      for (uint32_t x = 0; x < kSize; ++x)
        ASSERT_EQ(framebuffer.color(x, y).r, 0.0f) << x << "," << y;
  }
}

TEST(ClipEndToEnd, FarPlaneCutsTheTriangle) {
  // b is beyond the far plane (z = 3 w): the part with z > w is gone.
  expect_coverage({glm::vec4(-0.8f, -0.8f, 0.0f, 1.0f), glm::vec4(0.8f, -0.6f, 3.0f, 1.0f),
                   glm::vec4(0.0f, 0.9f, -0.5f, 1.0f)},
                  100);
}

TEST(ClipEndToEnd, SharedEdgeCrossingTheNearPlaneHasNoCrackAndNoDoubleHit) {
  // Two triangles sharing edge a-b, which crosses the near plane, with perspective. Along
  // the shared edge every pixel must be covered exactly once: only the outer edges (and
  // the near plane's line) are given a margin.
  const glm::vec4 a(-0.7f, -0.9f, 0.3f, 1.1f), b(0.6f, 0.9f, -2.6f, 1.4f);
  const glm::vec4 c(0.9f, -0.8f, 0.1f, 1.2f), d(-0.95f, 0.7f, 0.2f, 0.9f);
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(kSize, kSize);
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, {a, b, c, b, a, d});
  EXPECT_EQ(stats.clipped_primitives, 2u);
  const ReferenceTriangle first({a, b, c}, kSize, kSize), second({b, a, d}, kSize, kSize);
  uint32_t certain = 0, mismatches = 0;
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      const float count = framebuffer.color(x, y).r;
      ASSERT_LE(count, 1.0f) << "double hit at " << x << "," << y;
      // Edge a-b is the line opposite c (index 2) in the first, opposite d (2) in the second.
      const Cover p = first.classify(x, y, 1.0, 2), q = second.classify(x, y, 1.0, 2);
      if (p == Cover::Near || q == Cover::Near) continue;
      const float expected =
          (p == Cover::Inside ? 1.0f : 0.0f) + (q == Cover::Inside ? 1.0f : 0.0f);
      ++certain;
      if (count != expected && mismatches++ == 0)
        ADD_FAILURE() << "pixel " << x << "," << y << " covered " << count << ", expected "
                      << expected;
    }
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GE(certain, 200u);
}

// ---- Statistics ----

TEST(ClipStatistics, CountsMatchHandCounts) {
  // One draw per scene on a 16 x 16 viewport (right guard plane at NDC x = (2^21 - 8) / 8
  // = 262143). Counts by hand from Sutherland-Hodgman: a triangle with one vertex cut off
  // becomes a quadrilateral (2 output triangles), with two vertices cut off a triangle.
  struct Scene {
    const char* name;
    std::vector<glm::vec4> vertices;
    uint64_t input, output, clipped, nonfinite;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Scene> scenes{
      {"inside", {{-0.5f, -0.5f, 0, 1}, {0.5f, -0.5f, 0, 1}, {0, 0.5f, 0, 1}}, 1, 1, 0, 0},
      {"one vertex behind near",
       {{-0.5f, -0.5f, 0, 1}, {0.5f, -0.5f, 0, 1}, {0, 0.5f, -3, 1}},
       1,
       2,
       1,
       0},
      {"two vertices behind near",
       {{-0.5f, -0.5f, 0, 1}, {0.5f, -0.5f, -3, 1}, {0, 0.5f, -3, 1}},
       1,
       1,
       1,
       0},
      {"all behind near",
       {{-0.5f, -0.5f, -3, 1}, {0.5f, -0.5f, -3, 1}, {0, 0.5f, -3, 1}},
       1,
       0,
       1,
       0},
      {"beyond far", {{-0.5f, -0.5f, 2, 1}, {0.5f, -0.5f, 2, 1}, {0, 0.5f, 2, 1}}, 1, 0, 1, 0},
      {"NaN", {{-0.5f, -0.5f, 0, 1}, {nan, -0.5f, 0, 1}, {0, 0.5f, 0, 1}}, 0, 0, 0, 1},
      // Off the viewport but inside the guard band: no clipping, only scissoring.
      {"off viewport", {{2, -0.5f, 0, 1}, {3, -0.5f, 0, 1}, {2.5f, 0.5f, 0, 1}}, 1, 1, 0, 0},
      {"one vertex beyond right guard",
       {{-0.5f, -0.5f, 0, 1}, {1e7f, 0, 0, 1}, {-0.5f, 0.5f, 0, 1}},
       1,
       2,
       1,
       0},
      {"all beyond right guard",
       {{1e6f, -0.5f, 0, 1}, {2e6f, -0.5f, 0, 1}, {1.5e6f, 0.5f, 0, 1}},
       1,
       0,
       1,
       0},
      // a (0, 0, 0, 1) inside; b (6e5, 0, 0, 1) beyond the right guard plane only; c
      // (0, 0.5, -1.5, 1) behind near only. Near: a, b, I(b, c) = b + 2/3 (c - b) =
      // (2e5, 1/3, -1, 1) (inside the guard band), I(a, c) = (0, 1/3, -1, 1). Right:
      // a, X(a, b), X(b, I(b, c)), I(b, c), I(a, c): 5 vertices, 3 triangles.
      {"near and right guard", {{0, 0, 0, 1}, {6e5f, 0, 0, 1}, {0, 0.5f, -1.5f, 1}}, 1, 3, 1, 0},
      // b only beyond the right guard plane, but c so far behind near that I(b, c) is
      // beyond it too: a, X(a, b), X(I(b, c), I(a, c)), I(a, c): 4 vertices, 2 triangles.
      {"near and right guard, 4 left",
       {{0, 0, 0, 1}, {1e7f, 0, 0, 1}, {0, 0.5f, -3, 1}},
       1,
       2,
       1,
       0},
  };
  Renderer renderer({.threads = 1});
  for (const Scene& scene : scenes) {
    SCOPED_TRACE(scene.name);
    Framebuffer framebuffer(16, 16);
    const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, scene.vertices);
    EXPECT_EQ(stats.primitives_submitted, 1u);
    EXPECT_EQ(stats.clipping_input_primitives, scene.input);
    EXPECT_EQ(stats.clipping_output_primitives, scene.output);
    EXPECT_EQ(stats.clipped_primitives, scene.clipped);
    EXPECT_EQ(stats.nonfinite_primitives, scene.nonfinite);
    // Every output primitive goes through setup exactly once.
    EXPECT_EQ(stats.rasterized_primitives + stats.culled_primitives + stats.degenerate_primitives +
                  stats.outside_viewport_primitives + stats.between_pixel_centers_primitives +
                  stats.outside_scissor_primitives,
              scene.output);
  }

  // All scenes in one draw: the counters add up.
  std::vector<glm::vec4> all;
  uint64_t input = 0, output = 0, clipped = 0;
  for (const Scene& scene : scenes) {
    all.insert(all.end(), scene.vertices.begin(), scene.vertices.end());
    input += scene.input;
    output += scene.output;
    clipped += scene.clipped;
  }
  Framebuffer framebuffer(16, 16);
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, all);
  EXPECT_EQ(stats.primitives_submitted, scenes.size());
  EXPECT_EQ(stats.clipping_input_primitives, input);
  EXPECT_EQ(stats.clipping_output_primitives, output);
  EXPECT_EQ(stats.clipped_primitives, clipped);
  EXPECT_EQ(input, 10u);
  EXPECT_EQ(output, 12u);
  EXPECT_EQ(clipped, 8u);
}

TEST(ClipStatistics, StripWithOneVertexBehindTheNearPlane) {
  // A strip of 4 triangles whose element 2 is behind the near plane: triangles 0, 1 and 2
  // contain it and each loses one corner (quadrilateral: 2 outputs), triangle 3 is whole.
  std::vector<glm::vec4> v;
  for (int k = 0; k < 6; ++k)
    v.emplace_back(-0.8f + 0.3f * float(k), k % 2 ? -0.6f : 0.6f, k == 2 ? -3.0f : 0.0f, 1.0f);
  const std::vector<float> data = testing::flatten(v);
  const VertexAttribute attribute{data, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 6;
  PipelineState state;
  state.topology = Topology::TriangleStrip;
  Renderer renderer({.threads = 1});
  Framebuffer framebuffer(16, 16);
  const DrawStatistics stats =
      renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, {});
  EXPECT_EQ(stats.primitives_submitted, 4u);
  EXPECT_EQ(stats.clipping_input_primitives, 4u);
  EXPECT_EQ(stats.clipped_primitives, 3u);
  EXPECT_EQ(stats.clipping_output_primitives, 7u);
}

}  // namespace
}  // namespace shadelab
