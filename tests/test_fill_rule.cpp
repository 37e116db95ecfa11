// Coverage, the tie rule and watertightness, modelled on dEQP's fill-rule cases: every
// test draws with additive blending so a pixel's red channel counts the triangles that
// covered it, and compares with an independent per-pixel integer evaluation
// (reference_raster.h) or with properties that need no reference at all (no pixel hit
// twice, no pixel inside the union missed).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>

#include "reference_raster.h"
#include "test_support.h"
#include "triangle_generator.h"

namespace shadelab {
namespace {

using testing::FixedPoint;

constexpr int kSize = 128;  // a power of two, so on-grid vertices map to clip space exactly

using testing::snap;

std::vector<int> render_counts(const std::vector<FixedPoint>& vertices,
                               RendererOptions options = {.threads = 1},
                               const std::vector<float>& w = {}) {
  std::vector<glm::vec4> clip;
  for (size_t i = 0; i < vertices.size(); ++i)
    clip.push_back(testing::clip_from_fixed(vertices[i], kSize, 0.0f, w.empty() ? 1.0f : w[i]));
  Renderer renderer(options);
  Framebuffer framebuffer(kSize, kSize);
  testing::draw_counting(renderer, framebuffer, clip);
  std::vector<int> counts(size_t(kSize) * kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) counts[size_t(y) * kSize + x] = int(framebuffer.color(x, y).r);
  return counts;
}

int max_count(const std::vector<int>& counts) {
  return *std::max_element(counts.begin(), counts.end());
}
int total(const std::vector<int>& counts) {
  return std::accumulate(counts.begin(), counts.end(), 0);
}

void expect_same_counts(const std::vector<int>& actual, const std::vector<int>& expected) {
  int mismatches = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const size_t i = size_t(y) * kSize + x;
      if (actual[i] != expected[i] && ++mismatches <= 10)
        ADD_FAILURE() << "pixel (" << x << ", " << y << "): covered " << actual[i]
                      << " times, reference says " << expected[i];
    }
  }
  EXPECT_EQ(mismatches, 0);
}

// A 4x4 grid of quads, each rotated by its own angle and split along both diagonals into
// four triangles meeting at the quad's centre (dEQP's fill_rule "quads" case).
std::vector<FixedPoint> rotated_quad_grid(bool both_diagonals) {
  std::vector<FixedPoint> vertices;
  const double cell = kSize / 4.0;
  for (int row = 0; row < 4; ++row) {
    for (int column = 0; column < 4; ++column) {
      const double cx = (column + 0.5) * cell, cy = (row + 0.5) * cell;
      const double angle = 0.1 + 0.37 * (row * 4 + column);
      std::array<FixedPoint, 4> corner;
      for (int k = 0; k < 4; ++k) {
        const double a = angle + k * std::numbers::pi / 2;
        corner[k] = snap(cx + 0.45 * cell * std::cos(a), cy + 0.45 * cell * std::sin(a));
      }
      if (both_diagonals) {
        const FixedPoint centre{(corner[0].x + corner[2].x) / 2, (corner[0].y + corner[2].y) / 2};
        for (int k = 0; k < 4; ++k)
          vertices.insert(vertices.end(), {centre, corner[k], corner[(k + 1) % 4]});
      } else {
        vertices.insert(vertices.end(),
                        {corner[0], corner[1], corner[2], corner[0], corner[2], corner[3]});
      }
    }
  }
  return vertices;
}

TEST(FillRule, RotatedQuadGridMatchesReferenceAndIsWatertight) {
  const std::vector<FixedPoint> quads = rotated_quad_grid(true);
  const std::vector<int> counts = render_counts(quads);
  expect_same_counts(counts, testing::reference_coverage(quads, kSize, kSize));
  EXPECT_EQ(max_count(counts), 1) << "a pixel was hit twice";
  // The union of the four triangles of each quad is the quad itself: the same pixels as
  // the quad split along one diagonal only, evaluated by the reference.
  const std::vector<int> union_expected =
      testing::reference_coverage(rotated_quad_grid(false), kSize, kSize);
  expect_same_counts(counts, union_expected);
  EXPECT_GT(total(counts), kSize * kSize / 3) << "the quads cover about 40 % of the image";
}

TEST(FillRule, FanAroundVertexOnPixelCentreHitsThatPixelOnce) {
  const FixedPoint centre{64 * 256 + 128, 64 * 256 + 128};  // exactly the centre of pixel (64, 64)
  constexpr int kSpokes = 12;
  std::vector<FixedPoint> rim;
  for (int k = 0; k < kSpokes; ++k) {
    const double a = 2 * std::numbers::pi * k / kSpokes + 0.05;
    rim.push_back(snap(64.5 + 40 * std::cos(a), 64.5 + 40 * std::sin(a)));
  }
  std::vector<FixedPoint> fan, other_triangulation;
  for (int k = 0; k < kSpokes; ++k) fan.insert(fan.end(), {centre, rim[k], rim[(k + 1) % kSpokes]});
  for (int k = 1; k + 1 < kSpokes; ++k)
    other_triangulation.insert(other_triangulation.end(), {rim[0], rim[k], rim[k + 1]});

  const std::vector<int> counts = render_counts(fan);
  EXPECT_EQ(counts[size_t(64) * kSize + 64], 1) << "the pixel whose centre is the shared vertex";
  EXPECT_EQ(max_count(counts), 1);
  expect_same_counts(counts, testing::reference_coverage(fan, kSize, kSize));
  // Same polygon, triangulated from a rim vertex instead: the same pixels.
  expect_same_counts(counts, testing::reference_coverage(other_triangulation, kSize, kSize));
}

// Every kind of triangle the shared generator makes (triangle_generator.h), reaching 8 pixels
// past the viewport on each side: random ones of every size on the grid, on pixel centres and
// on pixel corners; axis-aligned right triangles, small ones and slivers, where the tie rule
// decides most samples.
TEST(FillRule, GeneratedTrianglesMatchReference) {
  testing::Rng rng(20261213);
  const testing::WindowSquare square{-8, kSize + 8};
  std::vector<testing::WindowTriangle> window;
  const auto add = [&](const std::vector<testing::WindowTriangle>& more) {
    window.insert(window.end(), more.begin(), more.end());
  };
  for (const auto& [q, count] :
       {std::pair{testing::Quantize::Grid, 150}, std::pair{testing::Quantize::PixelCenter, 50},
        std::pair{testing::Quantize::PixelCorner, 50}})
    add(testing::triangles(count, [&] { return testing::random_triangle(rng, q, square); }));
  add(testing::triangles(100, [&] { return testing::axis_aligned_triangle(rng, square); }));
  add(testing::triangles(150, [&] { return testing::small_triangle(rng, square); }));
  add(testing::triangles(100, [&] { return testing::sliver_triangle(rng, square); }));
  testing::shuffle_winding(rng, window);
  std::vector<FixedPoint> vertices;
  for (const testing::WindowTriangle& t : window)
    for (const testing::WindowPoint& v : t) vertices.push_back(snap(v[0], v[1]));
  // Some vertices exactly on pixel centres and edges through them.
  vertices.insert(vertices.end(), {{10 * 256 + 128, 10 * 256 + 128},
                                   {40 * 256 + 128, 10 * 256 + 128},
                                   {10 * 256 + 128, 40 * 256 + 128}});
  // Tile size 8 puts many small triangles across a tile's edge: each tile must place only its
  // own pixels of a triangle that setup tested (TriangleSetup::small_coverage).
  const std::vector<int> expected = testing::reference_coverage(vertices, kSize, kSize);
  for (const uint32_t tile_size : {64u, 8u}) {
    SCOPED_TRACE(::testing::Message() << "tile size " << tile_size);
    expect_same_counts(render_counts(vertices, {.threads = 1, .tile_size = tile_size}), expected);
  }
}

// A jittered lattice triangulated with random diagonals: a watertight mesh whose union is
// the lattice's rectangle (its boundary vertices are not jittered).
std::vector<FixedPoint> jittered_mesh(uint32_t seed) {
  constexpr int kCells = 9;
  const double x0 = 7.3, y0 = 5.9, step = 12.7;
  std::mt19937 random(seed);
  // Under a quarter of a cell, so every cell stays convex and either diagonal splits it
  // into two triangles that do not overlap.
  std::uniform_real_distribution<double> jitter(-0.2 * step, 0.2 * step);
  std::vector<FixedPoint> lattice;
  for (int j = 0; j <= kCells; ++j) {
    for (int i = 0; i <= kCells; ++i) {
      const bool boundary = i == 0 || j == 0 || i == kCells || j == kCells;
      lattice.push_back(snap(x0 + i * step + (boundary ? 0 : jitter(random)),
                             y0 + j * step + (boundary ? 0 : jitter(random))));
    }
  }
  std::vector<FixedPoint> vertices;
  std::bernoulli_distribution flip(0.5);
  auto at = [&](int i, int j) { return lattice[size_t(j) * (kCells + 1) + i]; };
  for (int j = 0; j < kCells; ++j) {
    for (int i = 0; i < kCells; ++i) {
      const FixedPoint a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (flip(random))
        vertices.insert(vertices.end(), {a, b, c, a, c, d});
      else
        vertices.insert(vertices.end(), {a, b, d, b, c, d});
    }
  }
  return vertices;
}

TEST(FillRule, JitteredMeshIsWatertight) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<FixedPoint> mesh = jittered_mesh(seed);
    const std::vector<int> counts = render_counts(mesh);
    EXPECT_EQ(max_count(counts), 1) << "seed " << seed;
    expect_same_counts(counts, testing::reference_coverage(mesh, kSize, kSize));
    // The union is the rectangle of the lattice's corners.
    const FixedPoint lo = mesh.front();
    const FixedPoint hi = snap(7.3 + 9 * 12.7, 5.9 + 9 * 12.7);
    const std::vector<FixedPoint> rectangle{lo, {hi.x, lo.y}, hi, lo, hi, {lo.x, hi.y}};
    expect_same_counts(counts, testing::reference_coverage(rectangle, kSize, kSize));
  }
}

// dEQP's projected variants: the same meshes with each vertex given its own w in
// [0.1, 4]. Window positions are then rounded in float, so they are no longer exact
// grid points; the properties below hold anyway: no pixel is hit twice, and every pixel
// clearly inside the union is hit.
TEST(FillRule, ProjectedMeshesHaveNoCracksAndNoDoubleHits) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> w_distribution(0.1f, 4.0f);
  for (const auto& mesh : {jittered_mesh(11), rotated_quad_grid(true)}) {
    // Shared vertices must keep their shared w, so w is drawn per distinct position.
    std::map<std::pair<int64_t, int64_t>, float> w_of;
    std::vector<float> w;
    for (const FixedPoint& p : mesh) {
      auto [it, inserted] = w_of.try_emplace({p.x, p.y}, 0.0f);
      if (inserted) it->second = w_distribution(random);
      w.push_back(it->second);
    }
    const std::vector<int> counts = render_counts(mesh, {.threads = 2, .tile_size = 16}, w);
    EXPECT_EQ(max_count(counts), 1);
    // Pixels whose centre is inside the exact union by the reference, away from its
    // outer boundary, must be covered: compare against the union shrunk by one pixel.
    const std::vector<int> exact = testing::reference_coverage(mesh, kSize, kSize);
    int checked = 0;
    for (int y = 1; y + 1 < kSize; ++y) {
      for (int x = 1; x + 1 < kSize; ++x) {
        bool interior = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) interior &= exact[size_t(y + dy) * kSize + x + dx] == 1;
        if (!interior) continue;
        ++checked;
        EXPECT_EQ(counts[size_t(y) * kSize + x], 1) << "crack at (" << x << ", " << y << ")";
      }
    }
    EXPECT_GT(checked, 2000);
  }
}

// docs/gl-rules.md's tie rule on axis-aligned edges through pixel centres: the rectangle
// [2.5, 6.5] x [3.5, 8.5] has its left and bottom edges (inclusive) through the centres of
// column 2 and row 3, its right and top edges (exclusive) through column 6 and row 8. It
// covers columns 2..5 and rows 3..7: 4 x 5 = 20 pixels, each once, in either winding and
// either diagonal.
TEST(FillRule, TieRuleOnVerticalAndHorizontalEdges) {
  const FixedPoint a{2 * 256 + 128, 3 * 256 + 128}, b{6 * 256 + 128, 3 * 256 + 128},
      c{6 * 256 + 128, 8 * 256 + 128}, d{2 * 256 + 128, 8 * 256 + 128};
  const std::vector<std::vector<FixedPoint>> variants{
      {a, b, c, a, c, d}, {a, c, b, a, d, c}, {a, b, d, b, c, d}, {b, a, d, c, b, d}};
  for (const auto& rectangle : variants) {
    const std::vector<int> counts = render_counts(rectangle);
    EXPECT_EQ(total(counts), 20);
    for (int y = 0; y < kSize; ++y) {
      for (int x = 0; x < kSize; ++x) {
        const int expected = (x >= 2 && x <= 5 && y >= 3 && y <= 7) ? 1 : 0;
        ASSERT_EQ(counts[size_t(y) * kSize + x], expected) << "pixel (" << x << ", " << y << ")";
      }
    }
  }
}

// A single triangle with a horizontal edge through pixel centres: included when the
// interior is above the edge, excluded when below.
TEST(FillRule, HorizontalEdgeBelongsToTheTriangleAboveIt) {
  const FixedPoint left{10 * 256 + 128, 20 * 256 + 128}, right{30 * 256 + 128, 20 * 256 + 128};
  const FixedPoint above{20 * 256 + 128, 40 * 256 + 128}, below{20 * 256 + 128, 0 * 256 + 128};
  const std::vector<int> up = render_counts({left, right, above});
  const std::vector<int> down = render_counts({left, right, below});
  int row_up = 0, row_down = 0;
  for (int x = 0; x < kSize; ++x) {
    row_up += up[size_t(20) * kSize + x];
    row_down += down[size_t(20) * kSize + x];
  }
  // Samples x + 0.5 for x = 10..29 lie on the shared edge, the endpoint at 30.5 is on the
  // right (exclusive) edge of the upper triangle.
  EXPECT_EQ(row_up, 20);
  EXPECT_EQ(row_down, 0);
}

}  // namespace
}  // namespace shadelab
