// Case 5: near- and far-plane clipping, with vertices behind the eye too, both provoking
// conventions. Each triangle is built so that it and its clipped polygon project inside a
// cell of their own: no x/y clipping, no overlap. Coverage must match but for at most one
// pixel in 2000 covered (both clip in float, differently); flat values bit for bit; the
// other values within half a snapping step of the exact ones' gradient.
#include <cmath>
#include <ostream>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

struct ClippingScene {
  Scene scene;
  friend void PrintTo(const ClippingScene& s, std::ostream* os) { *os << s.scene.name; }
};

// An attribute (x, y, z random, w the triangle's constant) drawn z, y, x: the order the
// scenes were first drawn in (as GCC evaluates a call's arguments), so that the seeds still
// give the same scenes.
vec4 random_attribute(testing::Rng& rng, float constant) {
  const float z = float(rng.range(-1, 1)), y = float(rng.range(-1, 1));
  const float x = float(rng.range(-1, 1));
  return vec4(x, y, z, constant);
}

// Triangles are built from NDC (s, t) inside a cell times w, so every point of the triangle,
// and of the clipped polygon, projects inside the cell.
Scene clipped_cells_scene(const std::string& name, testing::Rng& rng, int cells, bool near,
                          bool far, sl::ProvokingVertex pv) {
  Scene scene;
  scene.name = name;
  DrawCall draw;
  draw.provoking = pv;
  const double cell = 2.0 / cells;
  int t = 0;
  for (int cy = 0; cy < cells; ++cy)
    for (int cx = 0; cx < cells; ++cx, ++t) {
      const float constant = float(rng.range(-1, 1));
      std::array<double, 3> u;
      // At least one vertex outside each requested plane and one inside both.
      const int out_near = near ? rng.irange(0, 2) : -1;
      int out_far = far ? rng.irange(0, 2) : -1;
      if (near && far && out_far == out_near) out_far = (out_near + 1) % 3;
      for (int k = 0; k < 3; ++k) {
        if (k == out_near)
          u[k] = rng.range(-3.0, -1.05);
        else if (k == out_far)
          u[k] = rng.range(1.05, 3.0);
        else
          u[k] = rng.range(-0.95, 0.95);
      }
      if (near && !far && rng.coin(0.4)) u[(out_near + 1) % 3] = rng.range(-3.0, -1.05);  // two out
      for (int k = 0; k < 3; ++k) {
        const double s = -1 + cx * cell + cell * rng.range(0.04, 0.96);
        const double tt = -1 + cy * cell + cell * rng.range(0.04, 0.96);
        const double w = rng.range(0.2, 4.0);
        const vec4 pos(float(s * w), float(tt * w), float(u[k] * w), float(w));
        draw.vertices.push_back({pos, random_attribute(rng, constant),
                                 vec4(float(3 * t + k + 1), constant, 1.0f, 0.0f)});
      }
      if (rng.coin())
        std::swap(draw.vertices[draw.vertices.size() - 1], draw.vertices[draw.vertices.size() - 2]);
    }
  scene.draws.push_back(draw);
  return scene;
}

// Triangles with a vertex behind the eye (w < 0) from a perspective projection, kept only
// when their near-clipped polygon projects inside its cell (checked in double).
Scene behind_eye_scene(testing::Rng& rng, sl::ProvokingVertex pv) {
  Scene scene;
  scene.name = std::string("vertex behind the eye (w < 0) ") +
               (pv == sl::ProvokingVertex::First ? "FIRST" : "LAST");
  DrawCall draw;
  draw.provoking = pv;
  const int cells = 4;
  const double cell = 2.0 / cells;
  const double n = 0.5, f = 10.0;
  int t = 0;
  for (int cy = 0; cy < cells; ++cy)
    for (int cx = 0; cx < cells; ++cx) {
      const double lo_s = -1 + cx * cell + 0.02, hi_s = -1 + (cx + 1) * cell - 0.02;
      const double lo_t = -1 + cy * cell + 0.02, hi_t = -1 + (cy + 1) * cell - 0.02;
      for (int attempt = 0; attempt < 20000; ++attempt) {
        std::array<std::array<double, 4>, 3> clip;
        const int behind = rng.irange(0, 2);
        for (int k = 0; k < 3; ++k) {
          const double z = k == behind ? rng.range(0.1, 2.0) : -rng.range(0.6, 6.0);
          const double depth = std::fabs(z);
          const double x = (k == behind ? rng.range(-0.5, 0.5) : rng.range(lo_s, hi_s)) * depth;
          const double y = (k == behind ? rng.range(-0.5, 0.5) : rng.range(lo_t, hi_t)) * depth;
          clip[k] = {x, y, (f + n) / (n - f) * z + 2 * f * n / (n - f), -z};
        }
        // Clip against z >= -w in double and check the polygon's NDC.
        std::vector<std::array<double, 4>> poly;
        for (int k = 0; k < 3; ++k) {
          const auto& a = clip[k];
          const auto& b = clip[(k + 1) % 3];
          const double da = a[2] + a[3], db = b[2] + b[3];
          if (da >= 0) poly.push_back(a);
          if ((da >= 0) != (db >= 0)) {
            const double s = da / (da - db);
            std::array<double, 4> p;
            for (int c = 0; c < 4; ++c) p[c] = a[c] + s * (b[c] - a[c]);
            poly.push_back(p);
          }
        }
        bool ok = poly.size() >= 3;
        for (const auto& p : poly)
          ok = ok && p[3] > 1e-3 && p[0] / p[3] > lo_s && p[0] / p[3] < hi_s &&
               p[1] / p[3] > lo_t && p[1] / p[3] < hi_t;
        if (!ok) continue;
        const float constant = float(rng.range(-1, 1));
        for (int k = 0; k < 3; ++k)
          draw.vertices.push_back(
              {vec4(float(clip[k][0]), float(clip[k][1]), float(clip[k][2]), float(clip[k][3])),
               random_attribute(rng, constant), vec4(float(3 * t + k + 1), constant, 1.0f, 0.0f)});
        ++t;
        break;
      }
    }
  scene.draws.push_back(draw);
  return scene;
}

std::vector<ClippingScene> clipping_scenes() {
  testing::Rng rng(5001);
  std::vector<ClippingScene> scenes;
  for (sl::ProvokingVertex pv : {sl::ProvokingVertex::Last, sl::ProvokingVertex::First}) {
    const char* pvn = pv == sl::ProvokingVertex::First ? "FIRST" : "LAST";
    scenes.push_back({clipped_cells_scene(fmt("near plane 6x6 %s", pvn), rng, 6, true, false, pv)});
    scenes.push_back({clipped_cells_scene(fmt("far plane 6x6 %s", pvn), rng, 6, false, true, pv)});
    scenes.push_back({clipped_cells_scene(fmt("near+far 5x5 %s", pvn), rng, 5, true, true, pv)});
    scenes.push_back({behind_eye_scene(rng, pv)});
  }
  {  // An edge vertical on screen (x/w = 0.3 at both ends) whose clip x differs, cut by the
     // near plane: draw_pipe_clip.c recomputes the noperspective t on clip x, 0/0 there.
    Scene s;
    s.name = "vertical edge cut by near plane";
    DrawCall d;
    const vec4 p[3] = {vec4(0.3f, -0.4f, 0.0f, 1.0f), vec4(0.6f, 0.8f, -3.0f, 2.0f),
                       vec4(-0.45f, 0.0f, 0.0f, 1.5f)};
    const vec4 a[3] = {vec4(1, 0, 0, 0.5f), vec4(0, 1, 0, 0.5f), vec4(0, 0, 1, 0.5f)};
    for (int k = 0; k < 3; ++k) d.vertices.push_back({p[k], a[k], vec4(1.0f, 0.5f, 1.0f, 0.0f)});
    s.draws.push_back(d);
    scenes.push_back({s});
  }
  return scenes;
}

class Clipping : public Conformance, public ::testing::WithParamInterface<ClippingScene> {
 protected:
  Clipping() : Conformance(Case::Clipping) {}
};

TEST_P(Clipping, DiffersOnlyWithinHalfASnappingStep) {
  const Scene& scene = GetParam().scene;
  const Rendered r = render_both(scene);
  uint64_t covered = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) covered += r.gl.covered(x, y);
  std::vector<Row> rows{coverage_row(scene.name, r, covered / 2000, report_limit_)};
  for (const Row& row : value_rows(scene.name, r, scene, false)) rows.push_back(row);
  check_rows(scene.name, rows);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Clipping, ::testing::ValuesIn(clipping_scenes()),
                         [](const auto& p) { return test_name(p.param.scene.name); });

class ClippingExpectations : public Conformance {
 protected:
  ClippingExpectations() : Conformance(Case::Clipping) {}
};

TEST_F(ClippingExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const ClippingScene& s : clipping_scenes()) names.push_back(s.scene.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
