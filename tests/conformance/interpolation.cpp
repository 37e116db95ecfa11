// Case 3: interpolation. Smooth, noperspective and flat varyings, a varying constant over
// each triangle, gl_FragCoord.z and .w and the depth buffer on unclipped triangles with w in
// [0.5, 4] per vertex: coverage must match exactly, flat values bit for bit, and every other
// difference must be what interpolating from snapped vertices (shadelab) instead of
// unsnapped ones (llvmpipe) explains, checked against exact values in double.
#include <ostream>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

struct InterpolationScene {
  Scene scene;
  friend void PrintTo(const InterpolationScene& s, std::ostream* os) { *os << s.scene.name; }
};

// One triangle per cell, so no pixel is drawn twice; attr.w is constant over a triangle and
// repeated in flat.y (flat.z = 1 marks it) to check that constants stay exact.
Scene cells_scene(const std::string& name, testing::Rng& rng, int cells, double w_lo, double w_hi,
                  bool grid_vertices) {
  Scene scene;
  scene.name = name;
  DrawCall draw;
  const double cell = double(kW) / cells;
  int t = 0;
  for (int cy = 0; cy < cells; ++cy)
    for (int cx = 0; cx < cells; ++cx, ++t) {
      const float constant = float(rng.range(-1, 1));
      for (int k = 0; k < 3; ++k) {
        double x = cx * cell + 1 + rng.range(0, cell - 2);
        double y = cy * cell + 1 + rng.range(0, cell - 2);
        if (grid_vertices) {
          x = testing::quantize(x, testing::Quantize::Grid);
          y = testing::quantize(y, testing::Quantize::Grid);
        }
        // w before z, and the attribute's z, y, x: the order the scenes were first drawn in
        // (as GCC evaluates a call's arguments), so that the seed still gives the same scenes.
        const double w = rng.range(w_lo, w_hi);
        const double z = rng.range(0.02, 0.98);
        const float az = float(rng.range(-1, 1)), ay = float(rng.range(-1, 1));
        const float ax = float(rng.range(-1, 1));
        draw.vertices.push_back({clip_from_window(x, y, z, w), vec4(ax, ay, az, constant),
                                 vec4(float(t + 1), constant, 1.0f, 0.0f)});
      }
    }
  scene.draws.push_back(draw);
  return scene;
}

// Perspective projection (90 degree fov, square) of an eye-space point.
vec4 project(double x, double y, double z, double n = 0.5, double f = 10.0) {
  return vec4(float(x), float(y), float((f + n) / (n - f) * z + 2 * f * n / (n - f)), float(-z));
}

std::vector<InterpolationScene> interpolation_scenes() {
  testing::Rng rng(3001);
  std::vector<InterpolationScene> scenes;
  scenes.push_back({cells_scene("cells 8x8, w in [0.5,4]", rng, 8, 0.5, 4.0, false)});
  scenes.push_back({cells_scene("cells 4x4, w in [0.5,4]", rng, 4, 0.5, 4.0, false)});
  scenes.push_back({cells_scene("cells 8x8, w = 1, grid vertices", rng, 8, 1.0, 1.0, true)});
  {  // minimal: one triangle, w = 1, vertices off the 1/256 grid
    Scene s;
    s.name = "minimal: 1 triangle, w = 1, off grid";
    DrawCall d;
    const double xy[3][2] = {{10.3, 10.7}, {100.1, 20.05}, {30.6, 90.9}};
    const vec4 a[3] = {vec4(1, 0, 0, 0.5f), vec4(0, 1, 0, 0.5f), vec4(0, 0, 1, 0.5f)};
    for (int k = 0; k < 3; ++k)
      d.vertices.push_back({clip_from_window(xy[k][0], xy[k][1], 0.25 + 0.25 * k, 1.0), a[k],
                            vec4(1.0f, 0.5f, 1.0f, 0.0f)});
    s.draws.push_back(d);
    scenes.push_back({s});
  }
  {  // piglit-like: one triangle spanning eye z from -1 to -3
    Scene s;
    s.name = "one big triangle, eye z -1..-3";
    DrawCall d;
    const vec4 p[3] = {project(-0.9, -0.9, -1.0), project(2.5, -2.0, -3.0),
                       project(0.2, 1.8, -2.0)};
    const vec4 a[3] = {vec4(1, 0, 0, 0.25f), vec4(0, 1, 0, 0.25f), vec4(0, 0, 1, 0.25f)};
    for (int k = 0; k < 3; ++k) d.vertices.push_back({p[k], a[k], vec4(1.0f, 0.25f, 1.0f, 0.0f)});
    s.draws.push_back(d);
    scenes.push_back({s});
  }
  return scenes;
}

class Interpolation : public Conformance, public ::testing::WithParamInterface<InterpolationScene> {
 protected:
  Interpolation() : Conformance(Case::Interpolation) {}
};

TEST_P(Interpolation, DiffersOnlyAsSnappingExplains) {
  const Scene& scene = GetParam().scene;
  const Rendered r = render_both(scene);
  std::vector<Row> rows{coverage_row(scene.name, r, 0, report_limit_)};
  for (const Row& row : value_rows(scene.name, r, scene, true)) rows.push_back(row);
  check_rows(scene.name, rows);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Interpolation, ::testing::ValuesIn(interpolation_scenes()),
                         [](const auto& p) { return test_name(p.param.scene.name); });

class InterpolationExpectations : public Conformance {
 protected:
  InterpolationExpectations() : Conformance(Case::Interpolation) {}
};

TEST_F(InterpolationExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const InterpolationScene& s : interpolation_scenes()) names.push_back(s.scene.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
