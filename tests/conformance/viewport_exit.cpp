// Case 6: triangles leaving the viewport, out to 10^6 pixels. llvmpipe clips them at the
// viewport in float before snapping, shadelab rasterizes the whole triangle in its guard
// band: the two can differ by a pixel along the clipped edges, which expectations.txt lists
// (guard-band). Each such pixel must be explained: the llvmpipe model with float clipping
// reproduces GL, and every differing pixel is one of a triangle llvmpipe clips, with the
// same snapped vertices and no tie. Nothing may be drawn outside the viewport.
#include <cinttypes>
#include <numbers>
#include <ostream>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

struct ViewportExitScene {
  std::string name;
  std::vector<ClipTriangle> triangles;
  sl::Viewport viewport;
  bool alone;  // also draws its first differing triangle alone, as a minimal reproduction
  friend void PrintTo(const ViewportExitScene& s, std::ostream* os) { *os << s.name; }
};

std::vector<ViewportExitScene> viewport_exit_scenes() {
  struct Sub {
    std::string name;
    sl::Viewport vp;
    double radius, w_lo, w_hi;
    testing::Quantize q;
  };
  const Sub subs[] = {
      {"radius <= 400 px, w = 1, grid", kFullViewport, 400, 1, 1, testing::Quantize::Grid},
      {"radius <= 400 px, w in [0.5,2], off grid", kFullViewport, 400, 0.5, 2,
       testing::Quantize::None},
      {"radius <= 2e4 px, w = 1, grid", kFullViewport, 2e4, 1, 1, testing::Quantize::Grid},
      {"radius <= 1e6 px, w = 1, grid", kFullViewport, 1e6, 1, 1, testing::Quantize::Grid},
      {"viewport (40,24,176,200), radius <= 300",
       {40, 24, 176, 200},
       300,
       1,
       1,
       testing::Quantize::Grid},
  };
  testing::Rng rng(6001);
  std::vector<ViewportExitScene> scenes;
  for (const Sub& sub : subs) {
    // Triangles around a random point of the viewport (angular gaps below pi keep it
    // inside), with vertices up to `radius` away: most cross the viewport's edges.
    std::vector<ClipTriangle> clip;
    while (clip.size() < 120) {
      const double px = sub.vp.x + rng.range(0, sub.vp.width);
      const double py = sub.vp.y + rng.range(0, sub.vp.height);
      const double a0 = rng.range(0, 2 * std::numbers::pi);
      const double a1 = a0 + rng.range(0.5, 3.0);
      const double a2 = a1 + rng.range(0.5, 3.0);
      if (a2 - a0 > 2 * std::numbers::pi - 0.5) continue;
      ClipTriangle p;
      int k = 0;
      for (double a : {a0, a1, a2}) {
        const double r = sub.radius * std::exp2(-rng.range(0, 4));
        const double x = testing::quantize(px + r * std::cos(a), sub.q);
        const double y = testing::quantize(py + r * std::sin(a), sub.q);
        p[k++] = clip_from_window(x, y, 0.5, rng.range(sub.w_lo, sub.w_hi), sub.vp);
      }
      if (rng.coin()) std::swap(p[1], p[2]);
      clip.push_back(p);
    }
    scenes.push_back({sub.name, clip, sub.vp, &sub == &subs[0]});
  }
  return scenes;
}

class ViewportExit : public Conformance, public ::testing::WithParamInterface<ViewportExitScene> {
 protected:
  ViewportExit() : Conformance(Case::ViewportExit) {}

  // The row of `triangles` drawn in `vp`, with its differences explained or not, and the
  // triangle behind its first differing pixel (-1 if none).
  std::pair<Row, int> viewport_row(const std::string& name,
                                   const std::vector<ClipTriangle>& triangles,
                                   const sl::Viewport& vp) {
    Scene scene = counting_scene(name, triangles);
    scene.viewport = vp;
    const Rendered r = render_both(scene);
    CountRow c = count_row(name, r, triangles, vp, report_limit_);
    Row& row = c.row;
    const std::vector<int> clipped = lp_model_counts(triangles, vp);
    const std::vector<int> unclipped = model_counts(triangles, SnapModel::LlvmpipeFma, nullptr, vp);
    uint64_t clipped_off = 0, unclipped_off = 0, outside_vp = 0;
    std::array<uint64_t, 4> by_distance{};  // to the viewport's border (0: its outermost ring)
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const size_t i = size_t(y) * kW + size_t(x);
        const bool in_vp = x >= vp.x && x < vp.x + vp.width && y >= vp.y && y < vp.y + vp.height;
        clipped_off += clipped[i] != r.gl.hits(x, y);
        unclipped_off += (in_vp ? unclipped[i] : 0) != r.gl.hits(x, y);
        if (r.gl.hits(x, y) == r.sl.hits(x, y)) continue;
        const int d =
            std::min({x - vp.x, vp.x + vp.width - 1 - x, y - vp.y, vp.y + vp.height - 1 - y});
        if (d < 0)
          ++outside_vp;
        else
          ++by_distance[size_t(std::min(d, 3))];
      }
    row.measure += fmt("; by distance to the viewport border: 0: %" PRIu64 ", 1: %" PRIu64
                       ", 2: %" PRIu64 ", >=3: %" PRIu64 ", outside: %" PRIu64,
                       by_distance[0], by_distance[1], by_distance[2], by_distance[3], outside_vp);
    row.details.insert(row.details.begin(),
                       fmt("llvmpipe model vs GL: with float x/y clipping %" PRIu64
                           " px, with a guard band instead %" PRIu64 " px",
                           clipped_off, unclipped_off));
    if (outside_vp) row.violate("pixels outside the viewport differ");
    if (clipped_off)
      row.violate(fmt("the llvmpipe model, clipping x/y in float, differs from GL on %" PRIu64
                      " pixels, so it no longer explains the differences",
                      clipped_off));
    row.deviate(DeviationKind::GuardBand, c.llvmpipe_clipped);
    row.deviate(DeviationKind::Coverage, c.mismatches - c.llvmpipe_clipped);
    return {row, c.pixels.empty() ? -1 : differing_triangle(r, c.pixels[0][0], c.pixels[0][1])};
  }
};

TEST_P(ViewportExit, DiffersOnlyAlongEdgesLlvmpipeClips) {
  const ViewportExitScene& s = GetParam();
  const auto [row, t] = viewport_row(s.name, s.triangles, s.viewport);
  std::vector<Row> rows{row};
  if (s.alone && t >= 0) {
    const std::vector<ClipTriangle> one{s.triangles[size_t(t)]};
    Row alone = viewport_row(s.name + ": first differing triangle alone", one, s.viewport).first;
    alone.details.insert(alone.details.begin(),
                         fmt("triangle %d, clip %s %s %s", t, str(one[0][0]).c_str(),
                             str(one[0][1]).c_str(), str(one[0][2]).c_str()));
    rows.push_back(alone);
  }
  check_rows(s.name, rows);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ViewportExit, ::testing::ValuesIn(viewport_exit_scenes()),
                         [](const auto& p) { return test_name(p.param.name); });

class ViewportExitExpectations : public Conformance {
 protected:
  ViewportExitExpectations() : Conformance(Case::ViewportExit) {}
};

TEST_F(ViewportExitExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const ViewportExitScene& s : viewport_exit_scenes()) names.push_back(s.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
