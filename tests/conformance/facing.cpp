// Case 4: facing and culling. A list of triangles of both windings with w in [0.5, 3] and a
// strip (whose odd triangles wind the other way), for every glFrontFace x glCullFace:
// coverage must match exactly, and gl_FrontFacing too, which must also be what the
// window-space signed area says.
#include <cinttypes>
#include <ostream>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

struct FacingScene {
  Scene scene;  // the list, then the strip (above y = 224)
  friend void PrintTo(const FacingScene& s, std::ostream* os) { *os << s.scene.name; }
};

std::vector<FacingScene> facing_scenes() {
  testing::Rng rng(4001);
  DrawCall list;
  for (int cy = 0; cy < 7; ++cy)
    for (int cx = 0; cx < 8; ++cx) {
      ClipTriangle p;
      for (vec4& v : p) {
        // w, y, x: the order the scenes were first drawn in (as GCC evaluates a call's
        // arguments), so that the seed still gives the same scenes.
        const double w = rng.range(0.5, 3);
        const double y = cy * 32 + 1 + rng.range(0, 30);
        const double x = cx * 32 + 1 + rng.range(0, 30);
        v = clip_from_window(x, y, 0.5, w);
      }
      if (rng.coin()) std::swap(p[1], p[2]);
      for (const vec4& v : p) list.vertices.push_back({v, vec4(0.0f), vec4(0.0f)});
    }
  DrawCall strip;
  strip.topology = sl::Topology::TriangleStrip;
  for (int k = 0; k <= 12; ++k) {
    strip.vertices.push_back(
        {clip_from_window(4 + k * 20 + rng.range(-2, 2), 228, 0.5, 1.0), vec4(0.0f), vec4(0.0f)});
    strip.vertices.push_back(
        {clip_from_window(14 + k * 20, 252, 0.5, 1.0), vec4(0.0f), vec4(0.0f)});
  }
  std::vector<FacingScene> scenes;
  for (sl::FrontFace ff : {sl::FrontFace::CounterClockwise, sl::FrontFace::Clockwise})
    for (sl::CullMode cull : {sl::CullMode::None, sl::CullMode::Back, sl::CullMode::Front,
                              sl::CullMode::FrontAndBack}) {
      FacingScene s;
      const char* cull_name = cull == sl::CullMode::None    ? "none"
                              : cull == sl::CullMode::Back  ? "back"
                              : cull == sl::CullMode::Front ? "front"
                                                            : "front+back";
      s.scene.name =
          fmt("front %s, cull %s", ff == sl::FrontFace::CounterClockwise ? "CCW" : "CW", cull_name);
      // Each draw's primitive ids restart at 0: the strip is drawn second and told apart by y.
      for (DrawCall d : {list, strip}) {
        d.front_face = ff;
        d.cull = cull;
        s.scene.draws.push_back(d);
      }
      scenes.push_back(s);
    }
  return scenes;
}

class Facing : public Conformance, public ::testing::WithParamInterface<FacingScene> {
 protected:
  Facing() : Conformance(Case::Facing) {}
};

TEST_P(Facing, CullingAndFrontFacingMatchExactly) {
  const Scene& scene = GetParam().scene;
  const DrawCall& list = scene.draws[0];
  const DrawCall& strip = scene.draws[1];
  const Rendered r = render_both(scene);
  Row row;
  row.name = scene.name + ": gl_FrontFacing";
  uint64_t mismatches = 0, gl_wrong = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (r.gl.covered(x, y)) {
        // Facing by the rule: window-space signed area (> 0: CCW) against glFrontFace.
        const int prim = r.gl.primitive(x, y);
        const bool in_strip = y >= 224;
        ClipTriangle p;
        for (int k = 0; k < 3; ++k)
          p[k] = in_strip ? strip.vertices[size_t(prim + k)].pos
                          : list.vertices[size_t(3 * prim + k)].pos;
        const bool odd = in_strip && prim % 2 == 1;
        const bool ccw = fix_triangle(p, SnapModel::Shadelab).ccw != odd;
        gl_wrong +=
            (ccw == (list.front_face == sl::FrontFace::CounterClockwise)) != r.gl.front(x, y);
      }
      if (!same_primitive(r, x, y)) continue;
      ++row.compared;
      if (r.gl.front(x, y) != r.sl.front(x, y) && mismatches++ < report_limit_)
        row.details.push_back(fmt("pixel (%d,%d) primitive %d: GL %d SL %d", x, y,
                                  r.gl.primitive(x, y), r.gl.front(x, y), r.sl.front(x, y)));
    }
  row.measure = fmt("GL pixels whose facing contradicts the signed-area rule: %" PRIu64, gl_wrong);
  if (mismatches)
    row.violate(fmt("gl_FrontFacing differs from GL's on %" PRIu64 " pixels", mismatches));
  if (gl_wrong)
    row.violate("GL's gl_FrontFacing contradicts the signed-area rule: the rule is wrong");
  check_rows(scene.name, {coverage_row(scene.name, r, 0, report_limit_), row});
}

INSTANTIATE_TEST_SUITE_P(Scenes, Facing, ::testing::ValuesIn(facing_scenes()),
                         [](const auto& p) { return test_name(p.param.scene.name); });

class FacingExpectations : public Conformance {
 protected:
  FacingExpectations() : Conformance(Case::Facing) {}
};

TEST_F(FacingExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const FacingScene& s : facing_scenes()) names.push_back(s.scene.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
