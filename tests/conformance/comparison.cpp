#include "comparison.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstring>

namespace shadelab::conformance {

int differing_triangle(const Rendered& r, int x, int y) {
  const int g = r.gl.hits(x, y), s = r.sl.hits(x, y);
  const double gs = r.gl.at(2, x, y).x, ss = r.sl.at(2, x, y).x;
  if (g - s == 1) return int(std::lround(gs - ss)) - 1;
  if (s - g == 1) return int(std::lround(ss - gs)) - 1;
  return -1;
}

uint64_t count_differences(const std::vector<int>& model, const Image& image) {
  uint64_t differ = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) differ += model[size_t(y) * kW + size_t(x)] != image.hits(x, y);
  return differ;
}

CountRow count_row(const std::string& name, const Rendered& r,
                   const std::vector<ClipTriangle>& triangles, const sl::Viewport& vp,
                   size_t report_limit, int max_expected_hits) {
  CountRow c;
  uint64_t gl_only = 0, sl_only = 0, gl_over = 0, sl_over = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int g = r.gl.hits(x, y), s = r.sl.hits(x, y);
      gl_over += g > max_expected_hits;
      sl_over += s > max_expected_hits;
      if (g == s) continue;
      ++(g > s ? gl_only : sl_only);
      c.pixels.push_back({x, y});
    }
  c.mismatches = c.pixels.size();
  c.over_hits = gl_over + sl_over;
  Row& row = c.row;
  row.name = name;
  row.compared = uint64_t(kW) * kH;
  row.measure = fmt("GL-only %" PRIu64 ", SL-only %" PRIu64, gl_only, sl_only);
  if (max_expected_hits < std::numeric_limits<int>::max())
    row.measure +=
        fmt(", >%d hits: GL %" PRIu64 " SL %" PRIu64, max_expected_hits, gl_over, sl_over);
  std::map<std::string, uint64_t> classes;
  for (const auto& [x, y] : c.pixels) {
    std::string line =
        fmt("pixel (%d,%d): hits GL %d SL %d", x, y, r.gl.hits(x, y), r.sl.hits(x, y));
    std::string cls = "several triangles differ";
    const int t = differing_triangle(r, x, y);
    if (t >= 0 && t < int(triangles.size())) {
      const ClipTriangle& tri = triangles[size_t(t)];
      const FixedTriangle fs = fix_triangle(tri, SnapModel::Shadelab, vp);
      const FixedTriangle fl = fix_triangle(tri, SnapModel::LlvmpipeFma, vp);
      const EdgeEval es = evaluate(fs, x, y);
      line += fmt("; triangle %d clip %s %s %s; shadelab fixed %s %s", t, str(tri[0]).c_str(),
                  str(tri[1]).c_str(), str(tri[2]).c_str(), describe_fixed(fs).c_str(),
                  describe_edges(es).c_str());
      if (fs.x != fl.x || fs.y != fl.y) {
        const EdgeEval el = evaluate(fl, x, y);
        line += fmt("; llvmpipe snaps to %s %s -> %s", describe_fixed(fl).c_str(),
                    describe_edges(el).c_str(), el.covered ? "covered" : "not covered");
        cls = "vertex snapping differs (llvmpipe rounds (x_w - 0.5) * 256)";
      } else {
        int zeros = 0, which = -1;
        for (int i = 0; i < 3; ++i)
          if (es.e[i] == 0) ++zeros, which = i;
        if (zeros == 1) {
          cls = std::string("tie on ") + kEdgeClassName[es.cls[which]] + " edge";
        } else if (zeros >= 2) {
          cls = "tie on a vertex";
        } else {
          // Not a tie: the pixel centre's distance to the nearest (snapped) edge, and whether
          // llvmpipe had to clip the triangle at the viewport (-w <= x, y <= w).
          double nearest = 1e30;
          for (int i = 0; i < 3; ++i) {
            const int s0 = (i + 1) % 3, e0 = (i + 2) % 3;
            const double len = std::hypot(double(fs.x[e0] - fs.x[s0]), double(fs.y[e0] - fs.y[s0]));
            nearest = std::min(nearest, std::fabs(double(es.e[i])) / len / 256.0);
          }
          bool needs_clip = false;
          for (const vec4& v : tri)
            needs_clip = needs_clip || std::fabs(v.x) > v.w || std::fabs(v.y) > v.w;
          line += fmt("; nearest edge %.2g px from the centre", nearest);
          c.llvmpipe_clipped += needs_clip;
          cls = needs_clip ? "same snapped vertices, no tie, triangle clipped at x/y by llvmpipe"
                           : "same snapped vertices, no tie, triangle not clipped";
        }
      }
      cls += r.gl.hits(x, y) > r.sl.hits(x, y) ? " (GL covers)" : " (SL covers)";
    }
    ++classes[cls];
    if (row.details.size() < report_limit) row.details.push_back(line + " => " + cls);
  }
  for (const auto& [cls, n] : classes)
    row.details.push_back(fmt("differing pixels: %s: %" PRIu64, cls.c_str(), n));
  return c;
}

bool same_primitive(const Rendered& r, int x, int y) {
  return r.gl.covered(x, y) && r.sl.covered(x, y) && r.gl.primitive(x, y) == r.sl.primitive(x, y);
}

Row coverage_row(const std::string& name, const Rendered& r, uint64_t allowed,
                 size_t report_limit) {
  Row row;
  row.name = name + ": coverage";
  uint64_t gl_only = 0, sl_only = 0, primitive_differs = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      ++row.compared;
      const bool g = r.gl.covered(x, y), s = r.sl.covered(x, y);
      std::string what;
      if (g && !s)
        ++gl_only, what = fmt("GL covers (primitive %d), SL does not", r.gl.primitive(x, y));
      else if (s && !g)
        ++sl_only, what = fmt("SL covers (primitive %d), GL does not", r.sl.primitive(x, y));
      else if (g && s && r.gl.primitive(x, y) != r.sl.primitive(x, y))
        ++primitive_differs,
            what = fmt("primitive GL %d SL %d", r.gl.primitive(x, y), r.sl.primitive(x, y));
      if (!what.empty() && row.details.size() < report_limit)
        row.details.push_back(fmt("pixel (%d,%d): ", x, y) + what);
    }
  const uint64_t mismatches = gl_only + sl_only + primitive_differs;
  row.measure = fmt("GL-only %" PRIu64 ", SL-only %" PRIu64 ", other primitive %" PRIu64, gl_only,
                    sl_only, primitive_differs);
  if (mismatches > allowed)
    row.violate(allowed == 0 ? fmt("expected an exact match, %" PRIu64 " pixels differ", mismatches)
                             : fmt("%" PRIu64 " pixels differ, more than the %" PRIu64 " allowed",
                                   mismatches, allowed));
  if (allowed > 0) row.deviate(DeviationKind::Coverage, mismatches);
  return row;
}

namespace {

// One quantity's GL - SL differences against their bounds, and GL against the llvmpipe
// model.
struct ValueStats {
  uint64_t compared = 0, unexplained = 0, differing = 0;
  double max_diff = 0.0, max_gl_vs_model = 0.0, max_gl_vs_exact = 0.0, max_sl_vs_exact = 0.0;
  uint64_t model_bit_exact = 0, model_compared = 0;
  uint64_t gl_nan = 0;  // GL NaN where shadelab is finite (llvmpipe's clipper divides 0 by 0)
  std::string worst, worst_unexplained, first_gl_nan, first_model_difference;
  void add(double gl, double sl, double bound, const std::string& where) {
    ++compared;
    if (std::isnan(gl) && !std::isnan(sl)) {
      if (gl_nan++ == 0) first_gl_nan = where;
      return;
    }
    const double diff = std::fabs(gl - sl);
    differing += diff > 0;
    if (!(diff <= bound)) {
      if (unexplained++ == 0)
        worst_unexplained = where + fmt(" |diff| %.3g > bound %.3g", diff, bound);
    }
    if (!(diff <= max_diff)) {
      max_diff = diff;
      worst = where + fmt(" (bound %.3g)", bound);
    }
  }
  void model(double gl, double lp, const std::string& where) {
    ++model_compared;
    if (gl == lp || (std::isnan(gl) && std::isnan(lp))) {
      ++model_bit_exact;
    } else {
      if (max_gl_vs_model == 0) first_model_difference = where + fmt(" model %.9g", lp);
      max_gl_vs_model = std::max(max_gl_vs_model, std::fabs(gl - lp));
    }
  }
};

}  // namespace

std::vector<Row> value_rows(const std::string& name, const Rendered& r, const Scene& scene,
                            bool unclipped) {
  enum { kSmooth, kNoper, kDepth, kFragZ, kInvW, kQuantities };
  constexpr std::array<const char*, kQuantities> names = {
      "smooth xyz", "noperspective xyz", "depth buffer", "gl_FragCoord.z", "gl_FragCoord.w"};
  std::array<ValueStats, kQuantities> stats;
  uint64_t flat_compared = 0, flat_mismatch = 0;
  std::string flat_example;
  uint64_t const_compared = 0, gl_smooth_const = 0, gl_noper_const = 0, sl_smooth_const = 0,
           sl_noper_const = 0;
  double gl_const_max = 0;
  uint64_t gl_fragz_vs_depth = 0, sl_fragz_vs_depth = 0;
  const DrawCall& draw = scene.draws.front();
  const sl::Viewport& vp = scene.viewport;
  constexpr double kUlp = 0x1.0p-24;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (!same_primitive(r, x, y)) continue;
      const int prim = r.gl.primitive(x, y);
      const TriangleVertices tv{&draw.vertices[size_t(3 * prim)],
                                &draw.vertices[size_t(3 * prim + 1)],
                                &draw.vertices[size_t(3 * prim + 2)]};
      const Exact eu = exact_at(tv, x, y, vp, false);
      const Exact es = unclipped ? exact_at(tv, x, y, vp, true) : eu;
      const std::vector<LpTriangle> pieces = lp_pipeline(tv, draw.provoking, vp);
      const LpTriangle* covering = lp_covering(pieces, x, y);
      const LpTriangle lp = covering ? *covering : LpTriangle{};
      // Gradient (per pixel) of the exact values, for the clipped bound.
      const std::array<Exact, 2> ex{exact_at(tv, x + 1, y, vp, false),
                                    exact_at(tv, x, y + 1, vp, false)};
      const std::string where = fmt("(%d,%d) prim %d", x, y, prim);
      const vec4 gs = r.gl.at(0, x, y), ss = r.sl.at(0, x, y);
      const vec4 gn = r.gl.at(1, x, y), sn = r.sl.at(1, x, y);
      const vec4 gf = r.gl.at(2, x, y), sf = r.sl.at(2, x, y);
      const vec4 gm = r.gl.at(3, x, y), sm = r.sl.at(3, x, y);
      auto bound = [&](double exact_u, double exact_s, double dx, double dy, double lp_magnitude,
                       double scale) {
        const double sl_error = 1e-6 * scale;
        if (unclipped)
          return 2.0 * std::fabs(exact_u - exact_s) + 4.0 * kUlp * lp_magnitude + sl_error + 1e-9;
        return 3.0 * std::hypot(dx, dy) / 256.0 + 1e-5 * scale + 1e-9;
      };
      for (int k = 0; k < 3; ++k) {
        double vmax = 0;
        for (int i = 0; i < 3; ++i) vmax = std::max(vmax, double(std::fabs(tv[i]->attr[k])));
        // smooth: relative errors of the a/w and 1/w planes
        double lp_s = 0, lp_n = 0;
        if (lp.valid) {
          const double aw = std::fabs(lp.smooth[k].at(x, y)), w = std::fabs(lp.inv_w.at(x, y));
          lp_s = (lp.smooth[k].magnitude(x, y) / std::max(aw, 1e-30) +
                  lp.inv_w.magnitude(x, y) / std::max(w, 1e-30) + 2) *
                 std::fabs(gs[k]);
          lp_n = lp.noperspective[k].magnitude(x, y);
          stats[kSmooth].model(gs[k], lp.smooth_at(k, x, y),
                               where + fmt(".%c GL %.9g", "xyz"[k], gs[k]));
          stats[kNoper].model(gn[k], lp.noperspective[k].at(x, y),
                              where + fmt(".%c GL %.9g", "xyz"[k], gn[k]));
        }
        stats[kSmooth].add(
            gs[k], ss[k],
            bound(eu.smooth[k], es.smooth[k], ex[0].smooth[k] - eu.smooth[k],
                  ex[1].smooth[k] - eu.smooth[k], lp_s, vmax),
            where + fmt(".%c GL %.9g SL %.9g exact %.9g", "xyz"[k], gs[k], ss[k], eu.smooth[k]));
        if (eu.noperspective_valid)
          stats[kNoper].add(gn[k], sn[k],
                            bound(eu.noperspective[k], es.noperspective[k],
                                  ex[0].noperspective[k] - eu.noperspective[k],
                                  ex[1].noperspective[k] - eu.noperspective[k], lp_n, vmax),
                            where + fmt(".%c GL %.9g SL %.9g exact %.9g", "xyz"[k], gn[k], sn[k],
                                        eu.noperspective[k]));
        else if (covering)  // a vertex with w < 0: no exact reference; the gradient from
                            // llvmpipe's plane
          stats[kNoper].add(gn[k], sn[k],
                            bound(0, 0, covering->noperspective[k].dadx,
                                  covering->noperspective[k].dady, 0, vmax),
                            where + fmt(".%c GL %.9g SL %.9g", "xyz"[k], gn[k], sn[k]));
        stats[kSmooth].max_gl_vs_exact =
            std::max(stats[kSmooth].max_gl_vs_exact, std::fabs(gs[k] - eu.smooth[k]));
        stats[kSmooth].max_sl_vs_exact =
            std::max(stats[kSmooth].max_sl_vs_exact, std::fabs(ss[k] - es.smooth[k]));
        if (eu.noperspective_valid) {
          stats[kNoper].max_gl_vs_exact =
              std::max(stats[kNoper].max_gl_vs_exact, std::fabs(gn[k] - eu.noperspective[k]));
          stats[kNoper].max_sl_vs_exact =
              std::max(stats[kNoper].max_sl_vs_exact, std::fabs(sn[k] - es.noperspective[k]));
        }
      }
      const double z_bound = bound(eu.z, es.z, ex[0].z - eu.z, ex[1].z - eu.z,
                                   lp.valid ? lp.z.magnitude(x, y) : 0, 1.0);
      stats[kDepth].add(r.gl.depth_at(x, y), r.sl.depth_at(x, y), z_bound,
                        where + fmt(" GL %.9g SL %.9g exact %.9g", r.gl.depth_at(x, y),
                                    r.sl.depth_at(x, y), eu.z));
      stats[kFragZ].add(gm.x, sm.x, z_bound,
                        where + fmt(" GL %.9g SL %.9g exact %.9g", gm.x, sm.x, eu.z));
      const double w_bound =
          bound(eu.inv_w, es.inv_w, ex[0].inv_w - eu.inv_w, ex[1].inv_w - eu.inv_w,
                lp.valid ? lp.inv_w.magnitude(x, y) : 0, std::fabs(eu.inv_w));
      stats[kInvW].add(gm.y, sm.y, w_bound,
                       where + fmt(" GL %.9g SL %.9g exact %.9g", gm.y, sm.y, eu.inv_w));
      for (int q : {kDepth, kFragZ}) {
        stats[q].max_gl_vs_exact = std::max(
            stats[q].max_gl_vs_exact, std::fabs((q == kDepth ? r.gl.depth_at(x, y) : gm.x) - eu.z));
        stats[q].max_sl_vs_exact = std::max(
            stats[q].max_sl_vs_exact, std::fabs((q == kDepth ? r.sl.depth_at(x, y) : sm.x) - es.z));
      }
      stats[kInvW].max_gl_vs_exact =
          std::max(stats[kInvW].max_gl_vs_exact, std::fabs(gm.y - eu.inv_w));
      stats[kInvW].max_sl_vs_exact =
          std::max(stats[kInvW].max_sl_vs_exact, std::fabs(sm.y - es.inv_w));
      if (lp.valid) {
        const float lz = std::clamp(lp.z.at(x, y), 0.0f, 1.0f);
        stats[kDepth].model(r.gl.depth_at(x, y), lz, where + fmt(" GL %.9g", r.gl.depth_at(x, y)));
        stats[kFragZ].model(gm.x, lp.z.at(x, y), where + fmt(" GL %.9g", gm.x));
        stats[kInvW].model(gm.y, lp.inv_w.at(x, y), where + fmt(" GL %.9g", gm.y));
      }
      ++flat_compared;
      if (std::memcmp(&gf, &sf, sizeof gf) != 0 && flat_mismatch++ == 0)
        flat_example = where + " GL " + str(gf) + " SL " + str(sf);
      // attr.w is constant over each triangle and repeated in flat.y (flat.z = 1 marks it).
      if (gf.z == 1.0f) {
        ++const_compared;
        gl_smooth_const += gs.w != gf.y;
        gl_noper_const += gn.w != gf.y;
        sl_smooth_const += ss.w != sf.y;
        sl_noper_const += sn.w != sf.y;
        gl_const_max = std::max(
            {gl_const_max, double(std::fabs(gs.w - gf.y)), double(std::fabs(gn.w - gf.y))});
      }
      if (gm.x != r.gl.depth_at(x, y)) ++gl_fragz_vs_depth;
      if (sm.x != r.sl.depth_at(x, y)) ++sl_fragz_vs_depth;
    }
  std::vector<Row> rows;
  for (int q = 0; q < kQuantities; ++q) {
    const ValueStats& v = stats[q];
    Row row;
    row.name = name + ": " + names[q];
    row.compared = v.compared;
    row.measure = fmt("max |GL-SL| %.3g; |GL-exact| %.3g, |SL-exact%s| %.3g", v.max_diff,
                      v.max_gl_vs_exact, unclipped ? "(snapped)" : "", v.max_sl_vs_exact);
    if (v.model_compared)
      row.measure +=
          fmt("; llvmpipe model = GL bit for bit %.1f%% (max |diff| %.3g)",
              100.0 * double(v.model_bit_exact) / double(v.model_compared), v.max_gl_vs_model);
    if (v.unexplained)
      row.violate(fmt("%" PRIu64 " values differ by more than %s, first %s", v.unexplained,
                      unclipped ? "snapping and float error explain"
                                : "3 |gradient| / 256 + 1e-5 (half a snapping step)",
                      v.worst_unexplained.c_str()));
    if (v.model_bit_exact != v.model_compared)
      row.violate(fmt("the llvmpipe model differs from GL on %" PRIu64
                      " values (first %s), so it no longer explains the differences",
                      v.model_compared - v.model_bit_exact, v.first_model_difference.c_str()));
    row.deviate(DeviationKind::SnappedInterpolation, v.differing);
    row.deviate(DeviationKind::ClipperNan, v.gl_nan);
    if (v.gl_nan)
      row.details.push_back(
          fmt("GL NaN where SL is finite: %" PRIu64 " values, first at %s (draw_pipe_clip.c's "
              "noperspective t: 0/0 on an edge vertical on screen whose clip x differs)",
              v.gl_nan, v.first_gl_nan.c_str()));
    if (v.max_diff > 0) row.details.push_back("largest |GL-SL| at " + v.worst);
    rows.push_back(row);
  }
  if (gl_fragz_vs_depth || sl_fragz_vs_depth)
    rows.back().details.push_back(fmt("gl_FragCoord.z != stored depth: GL %" PRIu64
                                      " px, SL %" PRIu64 " px",
                                      gl_fragz_vs_depth, sl_fragz_vs_depth));
  Row flat;
  flat.name = name + ": flat (bitwise)";
  flat.compared = flat_compared;
  if (flat_mismatch)
    flat.violate(fmt("expected bit for bit, %" PRIu64 " pixels differ, first %s", flat_mismatch,
                     flat_example.c_str()));
  rows.push_back(flat);
  if (const_compared) {
    Row row;
    row.name = name + ": constant varying == constant";
    row.compared = const_compared;
    row.measure =
        fmt("inexact px: GL smooth %" PRIu64 ", noperspective %" PRIu64
            " (max |err| %.3g); SL smooth %" PRIu64 ", noperspective %" PRIu64,
            gl_smooth_const, gl_noper_const, gl_const_max, sl_smooth_const, sl_noper_const);
    if (sl_smooth_const + sl_noper_const)
      row.violate("a varying equal at the three vertices is not exactly that value in shadelab");
    row.deviate(DeviationKind::ExactConstant, gl_smooth_const + gl_noper_const);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace shadelab::conformance
