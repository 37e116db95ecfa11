// llvmpipe_check: renders the same scenes with Mesa's llvmpipe (EGL surfaceless platform,
// GL 4.5 core context, an FBO of four RGBA32F colour attachments and GL_DEPTH_COMPONENT32F)
// and with shadelab, and compares them pixel by pixel (GL_RULES.md: where GL leaves a
// choice open, shadelab must do what llvmpipe does).
//
//   llvmpipe_check [-v] [case ...]     cases 1-6, all when none is named; -v: more pixels
//
// Both sides run the same shader: attribute 0 is the clip-space position, attribute 1 is
// passed to a smooth and to a noperspective varying, attribute 2 to a flat one, and the
// fragment writes
//   out0 = smooth, out1 = noperspective, out2 = flat,
//   out3 = (gl_FragCoord.z, gl_FragCoord.w, 2 gl_PrimitiveID + gl_FrontFacing, 1/256).
// With additive blending (GL_ONE, GL_ONE) out3.a * 256 counts the hits of a pixel and
// out2.x sums the flat ids (triangle index + 1) of the triangles that hit it, which names
// the triangle behind a one-hit difference.
//
// Cases: 1 coverage and tie rule, 2 provoking vertex, 3 interpolation and depth, 4 facing
// and culling, 5 near/far-plane clipping, 6 triangles leaving the viewport.
// Every difference is explained against two references computed here: exact values in
// double (with unsnapped and with shadelab's snapped vertices), and a float-for-float model
// of llvmpipe (see "A model of llvmpipe" below), which reproduces its images bit for bit.
// shadelab and llvmpipe both compute the viewport transform with one fma, so their snapped
// vertices agree and the rows that depend on that fusing expect an exact match. Rows marked
// KNOWN hold documented differences (llvmpipe's x/y clipping in float where shadelab has a
// guard band, a NaN of its clipper); they do not fail. Exit status: 0 when every row is
// within its expectation, 1 otherwise, 2 when no llvmpipe context could be made.
//
// Build it with the project's options (-ffp-contract=off; -std=c++20 implies it for GCC):
// the models reproduce shadelab's and llvmpipe's float arithmetic operation by operation.
// The llvmpipe model assumes a CPU with FMA (llvmpipe's LLVM code fuses where it can).

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "llvmpipe_context.h"
#include "shadelab/shadelab.h"

namespace {

namespace sl = shadelab;
using glm::vec4;

constexpr int kW = 256;
constexpr int kH = 256;
int g_report_limit = 6;  // mismatching pixels printed per row

std::string fmt(const char* format, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::string str(const vec4& v) {
  return fmt("(%.9g, %.9g, %.9g, %.9g)", v.x, v.y, v.z, v.w);
}

// ---------------------------------------------------------------------------------------
// Deterministic random numbers (splitmix64), identical on every platform.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int irange(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  // inclusive
  bool coin(double p = 0.5) { return uniform() < p; }

 private:
  uint64_t state_;
};

// ---------------------------------------------------------------------------------------
// Scenes: lists of draws, each with the GL state shadelab's PipelineState mirrors.
struct Vertex {
  vec4 pos;   // clip space
  vec4 attr;  // -> smooth and noperspective varyings
  vec4 flat;  // -> flat varying
};
static_assert(sizeof(Vertex) == 12 * sizeof(float));

struct DrawCall {
  sl::Topology topology = sl::Topology::TriangleList;
  std::vector<Vertex> vertices;
  sl::ProvokingVertex provoking = sl::ProvokingVertex::Last;
  sl::FrontFace front_face = sl::FrontFace::CounterClockwise;
  sl::CullMode cull = sl::CullMode::None;
  bool additive = false;  // glBlendFunc(GL_ONE, GL_ONE) on every attachment
};

struct Scene {
  std::string name;
  std::vector<DrawCall> draws;
  sl::Viewport viewport{0, 0, kW, kH};
};

// Window position (pixels, y up), window depth and w -> clip position for a viewport.
vec4 clip_from_window(double x, double y, double z, double w,
                      const sl::Viewport& vp = {0, 0, kW, kH}) {
  const double x_ndc = 2.0 * (x - vp.x) / vp.width - 1.0;
  const double y_ndc = 2.0 * (y - vp.y) / vp.height - 1.0;
  const double z_ndc = 2.0 * z - 1.0;
  return vec4(float(x_ndc * w), float(y_ndc * w), float(z_ndc * w), float(w));
}

struct Image {
  std::array<std::vector<vec4>, 4> color;
  std::vector<float> depth;
  const vec4& at(int attachment, int x, int y) const {
    return color[attachment][size_t(y) * kW + x];
  }
  float depth_at(int x, int y) const { return depth[size_t(y) * kW + x]; }
  int hits(int x, int y) const { return int(std::lround(at(3, x, y).w * 256.0f)); }
  bool covered(int x, int y) const { return at(3, x, y).w != 0.0f; }
  int primitive(int x, int y) const { return int(at(3, x, y).z) >> 1; }
  bool front(int x, int y) const { return (int(at(3, x, y).z) & 1) != 0; }
};

// ---------------------------------------------------------------------------------------
// shadelab side.
struct CheckShader {
  struct Uniforms {};
  static constexpr std::array varyings{
      sl::Varying{"smooth", 4, sl::Qualifier::Smooth},
      sl::Varying{"noperspective", 4, sl::Qualifier::NoPerspective},
      sl::Varying{"flat", 4, sl::Qualifier::Flat}};
  static constexpr uint32_t color_outputs = 4;
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<12>& out) {
    out.position = in[0];
    out.write(0, in[1]);
    out.write(4, in[1]);
    out.write(8, in[2]);
  }
  static void fragment(const sl::Fragment<12>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = in.read<4>(0);
    out.color[1] = in.read<4>(4);
    out.color[2] = in.read<4>(8);
    const vec4 frag_coord = in.frag_coord();
    out.color[3] =
        vec4(frag_coord.z, frag_coord.w,
             float(2 * in.primitive_id() + (in.front_facing() ? 1u : 0u)), 1.0f / 256.0f);
  }
};

Image render_shadelab(const Scene& scene) {
  sl::Renderer renderer({.threads = 1});
  sl::Framebuffer framebuffer(kW, kH, {.color_attachments = 4, .depth = true});
  for (uint32_t a = 0; a < 4; ++a) framebuffer.clear_color(vec4(0.0f), a);
  framebuffer.clear_depth(1.0f);
  for (const DrawCall& draw : scene.draws) {
    std::vector<float> pos, attr, flat;
    for (const Vertex& v : draw.vertices) {
      pos.insert(pos.end(), {v.pos.x, v.pos.y, v.pos.z, v.pos.w});
      attr.insert(attr.end(), {v.attr.x, v.attr.y, v.attr.z, v.attr.w});
      flat.insert(flat.end(), {v.flat.x, v.flat.y, v.flat.z, v.flat.w});
    }
    const std::array<sl::VertexAttribute, 3> attributes{
        sl::VertexAttribute{pos, 4}, sl::VertexAttribute{attr, 4}, sl::VertexAttribute{flat, 4}};
    sl::DrawInput input;
    input.attributes = attributes;
    input.count = uint32_t(draw.vertices.size());
    sl::PipelineState state;
    state.topology = draw.topology;
    state.provoking_vertex = draw.provoking;
    state.viewport = scene.viewport;
    state.rasterizer.front_face = draw.front_face;
    state.rasterizer.cull = draw.cull;
    state.depth.test = true;
    state.depth.func = sl::CompareFunc::Always;
    state.depth.write = true;
    if (draw.additive) {
      state.blend.enabled = true;
      state.blend.src_rgb = state.blend.dst_rgb = sl::BlendFactor::One;
      state.blend.src_alpha = state.blend.dst_alpha = sl::BlendFactor::One;
    }
    renderer.draw<CheckShader>(framebuffer, state, input, {});
  }
  Image image;
  for (uint32_t a = 0; a < 4; ++a)
    image.color[a].assign(framebuffer.color_data(a),
                          framebuffer.color_data(a) + framebuffer.pixel_count());
  image.depth.assign(framebuffer.depth_data(),
                     framebuffer.depth_data() + framebuffer.pixel_count());
  return image;
}

// ---------------------------------------------------------------------------------------
// llvmpipe side.
const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_attr;
layout(location = 2) in vec4 a_flat;
out vec4 v_smooth;
noperspective out vec4 v_noperspective;
flat out vec4 v_flat;
void main() {
  gl_Position = a_position;
  v_smooth = a_attr;
  v_noperspective = a_attr;
  v_flat = a_flat;
}
)";

const char* kFragmentShader = R"(#version 450 core
in vec4 v_smooth;
noperspective in vec4 v_noperspective;
flat in vec4 v_flat;
layout(location = 0) out vec4 o_smooth;
layout(location = 1) out vec4 o_noperspective;
layout(location = 2) out vec4 o_flat;
layout(location = 3) out vec4 o_misc;
void main() {
  o_smooth = v_smooth;
  o_noperspective = v_noperspective;
  o_flat = v_flat;
  o_misc = vec4(gl_FragCoord.z, gl_FragCoord.w,
                float(2 * gl_PrimitiveID + (gl_FrontFacing ? 1 : 0)), 1.0 / 256.0);
}
)";

class GlRenderer {
 public:
  bool init(std::string& error) {
    shadelab::llvmpipe::LlvmpipeContext context;
    if (!shadelab::llvmpipe::make_llvmpipe_context(context, error)) return false;
    renderer_ = context.renderer;
    version_ = context.version;

    program_ = glCreateProgram();
    for (auto [type, source] : {std::pair{GL_VERTEX_SHADER, kVertexShader},
                                std::pair{GL_FRAGMENT_SHADER, kFragmentShader}}) {
      const GLuint shader = shadelab::llvmpipe::compile_shader(type, {source}, error);
      if (!shader) return false;
      glAttachShader(program_, shader);
    }
    glLinkProgram(program_);
    GLint linked = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &linked);
    if (!linked) return fail(error, "program link failed");

    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenTextures(4, textures_.data());
    for (int a = 0; a < 4; ++a) {
      glBindTexture(GL_TEXTURE_2D, textures_[a]);
      glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, kW, kH);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + a, GL_TEXTURE_2D, textures_[a],
                             0);
    }
    glGenRenderbuffers(1, &depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, kW, kH);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return fail(error, "framebuffer incomplete");
    const GLenum buffers[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                               GL_COLOR_ATTACHMENT3};
    glDrawBuffers(4, buffers);

    glGenVertexArrays(1, &vao_);
    glBindVertexArray(vao_);
    glGenBuffers(1, &vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    for (GLuint i = 0; i < 3; ++i) {
      glEnableVertexAttribArray(i);
      glVertexAttribPointer(i, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                            reinterpret_cast<const void*>(uintptr_t(i * 4 * sizeof(float))));
    }
    glUseProgram(program_);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    if (glGetError() != GL_NO_ERROR) return fail(error, "GL error during setup");
    return true;
  }

  const std::string& renderer() const { return renderer_; }
  const std::string& version() const { return version_; }

  Image render(const Scene& scene) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(scene.viewport.x, scene.viewport.y, scene.viewport.width, scene.viewport.height);
    glDisable(GL_SCISSOR_TEST);
    const float zero[4] = {0, 0, 0, 0};
    for (int a = 0; a < 4; ++a) glClearBufferfv(GL_COLOR, a, zero);
    const float one = 1.0f;
    glDepthMask(GL_TRUE);
    glClearBufferfv(GL_DEPTH, 0, &one);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    for (const DrawCall& draw : scene.draws) {
      glProvokingVertex(draw.provoking == sl::ProvokingVertex::First ? GL_FIRST_VERTEX_CONVENTION
                                                                     : GL_LAST_VERTEX_CONVENTION);
      glFrontFace(draw.front_face == sl::FrontFace::CounterClockwise ? GL_CCW : GL_CW);
      if (draw.cull == sl::CullMode::None) {
        glDisable(GL_CULL_FACE);
      } else {
        glEnable(GL_CULL_FACE);
        glCullFace(draw.cull == sl::CullMode::Front  ? GL_FRONT
                   : draw.cull == sl::CullMode::Back ? GL_BACK
                                                     : GL_FRONT_AND_BACK);
      }
      if (draw.additive) {
        glEnable(GL_BLEND);
        glBlendEquation(GL_FUNC_ADD);
        glBlendFunc(GL_ONE, GL_ONE);
      } else {
        glDisable(GL_BLEND);
      }
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(draw.vertices.size() * sizeof(Vertex)),
                   draw.vertices.data(), GL_STREAM_DRAW);
      const GLenum mode = draw.topology == sl::Topology::TriangleList    ? GL_TRIANGLES
                          : draw.topology == sl::Topology::TriangleStrip ? GL_TRIANGLE_STRIP
                                                                         : GL_TRIANGLE_FAN;
      glDrawArrays(mode, 0, GLsizei(draw.vertices.size()));
    }
    glFinish();
    Image image;
    for (int a = 0; a < 4; ++a) {
      image.color[a].resize(size_t(kW) * kH);
      glReadBuffer(GL_COLOR_ATTACHMENT0 + a);
      glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, image.color[a].data());
    }
    image.depth.resize(size_t(kW) * kH);
    glReadPixels(0, 0, kW, kH, GL_DEPTH_COMPONENT, GL_FLOAT, image.depth.data());
    const GLenum gl_error = glGetError();
    if (gl_error != GL_NO_ERROR)
      std::printf("  warning: GL error 0x%x in scene %s\n", gl_error, scene.name.c_str());
    return image;
  }

 private:
  static bool fail(std::string& error, const std::string& message) {
    error = message;
    return false;
  }
  std::string renderer_, version_;
  GLuint program_ = 0, fbo_ = 0, depth_ = 0, vao_ = 0, vbo_ = 0;
  std::array<GLuint, 4> textures_{};
};

GlRenderer* g_gl = nullptr;

struct Rendered {
  Image gl, sl;
};

Rendered render_both(const Scene& scene) {
  return {g_gl->render(scene), render_shadelab(scene)};
}

// ---------------------------------------------------------------------------------------
// Models of the two rasterizers' coverage for unclipped triangles, to explain mismatches.
//
// shadelab (triangle_setup.cpp): x_w = fma(x_c * (1/w), W/2, X0 + W/2), rounded once, then
//   fx = round_half_even(x_w * 256); pixel centres at 256 i + 128.
// llvmpipe: the draw module's LLVM vertex code computes the same fused x_w when the CPU has
//   FMA (lp_build_fmuladd -> llvm.fmuladd), and setup snaps
//   fx' = round_half_even((x_w - 0.5f) * 256) (lp_setup_tri.c, calc_fixed_position), with
//   pixel centres at 256 i; fx' + 128 is shadelab's fx when the float arithmetic agrees.
// LlvmpipeNoFma rounds the multiply and the add separately (llvmpipe on a CPU without FMA):
//   where it snaps elsewhere, the fusing decides the vertex, which tells whether a scene
//   exercises it.
enum class SnapModel { Shadelab, LlvmpipeFma, LlvmpipeNoFma };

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

struct FixedTriangle {
  std::array<int32_t, 3> x{}, y{};
  int64_t twice_area = 0;  // signed, before reordering
  bool ccw = true;         // as given
};

FixedTriangle fix_triangle(const std::array<vec4, 3>& p, SnapModel model,
                           const sl::Viewport& vp = {0, 0, kW, kH}) {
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

// Snapped coordinates (x and y of every vertex) on which two models disagree.
uint64_t snap_differences(const std::vector<std::array<vec4, 3>>& triangles, SnapModel a,
                          SnapModel b, const sl::Viewport& vp = {0, 0, kW, kH}) {
  uint64_t differ = 0;
  for (const auto& t : triangles) {
    const FixedTriangle fa = fix_triangle(t, a, vp), fb = fix_triangle(t, b, vp);
    for (int i = 0; i < 3; ++i) differ += (fa.x[i] != fb.x[i]) + (fa.y[i] != fb.y[i]);
  }
  return differ;
}

// Edge classes of a counter-clockwise triangle in window coordinates (y up).
enum EdgeClass {
  kLeft,
  kRight,
  kBottom,
  kTop,
  kEdgeClasses
};  // bottom: horizontal, interior above
const char* kEdgeClassName[kEdgeClasses] = {"left", "right", "bottom(horiz, interior above)",
                                            "top(horiz, interior below)"};

struct EdgeEval {
  std::array<int64_t, 3> e{};
  std::array<EdgeClass, 3> cls{};
  bool covered = false;
};

// Shadelab's (and GL_RULES.md's) tie rule: left edges and bottom edges are inclusive.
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

struct TieStats {
  std::array<uint64_t, kEdgeClasses>
      on_edge{};           // pixel centres exactly on one edge, inside the others
  uint64_t on_vertex = 0;  // on two edges
  std::string summary() const {
    std::string s;
    for (int c = 0; c < kEdgeClasses; ++c)
      s += fmt("%s %" PRIu64 ", ", kEdgeClassName[c], on_edge[c]);
    return s + fmt("vertex %" PRIu64, on_vertex);
  }
};

// Accumulates a model's hit counts for a list of unclipped triangles; `ties` gets the
// tie pixels the scene exercises.
void model_counts(const std::vector<std::array<vec4, 3>>& triangles, SnapModel model,
                  std::vector<int>& counts, TieStats* ties,
                  const sl::Viewport& vp = {0, 0, kW, kH}) {
  counts.assign(size_t(kW) * kH, 0);
  for (const auto& tri : triangles) {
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
        if (r.covered) ++counts[size_t(y) * kW + x];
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

// ---------------------------------------------------------------------------------------
// Reporting.
struct Row {
  std::string scene;
  uint64_t compared = 0;
  uint64_t mismatches = 0;
  std::string measure;      // e.g. "max |diff| 1e-6"
  std::string expectation;  // what is expected
  bool ok = true;
  bool known = false;                // its mismatches are a documented shadelab/llvmpipe difference
  uint64_t known_extra = 0;          // further documented differences not counted as mismatches
  std::vector<std::string> details;  // first mismatching pixels, notes
};

struct CaseReport {
  std::string title;
  std::vector<Row> rows;
  std::vector<std::string> notes;
  bool ok() const {
    for (const Row& r : rows)
      if (!r.ok) return false;
    return true;
  }
};

void print_case(const CaseReport& report) {
  std::printf("\n== %s ==\n", report.title.c_str());
  std::printf("  %-44s %8s %9s  %-8s %s\n", "scene / check", "pixels", "mismatch", "result",
              "measure; expectation");
  for (const Row& r : report.rows) {
    std::printf("  %-44s %8" PRIu64 " %9" PRIu64 "  %-8s %s%s%s\n", r.scene.c_str(), r.compared,
                r.mismatches,
                !r.ok                                        ? "FAIL"
                : (r.known && r.mismatches) || r.known_extra ? "KNOWN"
                                                             : "ok",
                r.measure.c_str(), r.measure.empty() || r.expectation.empty() ? "" : "; ",
                r.expectation.c_str());
    for (const std::string& d : r.details) std::printf("      %s\n", d.c_str());
  }
  for (const std::string& n : report.notes) std::printf("  note: %s\n", n.c_str());
}

// ---------------------------------------------------------------------------------------
// Comparisons.

// Hit counts (additive scenes); ids names the triangles for the diagnosis.
struct CountComparison {
  uint64_t compared = 0, mismatches = 0, gl_only = 0, sl_only = 0;
  uint64_t gl_double = 0, sl_double = 0;   // pixels hit more than `max_expected_hits`
  std::vector<std::array<int, 2>> pixels;  // mismatching pixels
};

CountComparison compare_counts(const Rendered& r, int max_expected_hits = 1 << 30) {
  CountComparison c;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      ++c.compared;
      const int g = r.gl.hits(x, y), s = r.sl.hits(x, y);
      if (g > max_expected_hits) ++c.gl_double;
      if (s > max_expected_hits) ++c.sl_double;
      if (g == s) continue;
      ++c.mismatches;
      if (g > s)
        ++c.gl_only;
      else
        ++c.sl_only;
      c.pixels.push_back({x, y});
    }
  return c;
}

// The triangle behind a one-hit difference, from the flat-id sums (id + 1 per hit).
int differing_triangle(const Rendered& r, int x, int y) {
  const int g = r.gl.hits(x, y), s = r.sl.hits(x, y);
  const double gs = r.gl.at(2, x, y).x, ss = r.sl.at(2, x, y).x;
  if (g - s == 1) return int(std::lround(gs - ss)) - 1;
  if (s - g == 1) return int(std::lround(ss - gs)) - 1;
  return -1;
}

// Coverage counting rows with the model-based diagnosis for unclipped triangles.
Row count_row(const std::string& name, const Rendered& r,
              const std::vector<std::array<vec4, 3>>* triangles, bool expect_exact,
              int max_expected_hits = 1 << 30, std::map<std::string, uint64_t>* classes = nullptr,
              const sl::Viewport& vp = {0, 0, kW, kH}) {
  const CountComparison c = compare_counts(r, max_expected_hits);
  Row row;
  row.scene = name;
  row.compared = c.compared;
  row.mismatches = c.mismatches;
  row.measure = fmt("GL-only %" PRIu64 ", SL-only %" PRIu64, c.gl_only, c.sl_only);
  if (max_expected_hits < (1 << 30))
    row.measure +=
        fmt(", >%d hits: GL %" PRIu64 " SL %" PRIu64, max_expected_hits, c.gl_double, c.sl_double);
  row.expectation = expect_exact ? "exact" : "informational";
  row.ok = !expect_exact || (c.mismatches == 0 && c.gl_double == 0 && c.sl_double == 0);
  int printed = 0;
  for (const auto& p : c.pixels) {
    const int x = p[0], y = p[1];
    std::string line =
        fmt("pixel (%d,%d): hits GL %d SL %d", x, y, r.gl.hits(x, y), r.sl.hits(x, y));
    std::string cls = "unexplained";
    const int t = differing_triangle(r, x, y);
    if (triangles && t >= 0 && t < int(triangles->size())) {
      const auto& tri = (*triangles)[size_t(t)];
      const FixedTriangle fs = fix_triangle(tri, SnapModel::Shadelab, vp);
      const FixedTriangle fl = fix_triangle(tri, SnapModel::LlvmpipeFma, vp);
      const EdgeEval es = evaluate(fs, x, y);
      line += fmt("; triangle %d clip %s %s %s; shadelab fixed %s %s", t, str(tri[0]).c_str(),
                  str(tri[1]).c_str(), str(tri[2]).c_str(), describe_fixed(fs).c_str(),
                  describe_edges(es).c_str());
      const bool same_snap = fs.x == fl.x && fs.y == fl.y;
      if (!same_snap) {
        const EdgeEval el = evaluate(fl, x, y);
        line += fmt("; llvmpipe snaps to %s %s -> %s", describe_fixed(fl).c_str(),
                    describe_edges(el).c_str(), el.covered ? "covered" : "not covered");
        cls = "vertex snapping differs (llvmpipe rounds (x_w - 0.5) * 256)";
      } else {
        int zeros = 0, which = -1;
        for (int i = 0; i < 3; ++i)
          if (es.e[i] == 0) ++zeros, which = i;
        if (zeros == 1)
          cls = std::string("tie on ") + kEdgeClassName[es.cls[which]] + " edge";
        else if (zeros >= 2)
          cls = "tie on a vertex";
        else {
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
          cls = needs_clip ? "same snapped vertices, no tie, triangle clipped at x/y by llvmpipe"
                           : "same snapped vertices, no tie, triangle not clipped";
        }
      }
      cls += r.gl.hits(x, y) > r.sl.hits(x, y) ? " (GL covers)" : " (SL covers)";
    } else if (triangles) {
      cls = "several triangles differ";
    }
    if (classes) ++(*classes)[cls];
    if (printed++ < g_report_limit) row.details.push_back(line + " => " + cls);
  }
  return row;
}

// Non-blended scenes: a pixel is compared when both cover it with the same primitive.
struct CoverageStats {
  uint64_t compared = 0, gl_only = 0, sl_only = 0, primitive_differs = 0;
  std::vector<std::string> examples;
  uint64_t mismatches() const { return gl_only + sl_only + primitive_differs; }
};

CoverageStats compare_coverage(const Rendered& r) {
  CoverageStats c;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      ++c.compared;
      const bool g = r.gl.covered(x, y), s = r.sl.covered(x, y);
      std::string what;
      if (g && !s)
        ++c.gl_only, what = fmt("GL covers (primitive %d), SL does not", r.gl.primitive(x, y));
      else if (s && !g)
        ++c.sl_only, what = fmt("SL covers (primitive %d), GL does not", r.sl.primitive(x, y));
      else if (g && s && r.gl.primitive(x, y) != r.sl.primitive(x, y))
        ++c.primitive_differs,
            what = fmt("primitive GL %d SL %d", r.gl.primitive(x, y), r.sl.primitive(x, y));
      if (!what.empty() && c.examples.size() < size_t(g_report_limit))
        c.examples.push_back(fmt("pixel (%d,%d): ", x, y) + what);
    }
  return c;
}

bool same_primitive(const Rendered& r, int x, int y) {
  return r.gl.covered(x, y) && r.sl.covered(x, y) && r.gl.primitive(x, y) == r.sl.primitive(x, y);
}

Row coverage_row(const std::string& name, const CoverageStats& c, uint64_t allowed,
                 const std::string& expectation) {
  Row row;
  row.scene = name + ": coverage";
  row.compared = c.compared;
  row.mismatches = c.mismatches();
  row.measure = fmt("GL-only %" PRIu64 ", SL-only %" PRIu64 ", other primitive %" PRIu64, c.gl_only,
                    c.sl_only, c.primitive_differs);
  row.expectation = expectation;
  row.ok = c.mismatches() <= allowed;
  row.details = c.examples;
  return row;
}

// ---------------------------------------------------------------------------------------
// Interpolation references.
//
// Exact: double precision at the pixel centre over the clip-space triangle. The clip-space
// barycentrics l of the point that projects to the centre (X, Y) solve
// sum l_i (x_i - X w_i) = 0, sum l_i (y_i - Y w_i) = 0, sum l_i = 1, which holds for any
// sign of w and for every piece of a clipped triangle; then smooth = sum l_i f_i,
// 1/w = 1 / sum l_i w_i, z_ndc = sum l_i z_i / sum l_i w_i, and the screen-space
// barycentrics (noperspective) are l_i w_i / sum l_j w_j. `snapped` moves the vertices to
// shadelab's snapped window positions first (what shadelab's barycentrics describe).
struct Exact {
  bool valid = false, noperspective_valid = false;
  std::array<double, 3> smooth{}, noperspective{};
  double z = 0, inv_w = 0;
};

using TriangleVertices = std::array<const Vertex*, 3>;

Exact exact_at(const TriangleVertices& v, int px, int py, const sl::Viewport& vp, bool snapped) {
  std::array<std::array<double, 4>, 3> c;
  std::array<vec4, 3> pos{v[0]->pos, v[1]->pos, v[2]->pos};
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
  e.valid = W > 0;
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

// A model of llvmpipe, float operation for float operation, from Mesa's sources
// (draw_llvm.c, draw_pipe_clip.c, lp_setup_tri.c, lp_state_setup.c, lp_bld_interp.c):
// - vertex stage (LLVM): oow = 1 / w; x_w = fma(x * oow, W/2, X0 + W/2), likewise y and
//   z (fma(z * oow, 1/2, 1/2));
// - clipping in float against x <= w, x >= -w, y <= w, y >= -w, z >= -w, z <= w in that
//   order (no guard band), each new vertex interpolated from the endpoint nearer the plane,
//   its window position computed in C without fma, noperspective varyings with t
//   recomputed on the first of x, y whose clip coordinates differ; the polygon fanned from
//   its first vertex;
// - setup: snap (x_w - 0.5f) * 256 to nearest even; triangles that are counter-clockwise
//   on screen (y up) get v0/v1 (LAST) or v1/v2 (FIRST) swapped; same tie rule as shadelab;
// - interpolation: plane equations from the unsnapped float window positions relative to
//   the centre of pixel (0, 0) (perspective varyings premultiplied by 1/w), evaluated as
//   fma(dady, y, fma(dadx, x, a0)) at the pixel's integer coordinates; perspective
//   divide a * (1 / w_interp).
struct LpPlane {
  float a0 = 0, dadx = 0, dady = 0;
  float at(int x, int y) const { return std::fmaf(dady, float(y), std::fmaf(dadx, float(x), a0)); }
  double magnitude(int x, int y) const {
    return std::fabs(double(a0)) + std::fabs(double(dadx) * x) + std::fabs(double(dady) * y);
  }
};

struct LpVertex {
  std::array<float, 4> clip;  // clip position
  float x, y, z, oow;         // window position, 1/w
  std::array<float, 3> perspective, linear;
};

struct LpTriangle {
  bool valid = false;
  FixedTriangle fixed;  // in shadelab's convention (pixel centres at 256 i + 128)
  LpPlane z, inv_w;
  std::array<LpPlane, 3> smooth, noperspective;  // smooth planes interpolate attr / w
  float smooth_at(int k, int x, int y) const {
    return smooth[k].at(x, y) * (1.0f / inv_w.at(x, y));
  }
  bool covers(int x, int y) const { return valid && evaluate(fixed, x, y).covered; }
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

// The triangles llvmpipe rasterizes for one input triangle (the pieces of the clipped
// polygon, or the triangle itself).
std::vector<LpTriangle> lp_pipeline(const TriangleVertices& in, sl::ProvokingVertex pv,
                                    const sl::Viewport& viewport) {
  const LpViewport vp(viewport);
  static const float planes[6][4] = {{-1, 0, 0, 1}, {1, 0, 0, 1}, {0, -1, 0, 1},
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

// The piece covering pixel (x, y), if any.
const LpTriangle* lp_covering(const std::vector<LpTriangle>& pieces, int x, int y) {
  for (const LpTriangle& t : pieces)
    if (t.covers(x, y)) return &t;
  return nullptr;
}

// Hit counts of the llvmpipe model for a list of triangles.
void lp_model_counts(const std::vector<std::array<vec4, 3>>& triangles, const sl::Viewport& vp,
                     std::vector<int>& counts) {
  counts.assign(size_t(kW) * kH, 0);
  const int vx0 = std::max(vp.x, 0), vy0 = std::max(vp.y, 0);
  const int vx1 = std::min(vp.x + vp.width, kW) - 1, vy1 = std::min(vp.y + vp.height, kH) - 1;
  for (const auto& tri : triangles) {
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
          if (t.covers(x, y)) ++counts[size_t(y) * kW + x];
    }
  }
}

// Varyings, depth and 1/w over the pixels both cover with the same primitive.
// With `unclipped`, every pixel's GL - SL difference must be explained: at most twice the
// difference snapping makes to the exact value (|exact(unsnapped) - exact(snapped)|: llvmpipe
// interpolates from the unsnapped positions, shadelab from the snapped ones) plus the float
// error of both evaluations (llvmpipe: 4 ulp of the magnitude of its plane-equation terms,
// which cancel for steep planes far from pixel (0, 0); shadelab: 1e-6 relative). Clipped
// scenes (no snapped reference) allow 3 |gradient| / 256 (the value change of half a
// snapping step) plus the same float error (estimated from the exact value's size).
struct ValueStats {
  uint64_t compared = 0, unexplained = 0;
  double max_diff = 0.0, max_gl_vs_model = 0.0, max_gl_vs_exact = 0.0, max_sl_vs_exact = 0.0;
  uint64_t model_bit_exact = 0, model_compared = 0;
  uint64_t gl_nan = 0;  // GL NaN where shadelab is finite (llvmpipe's clipper divides 0 by 0)
  std::string worst, worst_unexplained, first_gl_nan;
  void add(double gl, double sl, double bound, const std::string& where) {
    ++compared;
    if (std::isnan(gl) && !std::isnan(sl)) {
      if (gl_nan++ == 0) first_gl_nan = where;
      return;
    }
    const double diff = std::fabs(gl - sl);
    if (!(diff <= bound)) {
      if (unexplained++ == 0)
        worst_unexplained = where + fmt(" |diff| %.3g > bound %.3g", diff, bound);
    }
    if (!(diff <= max_diff)) {
      max_diff = diff;
      worst = where + fmt(" (bound %.3g)", bound);
    }
  }
  void model(double gl, double lp) {
    ++model_compared;
    if (gl == lp || (std::isnan(gl) && std::isnan(lp)))
      ++model_bit_exact;
    else
      max_gl_vs_model = std::max(max_gl_vs_model, std::fabs(gl - lp));
  }
};

std::vector<Row> value_rows(const std::string& name, const Rendered& r, const Scene& scene,
                            bool unclipped) {
  enum { kSmooth, kNoper, kDepth, kFragZ, kInvW, kQuantities };
  const char* names[kQuantities] = {"smooth xyz", "noperspective xyz", "depth buffer",
                                    "gl_FragCoord.z", "gl_FragCoord.w"};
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
      std::array<Exact, 2> ex{exact_at(tv, x + 1, y, vp, false), exact_at(tv, x, y + 1, vp, false)};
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
          stats[kSmooth].model(gs[k], lp.smooth_at(k, x, y));
          stats[kNoper].model(gn[k], lp.noperspective[k].at(x, y));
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
        else if (covering)  // a vertex with w < 0: no exact reference; the gradient from llvmpipe's
                            // plane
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
        stats[kDepth].model(r.gl.depth_at(x, y), lz);
        stats[kFragZ].model(gm.x, lp.z.at(x, y));
        stats[kInvW].model(gm.y, lp.inv_w.at(x, y));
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
    row.scene = name + ": " + names[q];
    row.compared = v.compared;
    row.mismatches = v.unexplained;
    row.measure = fmt("max |GL-SL| %.3g; |GL-exact| %.3g, |SL-exact%s| %.3g", v.max_diff,
                      v.max_gl_vs_exact, unclipped ? "(snapped)" : "", v.max_sl_vs_exact);
    if (v.model_compared)
      row.measure +=
          fmt("; llvmpipe model = GL bit for bit %.1f%% (max |diff| %.3g)",
              100.0 * double(v.model_bit_exact) / double(v.model_compared), v.max_gl_vs_model);
    row.expectation =
        unclipped ? "explained by snapping + float error" : "within 3 |grad|/256 + 1e-5";
    row.ok = v.unexplained == 0;
    if (v.gl_nan) {
      row.known_extra = v.gl_nan;
      row.measure += fmt("; GL NaN where SL is finite: %" PRIu64, v.gl_nan);
      row.details.push_back(
          "KNOWN llvmpipe bug: NaN from draw_pipe_clip.c's noperspective t (0/0 on an edge "
          "vertical "
          "on screen whose clip x differs), first at " +
          v.first_gl_nan);
    }
    if (v.max_diff > 0) row.details.push_back("largest |GL-SL| at " + v.worst);
    if (v.unexplained) row.details.push_back("first unexplained: " + v.worst_unexplained);
    rows.push_back(row);
  }
  if (gl_fragz_vs_depth || sl_fragz_vs_depth)
    rows.back().details.push_back(fmt("gl_FragCoord.z != stored depth: GL %" PRIu64
                                      " px, SL %" PRIu64 " px",
                                      gl_fragz_vs_depth, sl_fragz_vs_depth));
  Row flat;
  flat.scene = name + ": flat (bitwise)";
  flat.compared = flat_compared;
  flat.mismatches = flat_mismatch;
  flat.expectation = "exact";
  flat.ok = flat_mismatch == 0;
  if (flat_mismatch) flat.details.push_back("first: " + flat_example);
  rows.push_back(flat);
  if (const_compared) {
    Row row;
    row.scene = name + ": constant varying == constant";
    row.compared = const_compared;
    row.mismatches = sl_smooth_const + sl_noper_const;
    row.measure =
        fmt("inexact px: GL smooth %" PRIu64 ", noperspective %" PRIu64
            " (max |err| %.3g); SL smooth %" PRIu64 ", noperspective %" PRIu64,
            gl_smooth_const, gl_noper_const, gl_const_max, sl_smooth_const, sl_noper_const);
    row.expectation = "SL exact (GL_RULES); GL informational";
    row.ok = row.mismatches == 0;
    rows.push_back(row);
  }
  return rows;
}

// ---------------------------------------------------------------------------------------
// Geometry generators.
using WindowTriangle = std::array<std::array<double, 2>, 3>;

std::vector<Vertex> list_from_triangles(const std::vector<std::array<vec4, 3>>& triangles) {
  std::vector<Vertex> vertices;
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      vertices.push_back({triangles[t][k], vec4(0.0f), vec4(float(t + 1), 0.0f, 0.0f, 0.0f)});
  return vertices;
}

std::array<vec4, 3> clip_triangle(const WindowTriangle& t, double w = 1.0) {
  return {clip_from_window(t[0][0], t[0][1], 0.5, w), clip_from_window(t[1][0], t[1][1], 0.5, w),
          clip_from_window(t[2][0], t[2][1], 0.5, w)};
}

enum class Quantize { Grid, PixelCenter, PixelCorner, None };

double quantize(double v, Quantize q) {
  switch (q) {
    case Quantize::Grid:
      return std::round(v * 256.0) / 256.0;
    case Quantize::PixelCenter:
      return std::floor(v) + 0.5;
    case Quantize::PixelCorner:
      return std::round(v);
    case Quantize::None:
      return v;
  }
  return v;
}

// Triangles of random size (1/2 to 180 px) anywhere in [lo, hi]^2, random winding.
std::vector<WindowTriangle> random_triangles(Rng& rng, int count, Quantize q, double lo = 0.0,
                                             double hi = 256.0, double max_log2_size = 7.5) {
  std::vector<WindowTriangle> out;
  while (int(out.size()) < count) {
    const double cx = rng.range(lo, hi), cy = rng.range(lo, hi);
    const double size = std::exp2(rng.range(-1.0, max_log2_size));
    WindowTriangle t;
    for (auto& v : t) {
      v[0] = std::clamp(quantize(cx + size * rng.range(-1, 1), q), lo, hi);
      v[1] = std::clamp(quantize(cy + size * rng.range(-1, 1), q), lo, hi);
    }
    out.push_back(t);
  }
  return out;
}

// Right triangles with axis-aligned legs through pixel centres or on the grid.
std::vector<WindowTriangle> axis_aligned_triangles(Rng& rng, int count) {
  std::vector<WindowTriangle> out;
  while (int(out.size()) < count) {
    const bool centers = rng.coin(0.7);
    const double cx = centers ? rng.irange(2, 253) + 0.5 : rng.irange(512, 65024) / 256.0;
    const double cy = centers ? rng.irange(2, 253) + 0.5 : rng.irange(512, 65024) / 256.0;
    const double lx =
        (centers ? rng.irange(1, 40) : rng.irange(64, 10240) / 256.0) * (rng.coin() ? 1 : -1);
    const double ly =
        (centers ? rng.irange(1, 40) : rng.irange(64, 10240) / 256.0) * (rng.coin() ? 1 : -1);
    const double x1 = std::clamp(cx + lx, 0.0, 256.0), y1 = std::clamp(cy + ly, 0.0, 256.0);
    if (x1 == cx || y1 == cy) continue;
    out.push_back({{{cx, cy}, {x1, cy}, {cx, y1}}});
  }
  return out;
}

// Small triangles inside a 3x3 pixel box, vertices on the grid, many on pixel centres.
std::vector<WindowTriangle> small_triangles(Rng& rng, int count) {
  std::vector<WindowTriangle> out;
  while (int(out.size()) < count) {
    const double bx = rng.irange(1, 250), by = rng.irange(1, 250);
    WindowTriangle t;
    for (auto& v : t) {
      if (rng.coin(0.4)) {
        v[0] = bx + rng.irange(0, 2) + 0.5;
        v[1] = by + rng.irange(0, 2) + 0.5;
      } else {
        v[0] = bx + rng.irange(0, 3 * 256) / 256.0;
        v[1] = by + rng.irange(0, 3 * 256) / 256.0;
      }
    }
    out.push_back(t);
  }
  return out;
}

// Slivers: two far vertices on pixel centres, the third a few 1/256 off the line between
// them (or on it: zero area, which must draw nothing).
std::vector<WindowTriangle> sliver_triangles(Rng& rng, int count) {
  std::vector<WindowTriangle> out;
  while (int(out.size()) < count) {
    const double ax = rng.irange(1, 254) + 0.5, ay = rng.irange(1, 254) + 0.5;
    const double bx = rng.irange(1, 254) + 0.5, by = rng.irange(1, 254) + 0.5;
    if (ax == bx && ay == by) continue;
    const double f = rng.irange(1, 15) / 16.0;
    const int off = rng.irange(-4, 4);
    const double len = std::hypot(bx - ax, by - ay);
    const double nx = -(by - ay) / len, ny = (bx - ax) / len;
    const double cx = quantize(ax + f * (bx - ax) + nx * off / 256.0, Quantize::Grid);
    const double cy = quantize(ay + f * (by - ay) + ny * off / 256.0, Quantize::Grid);
    out.push_back({{{ax, ay}, {bx, by}, {cx, cy}}});
  }
  return out;
}

void shuffle_winding(Rng& rng, std::vector<WindowTriangle>& triangles) {
  for (auto& t : triangles)
    if (rng.coin()) std::swap(t[1], t[2]);
}

// A mesh of n x n quads of `cell` pixels, rotated by `angle` about `center`, each quad split
// along both diagonals into four triangles around its centre: every shared edge is drawn
// from both sides, so every pixel inside is hit exactly once.
std::vector<WindowTriangle> rotated_quad_grid(int n, double cell, double angle, double cx,
                                              double cy, Quantize q) {
  auto point = [&](double u, double v) {
    const double x = (u - n / 2.0) * cell, y = (v - n / 2.0) * cell;
    return std::array<double, 2>{quantize(cx + x * std::cos(angle) - y * std::sin(angle), q),
                                 quantize(cy + x * std::sin(angle) + y * std::cos(angle), q)};
  };
  std::vector<WindowTriangle> out;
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

Scene counting_scene(const std::string& name, const std::vector<std::array<vec4, 3>>& triangles,
                     bool one_draw_per_triangle = false) {
  Scene scene;
  scene.name = name;
  const std::vector<Vertex> vertices = list_from_triangles(triangles);
  if (one_draw_per_triangle) {
    for (size_t t = 0; t < triangles.size(); ++t) {
      DrawCall draw;
      draw.additive = true;
      draw.vertices.assign(vertices.begin() + 3 * t, vertices.begin() + 3 * t + 3);
      scene.draws.push_back(draw);
    }
  } else {
    DrawCall draw;
    draw.additive = true;
    draw.vertices = vertices;
    scene.draws.push_back(draw);
  }
  return scene;
}

// ---------------------------------------------------------------------------------------
// Case 1: coverage and the tie rule.
CaseReport case_coverage() {
  CaseReport report;
  report.title = "Case 1: coverage and tie rule (additive counting, no clipping)";
  Rng rng(1001);
  struct Family {
    std::string name;
    std::vector<WindowTriangle> triangles;
  };
  std::vector<Family> families;
  families.push_back(
      {"random, vertices on 1/256 grid", random_triangles(rng, 400, Quantize::Grid)});
  families.push_back(
      {"random, vertices on pixel centres", random_triangles(rng, 400, Quantize::PixelCenter)});
  families.push_back(
      {"random, vertices on pixel corners", random_triangles(rng, 400, Quantize::PixelCorner)});
  families.push_back({"random, vertices off the grid", random_triangles(rng, 400, Quantize::None)});
  families.push_back({"axis-aligned legs through centres", axis_aligned_triangles(rng, 600)});
  families.push_back({"small (3x3 px box)", small_triangles(rng, 3000)});
  families.push_back({"slivers (incl. zero area)", sliver_triangles(rng, 800)});
  for (Family& f : families) shuffle_winding(rng, f.triangles);

  TieStats all_ties;
  std::map<std::string, uint64_t> classes;
  uint64_t model_sl_mismatch = 0, model_lp_fma_mismatch = 0, model_lp_nofma_mismatch = 0;
  auto run = [&](const std::string& name, const std::vector<WindowTriangle>& window, bool per_draw,
                 int max_hits) {
    std::vector<std::array<vec4, 3>> clip;
    for (const auto& t : window) clip.push_back(clip_triangle(t));
    const Rendered r = render_both(counting_scene(name, clip, per_draw));
    report.rows.push_back(count_row(name, r, &clip, true, max_hits, &classes));
    TieStats ties;
    std::vector<int> counts;
    model_counts(clip, SnapModel::Shadelab, counts, &ties);
    for (int c = 0; c < kEdgeClasses; ++c) all_ties.on_edge[c] += ties.on_edge[c];
    all_ties.on_vertex += ties.on_vertex;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        model_sl_mismatch += counts[size_t(y) * kW + x] != r.sl.hits(x, y);
    lp_model_counts(clip, {0, 0, kW, kH}, counts);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        model_lp_fma_mismatch += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
    model_counts(clip, SnapModel::LlvmpipeNoFma, counts, nullptr);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        model_lp_nofma_mismatch += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
    report.rows.back().details.push_back("ties exercised: " + ties.summary());
  };
  for (const Family& f : families)
    run(f.name + fmt(" (%zu tris)", f.triangles.size()), f.triangles, false, 1 << 30);
  // Projective vertices (w in [0.5, 4]): window positions are no longer exact in float, so
  // the rounding of the viewport transform (fused on both sides) decides some snapped
  // positions.
  {
    Rng r3(1003);
    for (Quantize q : {Quantize::None, Quantize::Grid}) {
      auto window = random_triangles(r3, 400, q);
      shuffle_winding(r3, window);
      std::vector<std::array<vec4, 3>> clip;
      for (const auto& t : window)
        clip.push_back({clip_from_window(t[0][0], t[0][1], 0.5, r3.range(0.5, 4)),
                        clip_from_window(t[1][0], t[1][1], 0.5, r3.range(0.5, 4)),
                        clip_from_window(t[2][0], t[2][1], 0.5, r3.range(0.5, 4))});
      const std::string name = std::string("w in [0.5,4], ") +
                               (q == Quantize::None ? "off grid" : "grid") + " (400 tris)";
      const Rendered r = render_both(counting_scene(name, clip));
      report.rows.push_back(count_row(name, r, &clip, true, 1 << 30, &classes));
      std::vector<int> counts;
      model_counts(clip, SnapModel::Shadelab, counts, nullptr);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          model_sl_mismatch += counts[size_t(y) * kW + x] != r.sl.hits(x, y);
      lp_model_counts(clip, {0, 0, kW, kH}, counts);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          model_lp_fma_mismatch += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
      model_counts(clip, SnapModel::LlvmpipeNoFma, counts, nullptr);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          model_lp_nofma_mismatch += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
      report.rows.back().details.push_back(fmt(
          "snapped coordinates the fma decides (rounded twice they would differ): %" PRIu64
          " of %zu",
          snap_differences(clip, SnapModel::Shadelab, SnapModel::LlvmpipeNoFma), clip.size() * 6));
    }
  }

  // A viewport whose scale is not a power of two (241/2, 229/2): x_c/w * scale + offset
  // rounds, and whether it is fused (as llvmpipe and shadelab compute it) decides some
  // snapped vertices.
  {
    Rng r4(1004);
    const sl::Viewport vp{3, 5, 241, 229};
    for (double w_hi : {1.0, 4.0}) {
      std::vector<std::array<vec4, 3>> clip;
      while (clip.size() < 600) {
        std::array<vec4, 3> p;
        const double cx = r4.range(vp.x, vp.x + vp.width), cy = r4.range(vp.y, vp.y + vp.height);
        const double size = std::exp2(r4.range(0, 6.5));
        bool inside = true;
        for (auto& v : p) {
          const double x = cx + size * r4.range(-1, 1), y = cy + size * r4.range(-1, 1);
          inside = inside && x > vp.x && x < vp.x + vp.width && y > vp.y && y < vp.y + vp.height;
          v = clip_from_window(x, y, 0.5, w_hi == 1.0 ? 1.0 : r4.range(0.5, w_hi), vp);
        }
        if (inside) clip.push_back(p);
      }
      const std::string name =
          fmt("viewport (3,5,241,229), w %s, off grid (600)", w_hi == 1.0 ? "= 1" : "in [0.5,4]");
      Scene scene = counting_scene(name, clip);
      scene.viewport = vp;
      const Rendered r = render_both(scene);
      report.rows.push_back(count_row(name, r, &clip, true, 1 << 30, &classes, vp));
      Row& row = report.rows.back();
      std::vector<int> counts;
      uint64_t sl_model = 0, lp_fma = 0, lp_nofma = 0;
      model_counts(clip, SnapModel::Shadelab, counts, nullptr, vp);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) sl_model += counts[size_t(y) * kW + x] != r.sl.hits(x, y);
      lp_model_counts(clip, vp, counts);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) lp_fma += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
      model_counts(clip, SnapModel::LlvmpipeNoFma, counts, nullptr, vp);
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) lp_nofma += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
      row.details.insert(
          row.details.begin(),
          fmt("snapped coordinates the fma decides (rounded twice they would differ): %" PRIu64
              " of %zu; model vs image: shadelab %" PRIu64 " px, llvmpipe(fma) %" PRIu64
              " px, llvmpipe without fma %" PRIu64 " px",
              snap_differences(clip, SnapModel::Shadelab, SnapModel::LlvmpipeNoFma, vp),
              clip.size() * 6, sl_model, lp_fma, lp_nofma));
    }
  }
  // Constructed: a vertical edge whose x snaps, fused and rounded twice, to 256 i + 128
  // (pixel column i's centre, which ties go to) and 256 i + 129: a viewport transform that
  // rounded twice would flip the whole column, so both sides must fuse for it to match.
  {
    const sl::Viewport vp{3, 5, 241, 229};
    const float sx = 120.5f, ox = 123.5f;
    Rng r5(1005);
    for (int attempt = 0; attempt < 1 << 24; ++attempt) {
      const float w = r5.coin() ? 1.0f : float(r5.range(0.5, 4.0));
      const float xc = float(r5.range(-0.8, 0.6)) * w;
      const int32_t fused = snap(xc, 1.0f / w, sx, ox, SnapModel::Shadelab);
      const int32_t twice = snap(xc, 1.0f / w, sx, ox, SnapModel::LlvmpipeNoFma);
      if (std::abs(fused - twice) != 1 || (std::min(fused, twice) & 255) != 128) continue;
      const int column = std::min(fused, twice) >> 8;
      auto clip_y = [&](double y) {
        return float((y - (vp.y + vp.height / 2.0)) / (vp.height / 2.0) * w);
      };
      const float xr = float((column + 40.0 - ox) / sx * w);
      const std::vector<std::array<vec4, 3>> clip{
          {vec4(xc, clip_y(50), 0, w), vec4(xr, clip_y(100), 0, w), vec4(xc, clip_y(150), 0, w)}};
      const std::string name = "constructed: fma decides a snapped x";
      Scene scene = counting_scene(name, clip);
      scene.viewport = vp;
      const Rendered r = render_both(scene);
      Row row = count_row(name, r, &clip, true, 1 << 30, &classes, vp);
      std::vector<int> counts;
      model_counts(clip, SnapModel::LlvmpipeNoFma, counts, nullptr, vp);
      uint64_t twice_off = 0;
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) twice_off += counts[size_t(y) * kW + x] != r.gl.hits(x, y);
      row.details.insert(
          row.details.begin(),
          fmt("viewport (3,5,241,229); left edge x_c = %.9g, w = %.9g: fma(x_c * (1/w), 120.5, "
              "123.5) snaps to %d/256, (x_c * (1/w)) * 120.5 + 123.5 rounded twice to %d/256; "
              "column %d's centre is %d/256; rounded twice, %" PRIu64 " px would differ from GL",
              xc, w, fused, twice, column, column * 256 + 128, twice_off));
      report.rows.push_back(row);
      break;
    }
  }
  // One draw per triangle, to cover the per-draw path too.
  {
    Rng r2(1002);
    auto t = random_triangles(r2, 150, Quantize::PixelCenter, 0, 256, 6.0);
    shuffle_winding(r2, t);
    run("pixel centres, one draw per triangle (150)", t, true, 1 << 30);
  }
  // Meshes: every pixel inside is hit exactly once.
  struct Mesh {
    double angle, cx, cy;
    Quantize q;
    int n;
    double cell;
  };
  const std::vector<Mesh> meshes = {
      {0.0, 128.5, 128.5, Quantize::Grid, 4, 40.0},       // edges through pixel centres
      {M_PI / 4, 128.5, 128.5, Quantize::Grid, 4, 40.0},  // diagonals through centres
      {0.3, 128.0, 128.0, Quantize::Grid, 4, 44.0},
      {1.1, 127.3, 129.7, Quantize::None, 4, 44.0},
      {M_PI / 2, 128.5, 128.5, Quantize::PixelCenter, 8, 24.0},
      {0.0, 128.0, 128.0, Quantize::PixelCorner, 16, 12.0},
      {std::atan2(1.0, 2.0), 128.5, 128.5, Quantize::Grid, 6, 30.0},
  };
  for (const Mesh& m : meshes) {
    auto t = rotated_quad_grid(m.n, m.cell, m.angle, m.cx, m.cy, m.q);
    run(fmt("rotated quad grid %dx%d, %.3f rad, %s", m.n, m.n, m.angle,
            m.q == Quantize::Grid          ? "grid"
            : m.q == Quantize::None        ? "off-grid"
            : m.q == Quantize::PixelCenter ? "centres"
                                           : "corners"),
        t, false, 1);
  }
  report.notes.push_back("ties exercised over all scenes (pixel centres exactly on an edge): " +
                         all_ties.summary());
  report.notes.push_back(
      fmt("model check: shadelab model (fma viewport transform, x_w*256 snap, tie rule) vs "
          "shadelab: %" PRIu64 " px; llvmpipe model (fma viewport transform, (x_w-0.5)*256 "
          "snap, same tie rule) vs GL: %" PRIu64 " px; the same without fma in the viewport "
          "transform: %" PRIu64 " px",
          model_sl_mismatch, model_lp_fma_mismatch, model_lp_nofma_mismatch));
  for (const auto& [cls, n] : classes)
    report.notes.push_back(fmt("mismatch class: %s: %" PRIu64 " px", cls.c_str(), n));
  return report;
}

// ---------------------------------------------------------------------------------------
// Case 2: provoking vertex.
// The flat attribute of vertex k is (k + 1, random, random, random), so the flat value a
// pixel gets names the vertex that provoked it.
uint32_t expected_provoking(sl::Topology topology, sl::ProvokingVertex pv, uint32_t i) {  // 0-based
  const bool first = pv == sl::ProvokingVertex::First;
  switch (topology) {
    case sl::Topology::TriangleList:
      return first ? 3 * i : 3 * i + 2;
    case sl::Topology::TriangleStrip:
      return first ? i : i + 2;
    case sl::Topology::TriangleFan:
      return first ? i + 1 : i + 2;
  }
  return 0;
}

CaseReport case_provoking() {
  CaseReport report;
  report.title = "Case 2: provoking vertex (flat varying; FIRST and LAST conventions)";
  Rng rng(2001);
  auto flat_for = [&](uint32_t k) {
    return vec4(float(k + 1), float(rng.range(-1, 1)), float(rng.range(-1, 1)),
                float(rng.range(-1, 1)));
  };
  struct Geometry {
    std::string name;
    sl::Topology topology;
    std::vector<Vertex> vertices;
    bool exact_coverage;
  };
  std::vector<Geometry> geometries;
  {  // list: 8 x 8 cells, one random triangle each
    Geometry g{"list (64 triangles)", sl::Topology::TriangleList, {}, true};
    for (int cy = 0; cy < 8; ++cy)
      for (int cx = 0; cx < 8; ++cx) {
        std::array<vec4, 3> p;
        for (auto& v : p)
          v = clip_from_window(cx * 32 + 1 + rng.range(0, 30), cy * 32 + 1 + rng.range(0, 30),
                               rng.range(0.1, 0.9), 1.0);
        if (rng.coin()) std::swap(p[1], p[2]);
        for (const vec4& v : p) g.vertices.push_back({v, vec4(0.0f), vec4(0.0f)});
      }
    geometries.push_back(g);
  }
  auto strip = [&](double x0, double x1, double y0, double y1, int columns, double w,
                   double near_dip_z) {
    std::vector<Vertex> v;
    for (int k = 0; k <= columns; ++k) {
      const double x = x0 + (x1 - x0) * k / columns;
      const double jitter = rng.range(-2, 2);
      const double z_bottom =
          (near_dip_z != 0.0 && k == columns / 2) ? near_dip_z : rng.range(0.1, 0.9);
      v.push_back({clip_from_window(x + jitter, y0, z_bottom, w), vec4(0.0f), vec4(0.0f)});
      v.push_back({clip_from_window(x + (x1 - x0) / columns / 2, y1, rng.range(0.1, 0.9), w),
                   vec4(0.0f), vec4(0.0f)});
    }
    return v;
  };
  geometries.push_back({"strip (40 triangles)", sl::Topology::TriangleStrip,
                        strip(8, 248, 10, 70, 20, 1.0, 0.0), true});
  geometries.push_back({"strip, w = 2 (30 triangles)", sl::Topology::TriangleStrip,
                        strip(8, 248, 80, 120, 15, 2.0, 0.0), true});
  {  // fan: hub + 25 ring vertices over 330 degrees
    Geometry g{"fan (24 triangles)", sl::Topology::TriangleFan, {}, true};
    g.vertices.push_back({clip_from_window(128.3, 180.6, 0.5, 1.0), vec4(0.0f), vec4(0.0f)});
    for (int k = 0; k < 25; ++k) {
      const double a = k * (330.0 / 24.0) * M_PI / 180.0;
      g.vertices.push_back(
          {clip_from_window(128.3 + 70 * std::cos(a), 180.6 + 70 * std::sin(a) * 0.9,
                            rng.range(0.1, 0.9), 1.0),
           vec4(0.0f), vec4(0.0f)});
    }
    geometries.push_back(g);
  }
  // Partly off screen (piglit's flat-shaded strip off screen) and through the near plane:
  // the clipper must keep the original provoking vertex.
  geometries.push_back({"strip partly off screen (x in [-90,346])", sl::Topology::TriangleStrip,
                        strip(-90, 346, 130, 170, 16, 1.0, 0.0), false});
  geometries.push_back({"strip through the near plane", sl::Topology::TriangleStrip,
                        strip(8, 248, 200, 250, 12, 1.0, -0.6), false});
  {  // fan whose hub is behind the near plane
    Geometry g{"fan, hub behind the near plane", sl::Topology::TriangleFan, {}, false};
    g.vertices.push_back({vec4(-0.6f, -0.2f, -2.0f, 1.0f), vec4(0.0f), vec4(0.0f)});
    for (int k = 0; k < 9; ++k) {
      const double a = k * 35.0 * M_PI / 180.0;
      g.vertices.push_back(
          {clip_from_window(60 + 40 * std::cos(a), 100 + 40 * std::sin(a), 0.5, 1.0), vec4(0.0f),
           vec4(0.0f)});
    }
    geometries.push_back(g);
  }
  for (Geometry& g : geometries)
    for (uint32_t k = 0; k < g.vertices.size(); ++k) g.vertices[k].flat = flat_for(k);

  for (const Geometry& g : geometries)
    for (sl::ProvokingVertex pv : {sl::ProvokingVertex::First, sl::ProvokingVertex::Last}) {
      Scene scene;
      scene.name = g.name;
      DrawCall draw;
      draw.topology = g.topology;
      draw.provoking = pv;
      draw.vertices = g.vertices;
      scene.draws.push_back(draw);
      const Rendered r = render_both(scene);
      const std::string name = g.name + (pv == sl::ProvokingVertex::First ? " FIRST" : " LAST");
      const CoverageStats cov = compare_coverage(r);
      report.rows.push_back(coverage_row(name, cov, g.exact_coverage ? 0 : UINT64_MAX,
                                         g.exact_coverage ? "exact" : "informational (clipped)"));
      Row flat;
      flat.scene = name + ": flat value";
      flat.expectation = "exact, = table's vertex";
      uint64_t gl_off_table = 0, sl_off_table = 0;
      std::map<int, std::pair<int, int>> per_primitive;  // primitive -> (GL vertex, SL vertex)
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          if (r.gl.covered(x, y)) {
            const int prim = r.gl.primitive(x, y);
            const int vert = int(r.gl.at(2, x, y).x) - 1;
            if (uint32_t(vert) != expected_provoking(g.topology, pv, uint32_t(prim)))
              ++gl_off_table;
            per_primitive[prim].first = vert;
          }
          if (r.sl.covered(x, y)) {
            const int prim = r.sl.primitive(x, y);
            const int vert = int(r.sl.at(2, x, y).x) - 1;
            if (uint32_t(vert) != expected_provoking(g.topology, pv, uint32_t(prim)))
              ++sl_off_table;
            per_primitive[prim].second = vert;
          }
          if (!same_primitive(r, x, y)) continue;
          ++flat.compared;
          const vec4 gf = r.gl.at(2, x, y), sf = r.sl.at(2, x, y);
          if (std::memcmp(&gf, &sf, sizeof gf) != 0) {
            if (flat.mismatches++ < uint64_t(g_report_limit))
              flat.details.push_back(fmt("pixel (%d,%d) primitive %d: GL %s SL %s", x, y,
                                         r.gl.primitive(x, y), str(gf).c_str(), str(sf).c_str()));
          }
        }
      flat.measure =
          fmt("off the GL table: GL %" PRIu64 " px, SL %" PRIu64 " px", gl_off_table, sl_off_table);
      flat.ok = flat.mismatches == 0 && sl_off_table == 0;
      std::string pvs = "provoking vertex per primitive (GL/SL): ";
      int shown = 0;
      for (const auto& [prim, v] : per_primitive)
        if (shown++ < 8) pvs += fmt("%d:%d/%d ", prim, v.first, v.second);
      flat.details.push_back(pvs + (per_primitive.size() > 8 ? "..." : ""));
      report.rows.push_back(flat);
    }
  return report;
}

// ---------------------------------------------------------------------------------------
// Case 3: interpolation (smooth, noperspective, constant), gl_FragCoord.z/.w and depth.
// Each triangle lives in its own cell so no pixel is drawn twice; attr.w is constant over
// a triangle and repeated in flat.y (flat.z = 1 marks it) to check constant exactness.
Scene cells_scene(const std::string& name, Rng& rng, int cells, double w_lo, double w_hi,
                  bool grid_vertices, std::vector<std::array<vec4, 3>>* clip_out = nullptr) {
  Scene scene;
  scene.name = name;
  DrawCall draw;
  const double cell = double(kW) / cells;
  int t = 0;
  for (int cy = 0; cy < cells; ++cy)
    for (int cx = 0; cx < cells; ++cx, ++t) {
      const float constant = float(rng.range(-1, 1));
      std::array<vec4, 3> p;
      for (int k = 0; k < 3; ++k) {
        double x = cx * cell + 1 + rng.range(0, cell - 2),
               y = cy * cell + 1 + rng.range(0, cell - 2);
        if (grid_vertices) x = quantize(x, Quantize::Grid), y = quantize(y, Quantize::Grid);
        p[k] = clip_from_window(x, y, rng.range(0.02, 0.98), rng.range(w_lo, w_hi));
        draw.vertices.push_back({p[k],
                                 vec4(float(rng.range(-1, 1)), float(rng.range(-1, 1)),
                                      float(rng.range(-1, 1)), constant),
                                 vec4(float(t + 1), constant, 1.0f, 0.0f)});
      }
      if (clip_out) clip_out->push_back(p);
    }
  scene.draws.push_back(draw);
  return scene;
}

// Perspective projection (90 degree fov, square) of an eye-space point.
vec4 project(double x, double y, double z, double n = 0.5, double f = 10.0) {
  return vec4(float(x), float(y), float((f + n) / (n - f) * z + 2 * f * n / (n - f)), float(-z));
}

CaseReport case_interpolation() {
  CaseReport report;
  report.title = "Case 3: interpolation (w in [0.5, 4] per vertex), gl_FragCoord and depth";
  Rng rng(3001);
  std::vector<Scene> scenes;
  scenes.push_back(cells_scene("cells 8x8, w in [0.5,4]", rng, 8, 0.5, 4.0, false));
  scenes.push_back(cells_scene("cells 4x4, w in [0.5,4]", rng, 4, 0.5, 4.0, false));
  scenes.push_back(cells_scene("cells 8x8, w = 1, grid vertices", rng, 8, 1.0, 1.0, true));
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
    scenes.push_back(s);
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
    scenes.push_back(s);
  }
  for (const Scene& s : scenes) {
    const Rendered r = render_both(s);
    report.rows.push_back(coverage_row(s.name, compare_coverage(r), 0, "exact"));
    for (Row& row : value_rows(s.name, r, s, true)) report.rows.push_back(row);
  }
  return report;
}

// ---------------------------------------------------------------------------------------
// Case 4: facing and culling.
CaseReport case_facing() {
  CaseReport report;
  report.title = "Case 4: facing and culling (glFrontFace x glCullFace, gl_FrontFacing)";
  Rng rng(4001);
  DrawCall list;
  std::vector<bool> list_ccw;  // winding on screen of each list triangle
  for (int cy = 0; cy < 7; ++cy)
    for (int cx = 0; cx < 8; ++cx) {
      std::array<vec4, 3> p;
      for (auto& v : p)
        v = clip_from_window(cx * 32 + 1 + rng.range(0, 30), cy * 32 + 1 + rng.range(0, 30), 0.5,
                             rng.range(0.5, 3));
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
  for (sl::FrontFace ff : {sl::FrontFace::CounterClockwise, sl::FrontFace::Clockwise})
    for (sl::CullMode cull : {sl::CullMode::None, sl::CullMode::Back, sl::CullMode::Front,
                              sl::CullMode::FrontAndBack}) {
      Scene scene;
      const char* cull_name = cull == sl::CullMode::None    ? "none"
                              : cull == sl::CullMode::Back  ? "back"
                              : cull == sl::CullMode::Front ? "front"
                                                            : "front+back";
      scene.name =
          fmt("front %s, cull %s", ff == sl::FrontFace::CounterClockwise ? "CCW" : "CW", cull_name);
      // Each draw's primitive ids restart at 0: the strip is drawn second and distinguished by y.
      for (DrawCall d : {list, strip}) {
        d.front_face = ff;
        d.cull = cull;
        scene.draws.push_back(d);
      }
      const Rendered r = render_both(scene);
      report.rows.push_back(coverage_row(scene.name, compare_coverage(r), 0, "exact"));
      Row row;
      row.scene = scene.name + ": gl_FrontFacing";
      row.expectation = "exact";
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          if (!same_primitive(r, x, y)) continue;
          ++row.compared;
          if (r.gl.front(x, y) != r.sl.front(x, y) && row.mismatches++ < uint64_t(g_report_limit))
            row.details.push_back(fmt("pixel (%d,%d) primitive %d: GL %d SL %d", x, y,
                                      r.gl.primitive(x, y), r.gl.front(x, y), r.sl.front(x, y)));
        }
      // Facing against the rule: window-space signed area (> 0: CCW) with GL_CCW front.
      uint64_t gl_wrong = 0;
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          if (!r.gl.covered(x, y)) continue;
          const int prim = r.gl.primitive(x, y);
          const bool in_strip = y >= 224;
          std::array<vec4, 3> p;
          bool odd = false;
          if (in_strip) {
            for (int k = 0; k < 3; ++k) p[k] = strip.vertices[size_t(prim + k)].pos;
            odd = prim % 2 == 1;
          } else {
            for (int k = 0; k < 3; ++k) p[k] = list.vertices[size_t(3 * prim + k)].pos;
          }
          const FixedTriangle t = fix_triangle(p, SnapModel::Shadelab);
          const bool ccw = t.ccw != odd;
          const bool front = ccw == (ff == sl::FrontFace::CounterClockwise);
          if (front != r.gl.front(x, y)) ++gl_wrong;
        }
      row.measure =
          fmt("GL pixels whose facing contradicts the signed-area rule: %" PRIu64, gl_wrong);
      row.ok = row.mismatches == 0;
      report.rows.push_back(row);
    }
  return report;
}

// ---------------------------------------------------------------------------------------
// Case 5: near-plane (and far-plane) clipping.
// Triangles are built from NDC (s, t) inside a cell times w, so every point of the triangle,
// and of the clipped polygon, projects inside the cell: no x/y clipping, no overlap.
Scene clipped_cells_scene(const std::string& name, Rng& rng, int cells, bool near, bool far,
                          sl::ProvokingVertex pv) {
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
        draw.vertices.push_back({pos,
                                 vec4(float(rng.range(-1, 1)), float(rng.range(-1, 1)),
                                      float(rng.range(-1, 1)), constant),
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
Scene behind_eye_scene(Rng& rng, sl::ProvokingVertex pv) {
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
               vec4(float(rng.range(-1, 1)), float(rng.range(-1, 1)), float(rng.range(-1, 1)),
                    constant),
               vec4(float(3 * t + k + 1), constant, 1.0f, 0.0f)});
        ++t;
        break;
      }
    }
  scene.draws.push_back(draw);
  return scene;
}

CaseReport case_clipping() {
  CaseReport report;
  report.title = "Case 5: near/far-plane clipping (no x/y clipping; one triangle per cell)";
  Rng rng(5001);
  std::vector<Scene> scenes;
  for (sl::ProvokingVertex pv : {sl::ProvokingVertex::Last, sl::ProvokingVertex::First}) {
    const char* pvn = pv == sl::ProvokingVertex::First ? "FIRST" : "LAST";
    scenes.push_back(clipped_cells_scene(fmt("near plane 6x6 %s", pvn), rng, 6, true, false, pv));
    scenes.push_back(clipped_cells_scene(fmt("far plane 6x6 %s", pvn), rng, 6, false, true, pv));
    scenes.push_back(clipped_cells_scene(fmt("near+far 5x5 %s", pvn), rng, 5, true, true, pv));
    scenes.push_back(behind_eye_scene(rng, pv));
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
    scenes.push_back(s);
  }
  for (const Scene& s : scenes) {
    const Rendered r = render_both(s);
    const CoverageStats cov = compare_coverage(r);
    uint64_t covered = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) covered += r.gl.covered(x, y);
    // near-exact: at most 1 pixel per 2000 covered.
    report.rows.push_back(coverage_row(s.name, cov, covered / 2000,
                                       fmt("near-exact (<= %" PRIu64 ")", covered / 2000)));
    for (Row& row : value_rows(s.name, r, s, false)) report.rows.push_back(row);
  }
  return report;
}

// ---------------------------------------------------------------------------------------
// Case 6: triangles leaving the viewport (guard band vs float clipping), informational.
CaseReport case_viewport_exit() {
  CaseReport report;
  report.title =
      "Case 6: triangles leaving the viewport (informational: guard band vs clipping in float)";
  Rng rng(6001);
  struct Sub {
    std::string name;
    sl::Viewport vp;
    double radius, w_lo, w_hi;
    Quantize q;
  };
  const std::vector<Sub> subs = {
      {"radius <= 400 px, w = 1, grid", {0, 0, kW, kH}, 400, 1, 1, Quantize::Grid},
      {"radius <= 400 px, w in [0.5,2], off grid", {0, 0, kW, kH}, 400, 0.5, 2, Quantize::None},
      {"radius <= 2e4 px, w = 1, grid", {0, 0, kW, kH}, 2e4, 1, 1, Quantize::Grid},
      {"radius <= 1e6 px, w = 1, grid", {0, 0, kW, kH}, 1e6, 1, 1, Quantize::Grid},
      {"viewport (40,24,176,200), radius <= 300", {40, 24, 176, 200}, 300, 1, 1, Quantize::Grid},
  };
  std::map<std::string, uint64_t> classes;
  for (const Sub& sub : subs) {
    // Triangles around a random point of the viewport (angular gaps below pi keep it
    // inside), with vertices up to `radius` away: most cross the viewport's edges.
    std::vector<std::array<vec4, 3>> clip;
    while (clip.size() < 120) {
      const double px = sub.vp.x + rng.range(0, sub.vp.width),
                   py = sub.vp.y + rng.range(0, sub.vp.height);
      const double a0 = rng.range(0, 2 * M_PI), a1 = a0 + rng.range(0.5, 3.0),
                   a2 = a1 + rng.range(0.5, 3.0);
      if (a2 - a0 > 2 * M_PI - 0.5) continue;
      std::array<vec4, 3> p;
      int k = 0;
      for (double a : {a0, a1, a2}) {
        const double r = sub.radius * std::exp2(-rng.range(0, 4));
        const double x = quantize(px + r * std::cos(a), sub.q),
                     y = quantize(py + r * std::sin(a), sub.q);
        p[k++] = clip_from_window(x, y, 0.5, rng.range(sub.w_lo, sub.w_hi), sub.vp);
      }
      if (rng.coin()) std::swap(p[1], p[2]);
      clip.push_back(p);
    }
    Scene scene = counting_scene(sub.name, clip);
    scene.viewport = sub.vp;
    const Rendered r = render_both(scene);
    Row row = count_row(sub.name, r, &clip, false, 1 << 30, &classes, sub.vp);
    std::vector<int> clipped_model, unclipped_model;
    lp_model_counts(clip, sub.vp, clipped_model);
    model_counts(clip, SnapModel::LlvmpipeFma, unclipped_model, nullptr, sub.vp);
    uint64_t clipped_off = 0, unclipped_off = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const bool in_vp = x >= sub.vp.x && x < sub.vp.x + sub.vp.width && y >= sub.vp.y &&
                           y < sub.vp.y + sub.vp.height;
        clipped_off += clipped_model[size_t(y) * kW + x] != r.gl.hits(x, y);
        unclipped_off += (in_vp ? unclipped_model[size_t(y) * kW + x] : 0) != r.gl.hits(x, y);
      }
    row.details.insert(row.details.begin(),
                       fmt("llvmpipe model vs GL: with float x/y clipping %" PRIu64
                           " px, with a guard band instead %" PRIu64 " px",
                           clipped_off, unclipped_off));
    // Distance of each mismatching pixel to the viewport's border (0: the outermost ring).
    std::array<uint64_t, 4> by_distance{};
    uint64_t outside_vp = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        if (r.gl.hits(x, y) == r.sl.hits(x, y)) continue;
        const int d = std::min({x - sub.vp.x, sub.vp.x + sub.vp.width - 1 - x, y - sub.vp.y,
                                sub.vp.y + sub.vp.height - 1 - y});
        if (d < 0)
          ++outside_vp;
        else
          ++by_distance[std::min(d, 3)];
      }
    row.measure += fmt("; by distance to the viewport border: 0: %" PRIu64 ", 1: %" PRIu64
                       ", 2: %" PRIu64 ", >=3: %" PRIu64 ", outside: %" PRIu64,
                       by_distance[0], by_distance[1], by_distance[2], by_distance[3], outside_vp);
    if (outside_vp) row.ok = false;  // nothing may be drawn outside the viewport
    row.known = true;
    row.expectation =
        "KNOWN difference (llvmpipe clips x/y in float); nothing outside the viewport";
    report.rows.push_back(row);
    // The first differing triangle alone, as a minimal reproduction.
    if (&sub == &subs.front()) {
      const CountComparison c = compare_counts(r);
      const int t = c.pixels.empty() ? -1 : differing_triangle(r, c.pixels[0][0], c.pixels[0][1]);
      if (t >= 0) {
        const std::vector<std::array<vec4, 3>> one{clip[size_t(t)]};
        Scene single = counting_scene("single", one);
        single.viewport = sub.vp;
        const Rendered r1 = render_both(single);
        Row repro = count_row(fmt("  alone: triangle %d of the row above", t), r1, &one, false,
                              1 << 30, nullptr, sub.vp);
        repro.known = true;
        repro.expectation = "KNOWN difference";
        repro.details.insert(repro.details.begin(),
                             fmt("clip %s %s %s", str(one[0][0]).c_str(), str(one[0][1]).c_str(),
                                 str(one[0][2]).c_str()));
        report.rows.push_back(repro);
      }
    }
  }
  for (const auto& [cls, n] : classes)
    report.notes.push_back(fmt("mismatch class: %s: %" PRIu64 " px", cls.c_str(), n));
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  std::set<int> cases;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "-v") == 0)
      g_report_limit = 40;
    else
      cases.insert(std::atoi(argv[i]));
  }
  if (cases.empty()) cases = {1, 2, 3, 4, 5, 6};

  GlRenderer gl;
  std::string error;
  if (!gl.init(error)) {
    std::fprintf(stderr, "llvmpipe_check: cannot create an llvmpipe GL 4.5 core context: %s\n",
                 error.c_str());
    return 2;
  }
  g_gl = &gl;
  std::printf(
      "GL_RENDERER: %s\nGL_VERSION: %s\nframebuffer %dx%d, RGBA32F x4 + DEPTH_COMPONENT32F\n",
      gl.renderer().c_str(), gl.version().c_str(), kW, kH);

  bool all_ok = true;
  try {
    std::vector<CaseReport> reports;
    if (cases.count(1)) reports.push_back(case_coverage());
    if (cases.count(2)) reports.push_back(case_provoking());
    if (cases.count(3)) reports.push_back(case_interpolation());
    if (cases.count(4)) reports.push_back(case_facing());
    if (cases.count(5)) reports.push_back(case_clipping());
    if (cases.count(6)) reports.push_back(case_viewport_exit());
    for (const CaseReport& r : reports) {
      print_case(r);
      all_ok = all_ok && r.ok();
    }
    std::printf("\nsummary:");
    for (const CaseReport& r : reports)
      std::printf(" [%s: %s]", r.title.substr(0, r.title.find(':')).c_str(),
                  r.ok() ? "ok" : "FAIL");
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "llvmpipe_check: %s\n", e.what());
    return 1;
  }
  return all_ok ? 0 : 1;
}
