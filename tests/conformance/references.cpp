#include "references.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>

namespace shadelab::conformance {

int32_t snap(float clip, float inv_w, float scale, float offset, SnapModel model) {
  if (model == SnapModel::LlvmpipeNoFma) {
    float window = clip * inv_w;
    window = window * scale;
    window = window + offset;
    return int32_t(std::nearbyintf((window - 0.5f) * 256.0f)) + 128;
  }
  const float window = std::fmaf(clip * inv_w, scale, offset);
  if (model == SnapModel::Shadelab) return int32_t(std::nearbyint(double(window) * 256.0));
  return int32_t(std::nearbyintf((window - 0.5f) * 256.0f)) + 128;
}

FixedTriangle fix_triangle(const ClipTriangle& p, SnapModel model, const sl::Viewport& vp) {
  FixedTriangle t;
  const float scale_x = float(vp.width) / 2, scale_y = float(vp.height) / 2;
  const float offset_x = float(vp.x) + float(vp.width) / 2,
              offset_y = float(vp.y) + float(vp.height) / 2;
  for (int i = 0; i < 3; ++i) {
    const float inv_w = 1.0f / p[i].w;
    t.x[i] = snap(p[i].x, inv_w, scale_x, offset_x, model);
    t.y[i] = snap(p[i].y, inv_w, scale_y, offset_y, model);
  }
  t.twice_area =
      int64_t(t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - int64_t(t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
  t.ccw = t.twice_area > 0;
  return t;
}

uint64_t snap_differences(const std::vector<ClipTriangle>& triangles, SnapModel a, SnapModel b,
                          const sl::Viewport& vp) {
  uint64_t differ = 0;
  for (const ClipTriangle& t : triangles) {
    const FixedTriangle fa = fix_triangle(t, a, vp), fb = fix_triangle(t, b, vp);
    for (int i = 0; i < 3; ++i) differ += (fa.x[i] != fb.x[i]) + (fa.y[i] != fb.y[i]);
  }
  return differ;
}

EdgeEval evaluate(const FixedTriangle& t, int px, int py) {
  std::array<int32_t, 3> x = t.x, y = t.y;
  if (!t.ccw) {
    std::swap(x[1], x[2]);
    std::swap(y[1], y[2]);
  }
  EdgeEval r;
  r.covered = t.twice_area != 0;
  const int64_t sx = int64_t(px) * 256 + 128, sy = int64_t(py) * 256 + 128;
  for (int i = 0; i < 3; ++i) {
    const int s = (i + 1) % 3, e = (i + 2) % 3;
    const int32_t dx = x[e] - x[s], dy = y[e] - y[s];
    r.e[i] = int64_t(-dy) * (sx - x[s]) + int64_t(dx) * (sy - y[s]);
    r.cls[i] = dy < 0 ? kLeft : dy > 0 ? kRight : dx > 0 ? kBottom : kTop;
    const bool inclusive = r.cls[i] == kLeft || r.cls[i] == kBottom;
    if (!(r.e[i] > 0 || (r.e[i] == 0 && inclusive))) r.covered = false;
  }
  return r;
}

std::string TieStats::summary() const {
  std::string s;
  for (int c = 0; c < kEdgeClasses; ++c)
    s += fmt("%s %" PRIu64 ", ", kEdgeClassName[c], on_edge[c]);
  return s + fmt("vertex %" PRIu64, on_vertex);
}

std::vector<int> model_counts(const std::vector<ClipTriangle>& triangles, SnapModel model,
                              TieStats* ties, const sl::Viewport& vp) {
  std::vector<int> counts(size_t(kW) * kH, 0);
  for (const ClipTriangle& tri : triangles) {
    const FixedTriangle t = fix_triangle(tri, model, vp);
    if (t.twice_area == 0) continue;
    const int32_t min_x = std::min({t.x[0], t.x[1], t.x[2]}),
                  max_x = std::max({t.x[0], t.x[1], t.x[2]});
    const int32_t min_y = std::min({t.y[0], t.y[1], t.y[2]}),
                  max_y = std::max({t.y[0], t.y[1], t.y[2]});
    const int x0 = std::max(0, int(std::floor((min_x - 128) / 256.0)) - 1);
    const int x1 = std::min(kW - 1, int(std::ceil((max_x - 128) / 256.0)) + 1);
    const int y0 = std::max(0, int(std::floor((min_y - 128) / 256.0)) - 1);
    const int y1 = std::min(kH - 1, int(std::ceil((max_y - 128) / 256.0)) + 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const EdgeEval r = evaluate(t, x, y);
        if (r.covered) ++counts[size_t(y) * kW + size_t(x)];
        if (ties && r.e[0] >= 0 && r.e[1] >= 0 && r.e[2] >= 0) {
          const int zeros = (r.e[0] == 0) + (r.e[1] == 0) + (r.e[2] == 0);
          if (zeros == 1) {
            for (int i = 0; i < 3; ++i)
              if (r.e[i] == 0) ++ties->on_edge[r.cls[i]];
          } else if (zeros >= 2) {
            ++ties->on_vertex;
          }
        }
      }
  }
  return counts;
}

std::string describe_fixed(const FixedTriangle& t) {
  return fmt("[(%d,%d) (%d,%d) (%d,%d)]/256 %s", t.x[0], t.y[0], t.x[1], t.y[1], t.x[2], t.y[2],
             t.ccw ? "ccw" : "cw");
}

std::string describe_edges(const EdgeEval& r) {
  std::string s = "E=(";
  for (int i = 0; i < 3; ++i)
    s += fmt("%s%" PRId64 "%s", i ? ", " : "", r.e[i],
             r.e[i] == 0 ? fmt("[on %s edge]", kEdgeClassName[r.cls[i]]).c_str() : "");
  return s + ")";
}

Exact exact_at(const TriangleVertices& v, int px, int py, const sl::Viewport& vp, bool snapped) {
  std::array<std::array<double, 4>, 3> c;
  const ClipTriangle pos{v[0]->pos, v[1]->pos, v[2]->pos};
  const FixedTriangle f = fix_triangle(pos, SnapModel::Shadelab, vp);
  for (int i = 0; i < 3; ++i) {
    const vec4& p = v[i]->pos;
    c[i] = {p.x, p.y, p.z, p.w};
    if (snapped) {
      c[i][0] = ((f.x[i] / 256.0 - vp.x) / vp.width * 2.0 - 1.0) * p.w;
      c[i][1] = ((f.y[i] / 256.0 - vp.y) / vp.height * 2.0 - 1.0) * p.w;
    }
  }
  const double X = (px + 0.5 - vp.x) / vp.width * 2.0 - 1.0,
               Y = (py + 0.5 - vp.y) / vp.height * 2.0 - 1.0;
  std::array<double, 3> a, b, l;
  for (int i = 0; i < 3; ++i) a[i] = c[i][0] - X * c[i][3], b[i] = c[i][1] - Y * c[i][3];
  l = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const double sum = l[0] + l[1] + l[2];
  Exact e;
  if (sum == 0) return e;
  for (double& x : l) x /= sum;
  const double W = l[0] * c[0][3] + l[1] * c[1][3] + l[2] * c[2][3];
  e.inv_w = 1.0 / W;
  e.z = 0.5 * (l[0] * c[0][2] + l[1] * c[1][2] + l[2] * c[2][2]) / W + 0.5;
  e.noperspective_valid = c[0][3] > 0 && c[1][3] > 0 && c[2][3] > 0;
  for (int k = 0; k < 3; ++k) {
    e.smooth[k] = e.noperspective[k] = 0;
    for (int i = 0; i < 3; ++i) {
      e.smooth[k] += l[i] * v[i]->attr[k];
      e.noperspective[k] += l[i] * c[i][3] / W * v[i]->attr[k];
    }
  }
  return e;
}

float LpPlane::at(int x, int y) const {
  return std::fmaf(dady, float(y), std::fmaf(dadx, float(x), a0));
}

double LpPlane::magnitude(int x, int y) const {
  return std::fabs(double(a0)) + std::fabs(double(dadx) * x) + std::fabs(double(dady) * y);
}

float LpTriangle::smooth_at(int k, int x, int y) const {
  return smooth[size_t(k)].at(x, y) * (1.0f / inv_w.at(x, y));
}

bool LpTriangle::covers(int x, int y) const {
  return valid && evaluate(fixed, x, y).covered;
}

namespace {

struct LpVertex {
  std::array<float, 4> clip;  // clip position
  float x, y, z, oow;         // window position, 1/w
  std::array<float, 3> perspective, linear;
};

struct LpViewport {
  float sx, sy, ox, oy;
  explicit LpViewport(const sl::Viewport& vp)
      : sx(float(vp.width) / 2),
        sy(float(vp.height) / 2),
        ox(float(vp.x) + float(vp.width) / 2),
        oy(float(vp.y) + float(vp.height) / 2) {}
};

LpVertex lp_vertex(const Vertex& v, const LpViewport& vp) {
  LpVertex o;
  o.clip = {v.pos.x, v.pos.y, v.pos.z, v.pos.w};
  o.oow = 1.0f / v.pos.w;
  o.x = std::fmaf(v.pos.x * o.oow, vp.sx, vp.ox);
  o.y = std::fmaf(v.pos.y * o.oow, vp.sy, vp.oy);
  o.z = std::fmaf(v.pos.z * o.oow, 0.5f, 0.5f);
  for (int k = 0; k < 3; ++k) o.perspective[k] = o.linear[k] = v.attr[k];
  return o;
}

LpTriangle lp_setup(std::array<LpVertex, 3> v, sl::ProvokingVertex pv) {
  LpTriangle t;
  for (int i = 0; i < 3; ++i) {
    t.fixed.x[i] = int32_t(std::nearbyintf((v[i].x - 0.5f) * 256.0f)) + 128;
    t.fixed.y[i] = int32_t(std::nearbyintf((v[i].y - 0.5f) * 256.0f)) + 128;
  }
  const FixedTriangle& f = t.fixed;
  t.fixed.twice_area =
      int64_t(f.x[1] - f.x[0]) * (f.y[2] - f.y[0]) - int64_t(f.x[2] - f.x[0]) * (f.y[1] - f.y[0]);
  t.fixed.ccw = t.fixed.twice_area > 0;
  if (t.fixed.twice_area == 0) return t;
  // llvmpipe's area (x0-x1)(y2-y0) - (x2-x0)(y0-y1) is minus the y-up signed area.
  if (t.fixed.twice_area > 0) {
    if (pv == sl::ProvokingVertex::First)
      std::swap(v[1], v[2]);
    else
      std::swap(v[0], v[1]);
  }
  const float dx01 = v[0].x - v[1].x, dy01 = v[0].y - v[1].y;
  const float dx20 = v[2].x - v[0].x, dy20 = v[2].y - v[0].y;
  const float e = dx01 * dy20, ff = dy01 * dx20;
  const float ooa = 1.0f / (e - ff);
  const float dx20_ooa = dx20 * ooa, dy20_ooa = dy20 * ooa, dx01_ooa = dx01 * ooa,
              dy01_ooa = dy01 * ooa;
  const float x0_center = v[0].x - 0.5f, y0_center = v[0].y - 0.5f;
  auto coef = [&](float a0, float a1, float a2) {
    const float da01 = a0 - a1, da20 = a2 - a0;
    LpPlane p;
    const float t1 = da01 * dy20_ooa, t2 = da20 * dy01_ooa;
    p.dadx = t1 - t2;
    const float t3 = da20 * dx01_ooa, t4 = da01 * dx20_ooa;
    p.dady = t3 - t4;
    const float u1 = p.dadx * x0_center, u2 = p.dady * y0_center;
    const float u = u1 + u2;
    p.a0 = a0 - u;
    return p;
  };
  t.z = coef(v[0].z, v[1].z, v[2].z);
  t.inv_w = coef(v[0].oow, v[1].oow, v[2].oow);
  for (int k = 0; k < 3; ++k) {
    t.noperspective[k] = coef(v[0].linear[k], v[1].linear[k], v[2].linear[k]);
    t.smooth[k] = coef(v[0].perspective[k] * v[0].oow, v[1].perspective[k] * v[1].oow,
                       v[2].perspective[k] * v[2].oow);
  }
  t.valid = true;
  return t;
}

// draw_pipe_clip.c's interp(): dst = out + t (in - out).
LpVertex lp_interp(float t, const LpVertex& out, const LpVertex& in, const LpViewport& vp) {
  LpVertex d;
  for (int c = 0; c < 4; ++c) d.clip[c] = out.clip[c] + t * (in.clip[c] - out.clip[c]);
  const float oow = 1.0f / d.clip[3];
  float x = d.clip[0] * oow;
  x = x * vp.sx;
  d.x = x + vp.ox;
  float y = d.clip[1] * oow;
  y = y * vp.sy;
  d.y = y + vp.oy;
  float z = d.clip[2] * oow;
  z = z * 0.5f;
  d.z = z + 0.5f;
  d.oow = oow;
  for (int k = 0; k < 3; ++k)
    d.perspective[k] = out.perspective[k] + t * (in.perspective[k] - out.perspective[k]);
  float t_nopersp = t;
  for (int k = 0; k < 2; ++k) {
    if (in.clip[k] != out.clip[k]) {
      const float in_coord = in.clip[k] / in.clip[3];
      const float out_coord = out.clip[k] / out.clip[3];
      const float dst_coord = d.clip[k] / d.clip[3];
      t_nopersp = (dst_coord - out_coord) / (in_coord - out_coord);
      break;
    }
  }
  for (int k = 0; k < 3; ++k)
    d.linear[k] = out.linear[k] + t_nopersp * (in.linear[k] - out.linear[k]);
  return d;
}

}  // namespace

std::vector<LpTriangle> lp_pipeline(const TriangleVertices& in, sl::ProvokingVertex pv,
                                    const sl::Viewport& viewport) {
  const LpViewport vp(viewport);
  static constexpr float planes[6][4] = {{-1, 0, 0, 1}, {1, 0, 0, 1}, {0, -1, 0, 1},
                                         {0, 1, 0, 1},  {0, 0, 1, 1}, {0, 0, -1, 1}};
  auto mask_of = [](const vec4& p) {
    unsigned m = 0;
    if (p.x > p.w) m |= 1;
    if (p.x + p.w < 0) m |= 2;
    if (p.y > p.w) m |= 4;
    if (p.y + p.w < 0) m |= 8;
    if (p.z + p.w < 0) m |= 16;
    if (p.z > p.w) m |= 32;
    return m;
  };
  std::vector<LpVertex> list{lp_vertex(*in[0], vp), lp_vertex(*in[1], vp), lp_vertex(*in[2], vp)};
  unsigned mask = mask_of(in[0]->pos) | mask_of(in[1]->pos) | mask_of(in[2]->pos);
  if (mask & mask_of(in[0]->pos) & mask_of(in[1]->pos) & mask_of(in[2]->pos)) return {};
  if (mask == 0) return {lp_setup({list[0], list[1], list[2]}, pv)};  // not clipped: as submitted
  auto dot4 = [](const std::array<float, 4>& a, const float* b) {
    float d = a[0] * b[0];
    d = d + a[1] * b[1];
    d = d + a[2] * b[2];
    d = d + a[3] * b[3];
    return d;
  };
  while (mask && list.size() >= 3) {
    const int plane = __builtin_ctz(mask);
    mask &= mask - 1;
    std::vector<LpVertex> out;
    LpVertex prev = list[0];
    float dp_prev = dot4(prev.clip, planes[plane]);
    if (!std::isfinite(dp_prev)) return {};
    list.push_back(list[0]);
    for (size_t i = 1; i < list.size(); ++i) {
      const LpVertex& vert = list[i];
      const float dp = dot4(vert.clip, planes[plane]);
      if (!std::isfinite(dp)) return {};
      bool different_sign;
      if (dp_prev >= 0.0f) {
        out.push_back(prev);
        different_sign = dp < 0.0f;
      } else {
        different_sign = !(dp < 0.0f);
      }
      if (different_sign) {
        const float denom = dp - dp_prev;
        if (dp < 0.0f) {
          if (-dp < dp_prev)
            out.push_back(lp_interp(dp / denom, vert, prev, vp));
          else
            out.push_back(lp_interp(-dp_prev / denom, prev, vert, vp));
        } else {
          if (-dp_prev < dp)
            out.push_back(lp_interp(-dp_prev / denom, prev, vert, vp));
          else
            out.push_back(lp_interp(dp / denom, vert, prev, vp));
        }
      }
      prev = vert;
      dp_prev = dp;
    }
    list = out;
  }
  std::vector<LpTriangle> result;
  for (size_t i = 2; i < list.size(); ++i) {
    if (pv == sl::ProvokingVertex::First)
      result.push_back(lp_setup({list[0], list[i - 1], list[i]}, pv));
    else
      result.push_back(lp_setup({list[i - 1], list[i], list[0]}, pv));
  }
  return result;
}

const LpTriangle* lp_covering(const std::vector<LpTriangle>& pieces, int x, int y) {
  for (const LpTriangle& t : pieces)
    if (t.covers(x, y)) return &t;
  return nullptr;
}

std::vector<int> lp_model_counts(const std::vector<ClipTriangle>& triangles,
                                 const sl::Viewport& vp) {
  std::vector<int> counts(size_t(kW) * kH, 0);
  const int vx0 = std::max(vp.x, 0), vy0 = std::max(vp.y, 0);
  const int vx1 = std::min(vp.x + vp.width, kW) - 1, vy1 = std::min(vp.y + vp.height, kH) - 1;
  for (const ClipTriangle& tri : triangles) {
    const Vertex v[3] = {
        {tri[0], vec4(0), vec4(0)}, {tri[1], vec4(0), vec4(0)}, {tri[2], vec4(0), vec4(0)}};
    for (const LpTriangle& t : lp_pipeline({&v[0], &v[1], &v[2]}, sl::ProvokingVertex::Last, vp)) {
      if (!t.valid) continue;
      const auto& f = t.fixed;
      const int x0 =
          std::max<int>(vx0, int(std::floor((std::min({f.x[0], f.x[1], f.x[2]}) - 128) / 256.0)));
      const int x1 =
          std::min<int>(vx1, int(std::ceil((std::max({f.x[0], f.x[1], f.x[2]}) - 128) / 256.0)));
      const int y0 =
          std::max<int>(vy0, int(std::floor((std::min({f.y[0], f.y[1], f.y[2]}) - 128) / 256.0)));
      const int y1 =
          std::min<int>(vy1, int(std::ceil((std::max({f.y[0], f.y[1], f.y[2]}) - 128) / 256.0)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          if (t.covers(x, y)) ++counts[size_t(y) * kW + size_t(x)];
    }
  }
  return counts;
}

}  // namespace shadelab::conformance
