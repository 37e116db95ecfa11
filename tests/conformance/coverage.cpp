// Case 1: coverage and the tie rule. Additive counting scenes of unclipped triangles (random
// ones on the 1/256 grid, on pixel centres, on pixel corners and off the grid; axis-aligned,
// small and sliver ones; projective ones; odd viewports; watertight meshes), whose hit count
// per pixel must match llvmpipe's exactly. Models of both rasterizers (references.h) must
// reproduce both images, which is what explains a difference when one appears.
#include <cinttypes>
#include <climits>
#include <cmath>
#include <numbers>
#include <ostream>
#include <utility>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

namespace gen = shadelab::testing;

struct CoverageScene {
  CoverageScene(std::string name_, std::vector<ClipTriangle> triangles_,
                sl::Viewport viewport_ = kFullViewport)
      : name(std::move(name_)), triangles(std::move(triangles_)), viewport(viewport_) {}
  std::string name;
  std::vector<ClipTriangle> triangles;
  sl::Viewport viewport = kFullViewport;
  bool one_draw_per_triangle = false;
  int max_expected_hits = INT_MAX;
  // Built so that a viewport transform rounded twice (no fma) would snap a vertex elsewhere.
  bool fma_decides = false;
  std::string note;
  friend void PrintTo(const CoverageScene& s, std::ostream* os) { *os << s.name; }
};

std::vector<ClipTriangle> clip_triangles(const std::vector<gen::WindowTriangle>& window) {
  std::vector<ClipTriangle> clip;
  for (const gen::WindowTriangle& t : window) clip.push_back(clip_triangle(t));
  return clip;
}

// A mesh of n x n quads of `cell` pixels, rotated by `angle` about `center`, each quad split
// along both diagonals into four triangles around its centre: every shared edge is drawn
// from both sides, so every pixel inside is hit exactly once.
std::vector<gen::WindowTriangle> rotated_quad_grid(int n, double cell, double angle, double cx,
                                                   double cy, gen::Quantize q) {
  auto point = [&](double u, double v) {
    const double x = (u - n / 2.0) * cell, y = (v - n / 2.0) * cell;
    return gen::WindowPoint{gen::quantize(cx + x * std::cos(angle) - y * std::sin(angle), q),
                            gen::quantize(cy + x * std::sin(angle) + y * std::cos(angle), q)};
  };
  std::vector<gen::WindowTriangle> out;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto a = point(i, j), b = point(i + 1, j), c = point(i + 1, j + 1), d = point(i, j + 1);
      const auto m = point(i + 0.5, j + 0.5);
      out.push_back({{a, b, m}});
      out.push_back({{b, c, m}});
      out.push_back({{c, d, m}});
      out.push_back({{d, a, m}});
    }
  return out;
}

std::vector<CoverageScene> coverage_scenes() {
  std::vector<CoverageScene> scenes;
  {
    gen::Rng rng(1001);
    std::vector<std::pair<std::string, std::vector<gen::WindowTriangle>>> families;
    for (const auto& [name, q] :
         {std::pair{"random, vertices on 1/256 grid", gen::Quantize::Grid},
          std::pair{"random, vertices on pixel centres", gen::Quantize::PixelCenter},
          std::pair{"random, vertices on pixel corners", gen::Quantize::PixelCorner},
          std::pair{"random, vertices off the grid", gen::Quantize::None}})
      families.emplace_back(name,
                            gen::triangles(400, [&] { return gen::random_triangle(rng, q); }));
    families.emplace_back("axis-aligned legs through centres",
                          gen::triangles(600, [&] { return gen::axis_aligned_triangle(rng); }));
    families.emplace_back("small (3x3 px box)",
                          gen::triangles(3000, [&] { return gen::small_triangle(rng); }));
    families.emplace_back("slivers (incl. zero area)",
                          gen::triangles(800, [&] { return gen::sliver_triangle(rng); }));
    for (auto& [name, triangles] : families) gen::shuffle_winding(rng, triangles);
    for (const auto& [name, triangles] : families)
      scenes.emplace_back(fmt("%s (%zu tris)", name.c_str(), triangles.size()),
                          clip_triangles(triangles));
  }
  // Projective vertices (w in [0.5, 4]): window positions are no longer exact in float, so
  // the rounding of the viewport transform (fused on both sides) decides some snapped
  // positions.
  {
    gen::Rng rng(1003);
    for (gen::Quantize q : {gen::Quantize::None, gen::Quantize::Grid}) {
      std::vector<gen::WindowTriangle> window =
          gen::triangles(400, [&] { return gen::random_triangle(rng, q); });
      gen::shuffle_winding(rng, window);
      std::vector<ClipTriangle> clip;
      for (const gen::WindowTriangle& t : window)
        clip.push_back({clip_from_window(t[0][0], t[0][1], 0.5, rng.range(0.5, 4)),
                        clip_from_window(t[1][0], t[1][1], 0.5, rng.range(0.5, 4)),
                        clip_from_window(t[2][0], t[2][1], 0.5, rng.range(0.5, 4))});
      scenes.emplace_back(std::string("w in [0.5,4], ") +
                              (q == gen::Quantize::None ? "off grid" : "grid") + " (400 tris)",
                          clip);
    }
  }
  // A viewport whose scale is not a power of two (241/2, 229/2): x_c/w * scale + offset
  // rounds, and whether it is fused (as llvmpipe and shadelab compute it) decides some
  // snapped vertices.
  const sl::Viewport odd{3, 5, 241, 229};
  {
    gen::Rng rng(1004);
    for (double w_hi : {1.0, 4.0}) {
      std::vector<ClipTriangle> clip;
      while (clip.size() < 600) {
        ClipTriangle p;
        const double cx = rng.range(odd.x, odd.x + odd.width);
        const double cy = rng.range(odd.y, odd.y + odd.height);
        const double size = std::exp2(rng.range(0, 6.5));
        bool inside = true;
        for (vec4& v : p) {
          const double x = cx + size * rng.range(-1, 1), y = cy + size * rng.range(-1, 1);
          inside =
              inside && x > odd.x && x < odd.x + odd.width && y > odd.y && y < odd.y + odd.height;
          v = clip_from_window(x, y, 0.5, w_hi == 1.0 ? 1.0 : rng.range(0.5, w_hi), odd);
        }
        if (inside) clip.push_back(p);
      }
      scenes.emplace_back(
          fmt("viewport (3,5,241,229), w %s, off grid (600)", w_hi == 1.0 ? "= 1" : "in [0.5,4]"),
          clip, odd);
    }
  }
  // Constructed: a vertical edge whose x snaps, fused and rounded twice, to 256 i + 128
  // (pixel column i's centre, which ties go to) and 256 i + 129: a viewport transform that
  // rounded twice would flip the whole column, so both sides must fuse for it to match.
  {
    CoverageScene scene("constructed: fma decides a snapped x", {}, odd);
    scene.fma_decides = true;
    const float sx = 120.5f, ox = 123.5f;
    gen::Rng rng(1005);
    for (int attempt = 0; attempt < 1 << 24 && scene.triangles.empty(); ++attempt) {
      const float w = rng.coin() ? 1.0f : float(rng.range(0.5, 4.0));
      const float xc = float(rng.range(-0.8, 0.6)) * w;
      const int32_t fused = snap(xc, 1.0f / w, sx, ox, SnapModel::Shadelab);
      const int32_t twice = snap(xc, 1.0f / w, sx, ox, SnapModel::LlvmpipeNoFma);
      if (std::abs(fused - twice) != 1 || (std::min(fused, twice) & 255) != 128) continue;
      const int column = std::min(fused, twice) >> 8;
      auto clip_y = [&](double y) {
        return float((y - (odd.y + odd.height / 2.0)) / (odd.height / 2.0) * w);
      };
      const float xr = float((column + 40.0 - ox) / sx * w);
      scene.triangles = {
          {vec4(xc, clip_y(50), 0, w), vec4(xr, clip_y(100), 0, w), vec4(xc, clip_y(150), 0, w)}};
      scene.note =
          fmt("left edge x_c = %.9g, w = %.9g: fma(x_c * (1/w), 120.5, 123.5) snaps to %d/256, "
              "(x_c * (1/w)) * 120.5 + 123.5 rounded twice to %d/256; column %d's centre is %d/256",
              xc, w, fused, twice, column, column * 256 + 128);
    }
    scenes.push_back(scene);
  }
  // One draw per triangle, to cover the per-draw path too.
  {
    gen::Rng rng(1002);
    std::vector<gen::WindowTriangle> window = gen::triangles(
        150, [&] { return gen::random_triangle(rng, gen::Quantize::PixelCenter, {}, 6.0); });
    gen::shuffle_winding(rng, window);
    CoverageScene scene("pixel centres, one draw per triangle (150)", clip_triangles(window));
    scene.one_draw_per_triangle = true;
    scenes.push_back(scene);
  }
  // Meshes: every pixel inside is hit exactly once.
  struct Mesh {
    double angle, cx, cy;
    gen::Quantize q;
    int n;
    double cell;
  };
  const Mesh meshes[] = {
      {0.0, 128.5, 128.5, gen::Quantize::Grid, 4, 40.0},  // edges through pixel centres
      {std::numbers::pi / 4, 128.5, 128.5, gen::Quantize::Grid, 4, 40.0},  // diagonals too
      {0.3, 128.0, 128.0, gen::Quantize::Grid, 4, 44.0},
      {1.1, 127.3, 129.7, gen::Quantize::None, 4, 44.0},
      {std::numbers::pi / 2, 128.5, 128.5, gen::Quantize::PixelCenter, 8, 24.0},
      {0.0, 128.0, 128.0, gen::Quantize::PixelCorner, 16, 12.0},
      {std::atan2(1.0, 2.0), 128.5, 128.5, gen::Quantize::Grid, 6, 30.0},
  };
  for (const Mesh& m : meshes) {
    CoverageScene scene(fmt("rotated quad grid %dx%d, %.3f rad, %s", m.n, m.n, m.angle,
                            m.q == gen::Quantize::Grid          ? "grid"
                            : m.q == gen::Quantize::None        ? "off-grid"
                            : m.q == gen::Quantize::PixelCenter ? "centres"
                                                                : "corners"),
                        clip_triangles(rotated_quad_grid(m.n, m.cell, m.angle, m.cx, m.cy, m.q)));
    scene.max_expected_hits = 1;
    scenes.push_back(scene);
  }
  return scenes;
}

class Coverage : public Conformance, public ::testing::WithParamInterface<CoverageScene> {
 protected:
  Coverage() : Conformance(Case::Coverage) {}
};

TEST_P(Coverage, MatchesLlvmpipeExactly) {
  const CoverageScene& s = GetParam();
  Scene scene = counting_scene(s.name, s.triangles, s.one_draw_per_triangle);
  scene.viewport = s.viewport;
  const Rendered r = render_both(scene);
  CountRow c = count_row(s.name, r, s.triangles, s.viewport, report_limit_, s.max_expected_hits);
  Row& row = c.row;
  if (c.mismatches || c.over_hits)
    row.violate(fmt("expected an exact match%s: %" PRIu64 " pixels differ, %" PRIu64
                    " hit more often than that",
                    s.max_expected_hits == 1 ? " and every pixel hit at most once" : "",
                    c.mismatches, c.over_hits));
  // The models explain a difference only while they reproduce the images.
  TieStats ties;
  const uint64_t sl_model =
      count_differences(model_counts(s.triangles, SnapModel::Shadelab, &ties, s.viewport), r.sl);
  const uint64_t lp_model = count_differences(lp_model_counts(s.triangles, s.viewport), r.gl);
  const uint64_t lp_no_fma = count_differences(
      model_counts(s.triangles, SnapModel::LlvmpipeNoFma, nullptr, s.viewport), r.gl);
  if (sl_model)
    row.violate(
        fmt("the model of shadelab (fma viewport transform, x_w * 256 snapped, the tie "
            "rule) differs from shadelab on %" PRIu64 " pixels",
            sl_model));
  if (lp_model)
    row.violate(
        fmt("the model of llvmpipe (fma viewport transform, (x_w - 0.5) * 256 snapped, "
            "the tie rule) differs from GL on %" PRIu64 " pixels",
            lp_model));
  if (s.fma_decides && lp_no_fma == 0)
    row.violate(
        "a viewport transform rounded twice would draw the same: the scene no longer "
        "shows that llvmpipe and shadelab both fuse it (" +
        s.note + ")");
  if (!s.note.empty()) row.details.push_back(s.note);
  row.details.push_back("ties exercised: " + ties.summary());
  row.details.push_back(
      fmt("snapped coordinates the fma decides (rounded twice they would differ): %" PRIu64
          " of %zu; rounded twice, %" PRIu64 " pixels would differ from GL",
          snap_differences(s.triangles, SnapModel::Shadelab, SnapModel::LlvmpipeNoFma, s.viewport),
          s.triangles.size() * 6, lp_no_fma));
  check_rows(s.name, {row});
}

INSTANTIATE_TEST_SUITE_P(Scenes, Coverage, ::testing::ValuesIn(coverage_scenes()),
                         [](const auto& p) { return test_name(p.param.name); });

class CoverageExpectations : public Conformance {
 protected:
  CoverageExpectations() : Conformance(Case::Coverage) {}
};

TEST_F(CoverageExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const CoverageScene& s : coverage_scenes()) names.push_back(s.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
