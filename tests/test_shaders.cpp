// The shading models (diffuse.h, phong.h, gooch.h) and the debug views (debug_views.h),
// checked against an independent double-precision evaluation: the reference below
// recomputes the clip, window and eye coordinates of the submitted vertices in double,
// interpolates with barycentrics it computes itself (screen-space, or perspective-correct
// b_i / w_i normalized) and evaluates each model's formula as written here; it never
// calls the shaders' float functions.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "reference_window.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/gooch.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/phong.h"

namespace shadelab {
namespace {

using shaders::GoochParameters;
using shaders::LightingTerms;
using shaders::ShadingUniforms;
using shaders::Sides;
using testing::cross;
using testing::WindowTriangle;

constexpr uint32_t kSize = 64;
const glm::vec4 kClearColor(-1000.0f);

// Tolerance of a lit colour (channels up to ~1.4) against the double reference. The
// vertices lie on the rasterizer's 1/256-pixel grid (vertex_at), so snapping moves them by
// float rounding only (~1e-5 pixel, a colour change below 1e-6), and what remains is float
// arithmetic: interpolation and normalization are good to a few ulps (~1e-6), and the
// specular power max(r.v, 0)^shininess multiplies r.v's relative error by the shininess
// (20 here): ~2e-5 at worst. The measured worst is below 1e-5. A wrong model is far
// outside: screen-space instead of perspective-correct interpolation, per-vertex instead
// of per-fragment evaluation or a normal left unnormalized each move colours by more
// than 1e-2 on these triangles.
constexpr double kColorTolerance = 1e-4;
// Gooch's highlight s_h = clamp(100 (r.v) - 97, 0, 1) has slope 100 in r.v, so r.v's few
// ulps (~2e-7) become ~2e-5 of s_h where it is between 0 and 1 (measured: 2.4e-5).
constexpr double kHighlightTolerance = 2e-4;
// Pixel centres at least this far inside a triangle are compared; the vertices are
// 1e-5 pixel from where the reference puts them, so coverage there is certain.
constexpr double kInteriorMargin = 0.25;

bool same_bits(float a, float b) {
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
}
bool same_bits(const glm::vec4& a, const glm::vec4& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z) && same_bits(a.w, b.w);
}

// ---- Scenes ----

struct Vertex {
  glm::vec3 position;     // attribute 0, object space
  glm::vec3 normal;       // attribute 1, object space
  glm::vec3 barycentric;  // attribute 2: the corner's (1, 0, 0), (0, 1, 0) or (0, 0, 1)
};
using Triangle = std::array<Vertex, 3>;  // submission order

struct Scene {
  ShadingUniforms uniforms;
  std::vector<Triangle> triangles;
};

glm::mat4 test_projection() {
  return glm::perspective(glm::radians(50.0f), 1.0f, 0.5f, 20.0f);
}

// Rotation, non-uniform scale and translation, so that normals need the normal matrix.
glm::mat4 test_model_view(const glm::vec3& scale = glm::vec3(1.0f, 1.5f, 0.75f)) {
  return glm::translate(glm::mat4(1.0f), glm::vec3(0.3f, -0.2f, -1.0f)) *
         glm::rotate(glm::mat4(1.0f), 0.6f, glm::normalize(glm::vec3(1.0f, 2.0f, 0.5f))) *
         glm::scale(glm::mat4(1.0f), scale);
}

ShadingUniforms test_uniforms(
    const glm::mat4& model_view = test_model_view(),
    shaders::NormalMatrixMode mode = shaders::NormalMatrixMode::InverseTranspose) {
  ShadingUniforms u = shaders::make_shading_uniforms(model_view, test_projection(), mode);
  u.light.position = glm::vec4(1.0f, 1.5f, 1.0f, 1.0f);
  u.light.La = glm::vec3(0.2f, 0.15f, 0.1f);
  u.light.Ld = glm::vec3(0.9f, 0.85f, 0.8f);
  u.light.Ls = glm::vec3(1.0f, 1.0f, 0.9f);
  u.material.Ka = glm::vec3(0.5f, 0.6f, 0.7f);
  u.material.Kd = glm::vec3(0.8f, 0.5f, 0.3f);
  u.material.Ks = glm::vec3(0.6f, 0.6f, 0.5f);
  u.material.shininess = 20.0f;
  return u;
}

// The eye-space point that test_projection() puts at window position `window` (pixels)
// at eye-space distance `distance`.
glm::dvec3 eye_point(glm::dvec2 window, double distance) {
  const glm::dmat4 projection(test_projection());
  const glm::dvec2 ndc = window * (2.0 / kSize) - 1.0;
  // glm::perspective's clip w is -z_eye, and clip z is P[2][2] z_eye + P[3][2].
  const glm::dvec4 clip(ndc * distance, projection[2][2] * -distance + projection[3][2], distance);
  const glm::dvec4 eye = glm::inverse(projection) * clip;
  return glm::dvec3(eye) / eye.w;
}

// The vertex that `model_view` and test_projection() put at window position `window`
// (pixels; multiples of 1/256, the rasterizer's subpixel grid, so that snapping does not
// move it) at eye-space distance `distance`, with eye-space normal direction `eye_normal`:
// the object-space normal is transpose(M) eye_normal (M the upper-left 3x3 of
// model_view), which the inverse transpose of M takes back to eye_normal.
Vertex vertex_at(const glm::mat4& model_view, glm::dvec2 window, double distance,
                 glm::dvec3 eye_normal, int corner) {
  const glm::dvec4 object =
      glm::inverse(glm::dmat4(model_view)) * glm::dvec4(eye_point(window, distance), 1.0);
  const glm::dvec3 normal = glm::transpose(glm::dmat3(glm::dmat4(model_view))) * eye_normal;
  glm::vec3 barycentric(0.0f);
  barycentric[corner] = 1.0f;
  return {glm::vec3(glm::dvec3(object) / object.w), glm::vec3(glm::normalize(normal)), barycentric};
}

struct VertexPlacement {
  glm::dvec2 window;
  double distance;
  glm::dvec3 eye_normal;
};

Triangle place(const glm::mat4& model_view, const std::array<VertexPlacement, 3>& corners) {
  Triangle t;
  for (int i = 0; i < 3; ++i)
    t[i] = vertex_at(model_view, corners[i].window, corners[i].distance, corners[i].eye_normal, i);
  return t;
}

// Counter-clockwise on screen (front-facing), eye distances 1.5 to 5 (perspective
// matters), normals facing the viewer and spread enough to move a specular highlight
// across the triangle.
const std::array<VertexPlacement, 3> kFrontCorners{{
    {{4, 4}, 1.5, {-0.3, -0.2, 1.0}},
    {{60, 8}, 3.0, {0.5, 0.0, 1.0}},
    {{16, 60}, 5.0, {0.0, 0.6, 0.8}},
}};
// Clockwise on screen (back-facing), normals pointing away from the viewer and from the
// light: the back of a surface, seen through a hole in the mesh.
const std::array<VertexPlacement, 3> kBackCorners{{
    {{4, 4}, 1.5, {0.3, -0.2, -1.0}},
    {{16, 60}, 5.0, {-0.2, 0.1, -0.9}},
    {{60, 8}, 3.0, {-0.5, -0.3, -1.0}},
}};

Scene front_scene(const ShadingUniforms& u = test_uniforms()) {
  return {u, {place(u.model_view, kFrontCorners)}};
}
Scene back_scene(const ShadingUniforms& u = test_uniforms()) {
  return {u, {place(u.model_view, kBackCorners)}};
}

// ---- Drawing ----

template <class S>
Framebuffer draw(const Scene& scene, PipelineState state = {},
                 const glm::vec4& clear_color = kClearColor) {
  std::vector<float> positions, normals, barycentrics;
  for (const Triangle& triangle : scene.triangles) {
    for (const Vertex& v : triangle) {
      positions.insert(positions.end(), {v.position.x, v.position.y, v.position.z});
      normals.insert(normals.end(), {v.normal.x, v.normal.y, v.normal.z});
      barycentrics.insert(barycentrics.end(), {v.barycentric.x, v.barycentric.y, v.barycentric.z});
    }
  }
  const std::array<VertexAttribute, 3> attributes{
      VertexAttribute{positions, 3}, VertexAttribute{normals, 3}, VertexAttribute{barycentrics, 3}};
  DrawInput input;
  input.attributes = attributes;
  input.count = uint32_t(3 * scene.triangles.size());
  Framebuffer framebuffer(kSize, kSize, {.color_attachments = 1, .primitive_id = true});
  framebuffer.clear_color(clear_color);
  Renderer renderer({.threads = 1});
  renderer.draw<S>(framebuffer, state, input, scene.uniforms);
  return framebuffer;
}

// ---- The reference, in double precision ----

struct ReferenceVertex {
  glm::dvec4 clip;
  glm::dvec3 object_position;
  glm::dvec3 eye_position;
  glm::dvec3 eye_normal;  // unit
};

glm::dmat3 inverse_transpose(const glm::mat4& m) {
  return glm::transpose(glm::inverse(glm::dmat3(glm::dmat4(m))));
}

ReferenceVertex reference_vertex(const Vertex& v, const ShadingUniforms& u) {
  const glm::dvec4 p(glm::dvec3(v.position), 1.0);
  ReferenceVertex r;
  r.clip = glm::dmat4(u.model_view_projection) * p;
  r.object_position = glm::dvec3(v.position);
  r.eye_position = glm::dvec3(glm::dmat4(u.model_view) * p);
  r.eye_normal = glm::normalize(inverse_transpose(u.model_view) * glm::dvec3(v.normal));
  return r;
}

struct Weights {
  std::array<double, 3> screen;       // b_i: noperspective
  std::array<double, 3> perspective;  // (b_i / w_i) / sum_j (b_j / w_j): smooth
};

template <class T>
T interpolate(const std::array<double, 3>& weights, const std::array<T, 3>& values) {
  return weights[0] * values[0] + weights[1] * values[1] + weights[2] * values[2];
}

// One triangle as docs/gl-rules.md maps it to the window: the viewport is the whole
// framebuffer and the depth range [near_value, far_value].
class ReferenceTriangle {
 public:
  ReferenceTriangle(const Triangle& triangle, const ShadingUniforms& u, double near_value = 0,
                    double far_value = 1) {
    for (int i = 0; i < 3; ++i) {
      vertex_[i] = reference_vertex(triangle[i], u);
      const glm::dvec4& clip = vertex_[i].clip;
      window_[i] = (glm::dvec2(clip) / clip.w + 1.0) * (kSize / 2.0);
      window_depth_[i] =
          (far_value - near_value) / 2 * (clip.z / clip.w) + (near_value + far_value) / 2;
    }
    twice_area_ = cross(window_[1] - window_[0], window_[2] - window_[0]);
  }

  const ReferenceVertex& vertex(int i) const { return vertex_[i]; }
  bool counter_clockwise() const { return twice_area_ > 0; }

  // Screen-space barycentrics (reference_window.h).
  std::array<double, 3> barycentrics(double px, double py) const {
    return WindowTriangle{window_}.barycentrics(px, py);
  }
  Weights weights(double px, double py) const {
    Weights w;
    w.screen = barycentrics(px, py);
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += w.perspective[i] = w.screen[i] / vertex_[i].clip.w;
    for (double& p : w.perspective) p /= sum;
    return w;
  }
  // Distance in pixels from (px, py) to the nearest edge; positive inside.
  double edge_distance(double px, double py) const {
    return WindowTriangle{window_}.edge_distance(px, py);
  }
  // gl_FragCoord.z: linear in screen space.
  double window_depth(const Weights& w) const { return interpolate(w.screen, window_depth_); }

  std::array<glm::dvec3, 3> eye_positions() const {
    return {vertex_[0].eye_position, vertex_[1].eye_position, vertex_[2].eye_position};
  }
  std::array<glm::dvec3, 3> eye_normals() const {
    return {vertex_[0].eye_normal, vertex_[1].eye_normal, vertex_[2].eye_normal};
  }

 private:
  std::array<ReferenceVertex, 3> vertex_;
  std::array<glm::dvec2, 3> window_;
  std::array<double, 3> window_depth_;
  double twice_area_ = 0;
};

std::vector<ReferenceTriangle> reference_of(const Scene& scene) {
  std::vector<ReferenceTriangle> triangles;
  for (const Triangle& t : scene.triangles) triangles.emplace_back(t, scene.uniforms);
  return triangles;
}

// ---- The models, in double, as the cookbook and RTR write them ----

using DoubleModel = std::function<glm::dvec3(const glm::dvec3& position, const glm::dvec3& n)>;

glm::dvec3 light_position(const ShadingUniforms& u) {
  return glm::dvec3(glm::vec3(u.light.position));
}

// Ld Kd max(s.n, 0).
DoubleModel diffuse_model(const ShadingUniforms& u) {
  return [u](const glm::dvec3& p, const glm::dvec3& n) {
    const glm::dvec3 s = glm::normalize(light_position(u) - p);
    return glm::dvec3(u.light.Ld) * glm::dvec3(u.material.Kd) * std::max(glm::dot(s, n), 0.0);
  };
}

// La Ka + Ld Kd max(s.n, 0) + Ls Ks max(r.v, 0)^shininess (where s.n > 0), term by term.
DoubleModel phong_model(const ShadingUniforms& u) {
  return [u](const glm::dvec3& p, const glm::dvec3& n) {
    const glm::dvec3 s = glm::normalize(light_position(u) - p);
    const glm::dvec3 v = glm::normalize(-p);
    const double s_dot_n = glm::dot(s, n);
    const glm::dvec3 r = -s + 2.0 * s_dot_n * n;  // reflect(-s, n)
    glm::dvec3 color(0.0);
    if (u.terms.ambient) color += glm::dvec3(u.light.La) * glm::dvec3(u.material.Ka);
    if (u.terms.diffuse)
      color += glm::dvec3(u.light.Ld) * glm::dvec3(u.material.Kd) * std::max(s_dot_n, 0.0);
    if (u.terms.specular && s_dot_n > 0)
      color += glm::dvec3(u.light.Ls) * glm::dvec3(u.material.Ks) *
               std::pow(std::max(glm::dot(r, v), 0.0), double(u.material.shininess));
    return color;
  };
}

// RTR's s_h = clamp(100 (r.v) - 97, 0, 1).
double gooch_highlight(const ShadingUniforms& u, const glm::dvec3& p, const glm::dvec3& n) {
  const glm::dvec3 s = glm::normalize(light_position(u) - p);
  const glm::dvec3 r = -s + 2.0 * glm::dot(s, n) * n;
  return std::clamp(100.0 * glm::dot(r, glm::normalize(-p)) - 97.0, 0.0, 1.0);
}

// t = (1 + n.s) / 2 between k_cool = cool + alpha Kd and k_warm = warm + beta Kd, then the
// highlight mixed in when enabled.
DoubleModel gooch_model(const ShadingUniforms& u) {
  return [u](const glm::dvec3& p, const glm::dvec3& n) {
    const GoochParameters& g = u.gooch;
    const glm::dvec3 s = glm::normalize(light_position(u) - p);
    const double t = (1.0 + glm::dot(n, s)) / 2.0;
    const glm::dvec3 kd(u.material.Kd);
    const glm::dvec3 cool = glm::dvec3(g.cool) + double(g.alpha) * kd;
    const glm::dvec3 warm = glm::dvec3(g.warm) + double(g.beta) * kd;
    const glm::dvec3 color = t * warm + (1.0 - t) * cool;
    if (!g.highlight) return color;
    const double s_h = gooch_highlight(u, p, n);
    return s_h * glm::dvec3(g.highlight_color) + (1.0 - s_h) * color;
  };
}

// What a pixel should show, from its triangle's reference and its weights.
using Expectation = std::function<glm::dvec3(const ReferenceTriangle&, const Weights&)>;

// Per fragment: the model at the interpolated eye position with the interpolated and
// renormalized normal, reversed for a two-sided shader's back face.
Expectation per_fragment(DoubleModel model, bool reverse_normal = false) {
  return [model, reverse_normal](const ReferenceTriangle& t, const Weights& w) {
    const glm::dvec3 position = interpolate(w.perspective, t.eye_positions());
    const glm::dvec3 n = glm::normalize(interpolate(w.perspective, t.eye_normals()));
    return model(position, reverse_normal ? -n : n);
  };
}

// Per vertex: the model at each vertex, the colours interpolated as `color` says; flat
// takes vertex `provoking`'s colour.
glm::dvec3 vertex_color(const DoubleModel& model, const ReferenceTriangle& t, int i,
                        bool reverse_normal) {
  const glm::dvec3 n = t.vertex(i).eye_normal;
  return model(t.vertex(i).eye_position, reverse_normal ? -n : n);
}
Expectation per_vertex(DoubleModel model, Qualifier color = Qualifier::Smooth,
                       bool reverse_normal = false, int provoking = 2) {
  return [=](const ReferenceTriangle& t, const Weights& w) {
    const std::array<glm::dvec3, 3> colors{vertex_color(model, t, 0, reverse_normal),
                                           vertex_color(model, t, 1, reverse_normal),
                                           vertex_color(model, t, 2, reverse_normal)};
    // Single-sample frames: centroid and sample are the centre.
    switch (interpolation_of(color)) {
      case Qualifier::Smooth:
        return interpolate(w.perspective, colors);
      case Qualifier::NoPerspective:
        return interpolate(w.screen, colors);
      case Qualifier::Flat:
      case Qualifier::Centroid:
      case Qualifier::NoPerspectiveCentroid:
      case Qualifier::Sample:
      case Qualifier::NoPerspectiveSample:
        break;
    }
    return colors[provoking];
  };
}

// ---- Comparing ----

// Over every pixel at least kInteriorMargin inside one of the scene's triangles: the
// worst channel error against the expectation (NaN counts as worse than anything), and
// the pixels left unwritten or with alpha other than 1.
struct Comparison {
  uint64_t pixels = 0;
  uint64_t unwritten = 0;
  uint64_t alpha_not_one = 0;
  double worst = 0;
  uint32_t x = 0, y = 0;
  int channel = -1;
  double expected = 0, actual = 0;

  void add(const glm::dvec3& expected_color, const glm::vec4& color, uint32_t px, uint32_t py) {
    ++pixels;
    if (same_bits(color, kClearColor)) ++unwritten;
    if (color.w != 1.0f) ++alpha_not_one;
    for (int c = 0; c < 3; ++c) {
      double error = std::fabs(double(color[c]) - expected_color[c]);
      if (std::isnan(error)) error = std::numeric_limits<double>::infinity();
      if (error > worst || channel < 0) {
        worst = error;
        x = px;
        y = py;
        channel = c;
        expected = expected_color[c];
        actual = color[c];
      }
    }
  }
  std::string where() const {
    std::ostringstream text;
    text.precision(9);
    text << "worst at pixel (" << x << ", " << y << ") channel " << channel << ": expected "
         << expected << ", got " << actual;
    return text.str();
  }
};

// Calls f(triangle, weights, x, y) for every pixel at least kInteriorMargin inside one
// of `triangles`.
template <class F>
void for_interior_pixels(const std::vector<ReferenceTriangle>& triangles, F&& f) {
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      for (const ReferenceTriangle& t : triangles) {
        if (t.edge_distance(x + 0.5, y + 0.5) < kInteriorMargin) continue;
        f(t, t.weights(x + 0.5, y + 0.5), x, y);
      }
    }
  }
}

Comparison compare(const Framebuffer& framebuffer, const Scene& scene,
                   const Expectation& expected) {
  Comparison comparison;
  for_interior_pixels(reference_of(scene),
                      [&](const ReferenceTriangle& t, const Weights& w, uint32_t x, uint32_t y) {
                        comparison.add(expected(t, w), framebuffer.color(x, y), x, y);
                      });
  return comparison;
}

// The front and back triangles have 1494 interior pixels each; the minimum keeps a change
// of the scenes from leaving little to compare.
constexpr uint64_t kMinInteriorPixels = 1200;

void expect_matches(const Comparison& c, double tolerance,
                    uint64_t min_pixels = kMinInteriorPixels) {
  EXPECT_LE(c.worst, tolerance) << c.where();
  EXPECT_EQ(c.unwritten, 0u);
  EXPECT_EQ(c.alpha_not_one, 0u);
  EXPECT_GE(c.pixels, min_pixels);
}

template <class S>
void expect_shader_matches(const Scene& scene, const Expectation& expected,
                           double tolerance = kColorTolerance) {
  expect_matches(compare(draw<S>(scene), scene, expected), tolerance);
}

// The largest channel difference between two expectations over the scene's interior:
// how far apart two models are, so that a test can show it tells them apart.
double largest_difference(const Scene& scene, const Expectation& a, const Expectation& b) {
  double largest = 0;
  for_interior_pixels(reference_of(scene),
                      [&](const ReferenceTriangle& t, const Weights& w, uint32_t, uint32_t) {
                        const glm::dvec3 d = glm::abs(a(t, w) - b(t, w));
                        largest = std::max({largest, d.x, d.y, d.z});
                      });
  return largest;
}

// ---- Diffuse, Phong and Gooch against the double reference ----

TEST(LightingShaders, ModelsOfTheTestSceneAreDistinguishable) {
  // The tolerances above only mean something if the cases they separate differ by much
  // more on this scene.
  const Scene scene = front_scene();
  const ShadingUniforms& u = scene.uniforms;
  for (const DoubleModel& model : {diffuse_model(u), phong_model(u), gooch_model(u)}) {
    EXPECT_GT(largest_difference(scene, per_fragment(model), per_vertex(model)), 2e-2);
    EXPECT_GT(largest_difference(scene, per_vertex(model, Qualifier::Smooth),
                                 per_vertex(model, Qualifier::NoPerspective)),
              2e-2);
  }
  // Interpolating the eye position without perspective correction, or not renormalizing
  // the normal, also shows.
  const DoubleModel phong = phong_model(u);
  const Expectation screen_space = [&](const ReferenceTriangle& t, const Weights& w) {
    return phong(interpolate(w.screen, t.eye_positions()),
                 glm::normalize(interpolate(w.screen, t.eye_normals())));
  };
  const Expectation unnormalized = [&](const ReferenceTriangle& t, const Weights& w) {
    return phong(interpolate(w.perspective, t.eye_positions()),
                 interpolate(w.perspective, t.eye_normals()));
  };
  EXPECT_GT(largest_difference(scene, per_fragment(phong), screen_space), 2e-2);
  EXPECT_GT(largest_difference(scene, per_fragment(phong), unnormalized), 2e-2);
}

TEST(LightingShaders, DiffuseMatchesDoubleReference) {
  const Scene scene = front_scene();
  const DoubleModel model = diffuse_model(scene.uniforms);
  {
    SCOPED_TRACE("per fragment");
    expect_shader_matches<shaders::DiffusePerFragmentShader<>>(scene, per_fragment(model));
  }
  {
    SCOPED_TRACE("per vertex, smooth");
    expect_shader_matches<shaders::DiffusePerVertexShader<>>(scene, per_vertex(model));
  }
  {
    SCOPED_TRACE("per vertex, noperspective");
    expect_shader_matches<shaders::DiffusePerVertexShader<Sides::One, Qualifier::NoPerspective>>(
        scene, per_vertex(model, Qualifier::NoPerspective));
  }
}

TEST(LightingShaders, PhongMatchesDoubleReference) {
  const Scene scene = front_scene();
  const DoubleModel model = phong_model(scene.uniforms);
  {
    SCOPED_TRACE("per fragment");
    expect_shader_matches<shaders::PhongPerFragmentShader<>>(scene, per_fragment(model));
  }
  {
    SCOPED_TRACE("per vertex, smooth");
    expect_shader_matches<shaders::PhongPerVertexShader<>>(scene, per_vertex(model));
  }
  {
    SCOPED_TRACE("per vertex, noperspective");
    expect_shader_matches<shaders::PhongPerVertexShader<Sides::One, Qualifier::NoPerspective>>(
        scene, per_vertex(model, Qualifier::NoPerspective));
  }
}

TEST(LightingShaders, GoochMatchesDoubleReferenceWithAndWithoutHighlight) {
  for (const bool highlight : {false, true}) {
    SCOPED_TRACE(highlight ? "with highlight" : "without highlight");
    ShadingUniforms u = test_uniforms();
    u.gooch.highlight = highlight;
    u.gooch.highlight_color = glm::vec3(1.0f, 0.95f, 0.8f);
    const Scene scene = front_scene(u);
    const DoubleModel model = gooch_model(u);
    const double tolerance = highlight ? kHighlightTolerance : kColorTolerance;
    {
      SCOPED_TRACE("per fragment");
      expect_shader_matches<shaders::GoochPerFragmentShader<>>(scene, per_fragment(model),
                                                               tolerance);
    }
    {
      SCOPED_TRACE("per vertex, smooth");
      expect_shader_matches<shaders::GoochPerVertexShader<>>(scene, per_vertex(model), tolerance);
    }
  }
}

TEST(LightingShaders, GoochPerVertexHighlightAtTheVertices) {
  // Normals chosen so that r.v is 0.975 at vertex 0 (s_h = 1/2) and 1 at vertex 1
  // (s_h = 1): with n at angle beta from s towards v in their plane, r is at 2 beta and
  // r.v = cos(2 beta - angle(s, v)).
  ShadingUniforms u = test_uniforms();
  u.gooch.highlight = true;
  u.gooch.highlight_color = glm::vec3(1.0f, 0.95f, 0.8f);
  std::array<VertexPlacement, 3> corners = kFrontCorners;
  const std::array<double, 2> r_dot_v{0.975, 1.0};
  for (int i = 0; i < 2; ++i) {
    const glm::dvec3 p = eye_point(corners[i].window, corners[i].distance);
    const glm::dvec3 s = glm::normalize(light_position(u) - p), v = glm::normalize(-p);
    const glm::dvec3 towards_v = glm::normalize(v - glm::dot(s, v) * s);
    const double beta = (std::acos(glm::dot(s, v)) + std::acos(r_dot_v[i])) / 2;
    corners[i].eye_normal = std::cos(beta) * s + std::sin(beta) * towards_v;
  }
  const Scene scene{u, {place(u.model_view, corners)}};
  const ReferenceTriangle reference(scene.triangles[0], u);
  // The vertices are stored in float: r.v moves by ~1e-8, s_h by 100 times that.
  EXPECT_NEAR(gooch_highlight(u, reference.vertex(0).eye_position, reference.vertex(0).eye_normal),
              0.5, 1e-4);
  EXPECT_EQ(gooch_highlight(u, reference.vertex(1).eye_position, reference.vertex(1).eye_normal),
            1.0);
  EXPECT_EQ(gooch_highlight(u, reference.vertex(2).eye_position, reference.vertex(2).eye_normal),
            0.0);
  expect_shader_matches<shaders::GoochPerVertexShader<>>(scene, per_vertex(gooch_model(u)),
                                                         kHighlightTolerance);
}

TEST(LightingShaders, GoochHighlightCoversPartOfTheTriangle) {
  // The highlight test above means something only if s_h is 1 somewhere, between 0 and 1
  // elsewhere and 0 on most of the triangle; and then the two images differ there.
  ShadingUniforms u = test_uniforms();
  const Scene scene = front_scene(u);
  uint64_t full = 0, partial = 0, none = 0;
  for_interior_pixels(reference_of(scene), [&](const ReferenceTriangle& t, const Weights& w,
                                               uint32_t, uint32_t) {
    const double s_h = gooch_highlight(u, interpolate(w.perspective, t.eye_positions()),
                                       glm::normalize(interpolate(w.perspective, t.eye_normals())));
    (s_h == 1 ? full : s_h > 0 ? partial : none) += 1;
  });
  EXPECT_GT(full, 10u);
  EXPECT_GT(partial, 10u);
  EXPECT_GT(none, full + partial);

  const Framebuffer plain = draw<shaders::GoochPerFragmentShader<>>(scene);
  u.gooch.highlight = true;
  const Framebuffer highlighted = draw<shaders::GoochPerFragmentShader<>>(front_scene(u));
  uint64_t brighter = 0;
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < kSize; ++x)
      if (highlighted.color(x, y).x > plain.color(x, y).x + 0.1f) ++brighter;
  EXPECT_GT(brighter, 10u);
}

// ---- Phong's terms ----

TEST(LightingShaders, PhongTermsSwitchEachTermOff) {
  for (int mask = 0; mask < 8; ++mask) {
    ShadingUniforms u = test_uniforms();
    u.terms = LightingTerms{(mask & 1) != 0, (mask & 2) != 0, (mask & 4) != 0};
    SCOPED_TRACE(::testing::Message() << "ambient " << u.terms.ambient << ", diffuse "
                                      << u.terms.diffuse << ", specular " << u.terms.specular);
    const Scene scene = front_scene(u);
    const DoubleModel model = phong_model(u);
    {
      SCOPED_TRACE("per fragment");
      expect_shader_matches<shaders::PhongPerFragmentShader<>>(scene, per_fragment(model));
    }
    {
      SCOPED_TRACE("per vertex");
      expect_shader_matches<shaders::PhongPerVertexShader<>>(scene, per_vertex(model));
    }
  }
}

TEST(LightingShaders, PhongAmbientOnlyIsExactlyLaKa) {
  ShadingUniforms u = test_uniforms();
  u.terms = LightingTerms{true, false, false};
  const Scene scene = front_scene(u);
  // La Ka of floats: the double product of two floats is exact, so rounding it to float
  // gives the float product, which is what a shader must output everywhere (a constant
  // varying interpolates exactly).
  glm::vec4 expected(1.0f);
  for (int c = 0; c < 3; ++c) expected[c] = float(double(u.light.La[c]) * double(u.material.Ka[c]));
  for (const Framebuffer& image : {draw<shaders::PhongPerFragmentShader<>>(scene),
                                   draw<shaders::PhongPerVertexShader<>>(scene)}) {
    uint64_t pixels = 0, wrong = 0;
    for_interior_pixels(reference_of(scene),
                        [&](const ReferenceTriangle&, const Weights&, uint32_t x, uint32_t y) {
                          ++pixels;
                          if (!same_bits(image.color(x, y), expected)) ++wrong;
                        });
    EXPECT_GE(pixels, kMinInteriorPixels);
    EXPECT_EQ(wrong, 0u);
  }
}

TEST(LightingShaders, PhongDiffuseOnlyHasNoSpecular) {
  // Diffuse only is exactly the Lambert term, and the full model is brighter than ambient
  // plus diffuse by a clear highlight somewhere, so the specular term is really absent.
  ShadingUniforms u = test_uniforms();
  u.terms = LightingTerms{false, true, false};
  const Scene scene = front_scene(u);
  const DoubleModel lambert = diffuse_model(u);
  expect_shader_matches<shaders::PhongPerFragmentShader<>>(scene, per_fragment(lambert));
  expect_shader_matches<shaders::PhongPerVertexShader<>>(scene, per_vertex(lambert));

  ShadingUniforms full = test_uniforms();
  ShadingUniforms ambient_diffuse = full;
  ambient_diffuse.terms.specular = false;
  EXPECT_GT(largest_difference(scene, per_fragment(phong_model(full)),
                               per_fragment(phong_model(ambient_diffuse))),
            0.3);
}

// ---- Flat colour: the provoking vertex decides ----

template <class S>
void expect_flat_color(const DoubleModel& model) {
  const Scene scene = front_scene();
  const ReferenceTriangle reference(scene.triangles[0], scene.uniforms);
  const glm::dvec3 first = vertex_color(model, reference, 0, false);
  const glm::dvec3 last = vertex_color(model, reference, 2, false);
  // The two conventions must give visibly different colours for the test to tell them
  // apart.
  const glm::dvec3 apart = glm::abs(first - last);
  EXPECT_GT(std::max({apart.x, apart.y, apart.z}), 0.05);

  for (const ProvokingVertex convention : {ProvokingVertex::First, ProvokingVertex::Last}) {
    SCOPED_TRACE(to_string(convention));
    PipelineState state;
    state.provoking_vertex = convention;
    const Framebuffer image = draw<S>(scene, state);
    const int provoking = convention == ProvokingVertex::First ? 0 : 2;
    expect_matches(compare(image, scene, per_vertex(model, Qualifier::Flat, false, provoking)),
                   kColorTolerance);
    // Flat means one value for the whole triangle, bit for bit.
    uint64_t different = 0;
    const glm::vec4 some_pixel = image.color(10, 10);
    for_interior_pixels(reference_of(scene),
                        [&](const ReferenceTriangle&, const Weights&, uint32_t x, uint32_t y) {
                          if (!same_bits(image.color(x, y), some_pixel)) ++different;
                        });
    EXPECT_EQ(different, 0u);
  }
}

TEST(LightingShaders, FlatColorIsTheProvokingVertexColor) {
  const ShadingUniforms u = test_uniforms();
  {
    SCOPED_TRACE("diffuse");
    expect_flat_color<shaders::DiffusePerVertexShader<Sides::One, Qualifier::Flat>>(
        diffuse_model(u));
  }
  {
    SCOPED_TRACE("phong");
    expect_flat_color<shaders::PhongPerVertexShader<Sides::One, Qualifier::Flat>>(phong_model(u));
  }
  {
    SCOPED_TRACE("gooch");
    expect_flat_color<shaders::GoochPerVertexShader<Sides::One, Qualifier::Flat>>(gooch_model(u));
  }
}

// ---- Two-sided lighting ----

// On the back-facing triangle the one-sided shader lights with the outward normal, which
// faces away from the light; the two-sided one lights with -n. On the front-facing
// triangle both give the same image, bit for bit.
template <class OneSided, class TwoSided>
void expect_two_sided(const Expectation& one_sided_back, const Expectation& two_sided_back) {
  const Scene back = back_scene();
  EXPECT_FALSE(reference_of(back)[0].counter_clockwise());
  {
    SCOPED_TRACE("one-sided, back face");
    expect_shader_matches<OneSided>(back, one_sided_back);
  }
  {
    SCOPED_TRACE("two-sided, back face");
    expect_shader_matches<TwoSided>(back, two_sided_back);
  }
  EXPECT_GT(largest_difference(back, one_sided_back, two_sided_back), 0.2);

  const Scene front = front_scene();
  const Framebuffer one = draw<OneSided>(front), two = draw<TwoSided>(front);
  uint64_t different = 0;
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < kSize; ++x)
      if (!same_bits(one.color(x, y), two.color(x, y))) ++different;
  EXPECT_EQ(different, 0u) << "front faces of the one- and two-sided shaders differ";
}

TEST(LightingShaders, TwoSidedLightsBackFacesWithTheReversedNormal) {
  const ShadingUniforms u = test_uniforms();
  // The back triangle faces away from the light everywhere (s.n < 0 with the outward
  // normal), so the one-sided diffuse term is 0 there.
  uint64_t facing_light = 0;
  for_interior_pixels(reference_of(back_scene(u)), [&](const ReferenceTriangle& t, const Weights& w,
                                                       uint32_t, uint32_t) {
    const glm::dvec3 p = interpolate(w.perspective, t.eye_positions());
    const glm::dvec3 n = glm::normalize(interpolate(w.perspective, t.eye_normals()));
    if (glm::dot(glm::normalize(light_position(u) - p), n) >= 0) ++facing_light;
  });
  EXPECT_EQ(facing_light, 0u);

  using shaders::DiffusePerFragmentShader, shaders::DiffusePerVertexShader;
  using shaders::GoochPerFragmentShader, shaders::GoochPerVertexShader;
  using shaders::PhongPerFragmentShader, shaders::PhongPerVertexShader;
  {
    SCOPED_TRACE("diffuse per fragment");
    expect_two_sided<DiffusePerFragmentShader<>, DiffusePerFragmentShader<Sides::Two>>(
        per_fragment(diffuse_model(u)), per_fragment(diffuse_model(u), true));
  }
  {
    SCOPED_TRACE("diffuse per vertex");
    expect_two_sided<DiffusePerVertexShader<>, DiffusePerVertexShader<Sides::Two>>(
        per_vertex(diffuse_model(u)), per_vertex(diffuse_model(u), Qualifier::Smooth, true));
  }
  {
    SCOPED_TRACE("phong per fragment");
    expect_two_sided<PhongPerFragmentShader<>, PhongPerFragmentShader<Sides::Two>>(
        per_fragment(phong_model(u)), per_fragment(phong_model(u), true));
  }
  {
    SCOPED_TRACE("phong per vertex");
    expect_two_sided<PhongPerVertexShader<>, PhongPerVertexShader<Sides::Two>>(
        per_vertex(phong_model(u)), per_vertex(phong_model(u), Qualifier::Smooth, true));
  }
  {
    SCOPED_TRACE("gooch per fragment");
    expect_two_sided<GoochPerFragmentShader<>, GoochPerFragmentShader<Sides::Two>>(
        per_fragment(gooch_model(u)), per_fragment(gooch_model(u), true));
  }
  {
    SCOPED_TRACE("gooch per vertex");
    expect_two_sided<GoochPerVertexShader<>, GoochPerVertexShader<Sides::Two>>(
        per_vertex(gooch_model(u)), per_vertex(gooch_model(u), Qualifier::Smooth, true));
  }
}

TEST(LightingShaders, OneSidedBackFaceIsDark) {
  // Facing away from the light, one-sided diffuse is exactly black and one-sided Phong
  // exactly its ambient term: max(s.n, 0) is 0 and the specular term is skipped.
  const Scene scene = back_scene();
  const ShadingUniforms& u = scene.uniforms;
  glm::vec4 ambient(1.0f);
  for (int c = 0; c < 3; ++c) ambient[c] = float(double(u.light.La[c]) * double(u.material.Ka[c]));
  const glm::vec4 black(0.0f, 0.0f, 0.0f, 1.0f);
  const std::array<std::pair<Framebuffer, glm::vec4>, 4> cases{
      std::pair{draw<shaders::DiffusePerFragmentShader<>>(scene), black},
      std::pair{draw<shaders::DiffusePerVertexShader<>>(scene), black},
      std::pair{draw<shaders::PhongPerFragmentShader<>>(scene), ambient},
      std::pair{draw<shaders::PhongPerVertexShader<>>(scene), ambient}};
  for (const auto& [image, expected] : cases) {
    uint64_t pixels = 0, wrong = 0;
    for_interior_pixels(reference_of(scene),
                        [&](const ReferenceTriangle&, const Weights&, uint32_t x, uint32_t y) {
                          ++pixels;
                          // +0 and -0 both count as black.
                          if (image.color(x, y) != expected) ++wrong;
                        });
    EXPECT_GE(pixels, kMinInteriorPixels);
    EXPECT_EQ(wrong, 0u);
  }
}

// ---- The normal matrix ----

TEST(NormalMatrix, InverseTransposeKeepsNormalsPerpendicularUnderNonUniformScale) {
  const glm::mat4 model_view = test_model_view(glm::vec3(1.0f, 4.0f, 0.5f));
  const glm::dmat3 m{glm::dmat4(model_view)};
  // A plane through the origin: tangents t1, t2 and normal n = t1 x t2 in object space.
  const glm::dvec3 t1(1, 1, 0), t2(0, 0.5, 1);
  const glm::dvec3 n = glm::cross(t1, t2);
  const glm::dmat3 inverse_transpose(
      shaders::normal_matrix(model_view, shaders::NormalMatrixMode::InverseTranspose));
  const glm::dmat3 upper_left(
      shaders::normal_matrix(model_view, shaders::NormalMatrixMode::UpperLeft));

  // The transformed tangents are m t; a normal must stay perpendicular to them. Float
  // matrices (relative error ~1e-7) leave cosines of ~1e-7.
  for (const glm::dvec3& t : {t1, t2}) {
    const glm::dvec3 tangent = glm::normalize(m * t);
    EXPECT_LT(std::fabs(glm::dot(glm::normalize(inverse_transpose * n), tangent)), 1e-6);
    // The upper-left 3x3 tilts the normal towards the stretched axis.
    EXPECT_GT(std::fabs(glm::dot(glm::normalize(upper_left * n), tangent)), 0.1);
  }
  // Element by element against the inverse transpose computed in double.
  const glm::dmat3 expected = glm::transpose(glm::inverse(m));
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(inverse_transpose[c][r], expected[c][r], 1e-6);
  EXPECT_EQ(glm::mat3(upper_left), glm::mat3(model_view));
}

TEST(NormalMatrix, UpperLeftShadesWrongUnderNonUniformScale) {
  // Rendered with each normal matrix against the reference's (correct) normals: the
  // inverse transpose matches, the upper-left 3x3 is visibly off.
  const glm::mat4 model_view = test_model_view(glm::vec3(1.0f, 4.0f, 0.5f));
  const ShadingUniforms right = test_uniforms(model_view);
  const Scene scene = front_scene(right);
  const Expectation expected = per_fragment(diffuse_model(right));
  expect_matches(compare(draw<shaders::DiffusePerFragmentShader<>>(scene), scene, expected),
                 kColorTolerance);

  Scene wrong = scene;
  wrong.uniforms = test_uniforms(model_view, shaders::NormalMatrixMode::UpperLeft);
  const Comparison c = compare(draw<shaders::DiffusePerFragmentShader<>>(wrong), wrong, expected);
  EXPECT_GT(c.worst, 0.05);
}

// ---- Debug views ----

TEST(DebugViews, NormalColorIsTheRenormalizedEyeNormal) {
  const Scene scene = front_scene();
  expect_shader_matches<shaders::NormalColorShader>(
      scene, [](const ReferenceTriangle& t, const Weights& w) {
        return glm::normalize(interpolate(w.perspective, t.eye_normals())) * 0.5 + 0.5;
      });
}

TEST(DebugViews, PositionAsNormalLightsWithThePosition) {
  // The object's origin 4 units in front of the eye, two vertices in front of it and one
  // behind, so that the positions point in various directions, some towards the light.
  const ShadingUniforms u = test_uniforms(
      glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, -4.0f)) *
      glm::rotate(glm::mat4(1.0f), 0.6f, glm::normalize(glm::vec3(1.0f, 2.0f, 0.5f))));
  std::array<VertexPlacement, 3> corners = kFrontCorners;
  corners[0].distance = 2.2;
  corners[1].distance = 3.0;
  corners[2].distance = 5.0;
  const Scene scene{u, {place(u.model_view, corners)}};
  const DoubleModel lambert = diffuse_model(u);
  // Per vertex: the object-space position through the normal matrix, normalized, as n.
  const Expectation expected = [&](const ReferenceTriangle& t, const Weights& w) {
    std::array<glm::dvec3, 3> colors;
    for (int i = 0; i < 3; ++i) {
      const glm::dvec3 n =
          glm::normalize(inverse_transpose(u.model_view) * t.vertex(i).object_position);
      colors[i] = lambert(t.vertex(i).eye_position, n);
    }
    return interpolate(w.perspective, colors);
  };
  expect_shader_matches<shaders::PositionAsNormalShader>(scene, expected);
  // The triangle is partly lit, and not as the correct normals light it.
  const Expectation black = [](const ReferenceTriangle&, const Weights&) {
    return glm::dvec3(0.0);
  };
  EXPECT_GT(largest_difference(scene, expected, black), 0.1);
  EXPECT_GT(largest_difference(scene, expected, per_vertex(lambert)), 0.1);
}

TEST(DebugViews, BarycentricsArePerspectiveCorrectOrScreenSpace) {
  // Weights (b_0, b_1, b_2) of the submitted vertices. Float interpolation is good to a
  // few ulps of the weights (< 1): 1e-5.
  constexpr double kWeightTolerance = 1e-5;
  const Scene scene = front_scene();
  const auto check = [&](const Framebuffer& image, bool perspective) {
    const Comparison c =
        compare(image, scene, [perspective](const ReferenceTriangle&, const Weights& w) {
          const std::array<double, 3>& b = perspective ? w.perspective : w.screen;
          return glm::dvec3(b[0], b[1], b[2]);
        });
    expect_matches(c, kWeightTolerance);
    double worst_sum = 0;
    for_interior_pixels(
        reference_of(scene), [&](const ReferenceTriangle&, const Weights&, uint32_t x, uint32_t y) {
          const glm::vec4 color = image.color(x, y);
          worst_sum = std::max(worst_sum, std::fabs(double(color.x) + color.y + color.z - 1.0));
        });
    EXPECT_LE(worst_sum, 3 * kWeightTolerance);
  };
  {
    SCOPED_TRACE("smooth");
    check(draw<shaders::BarycentricShader<Qualifier::Smooth>>(scene), true);
  }
  {
    SCOPED_TRACE("noperspective");
    check(draw<shaders::BarycentricShader<Qualifier::NoPerspective>>(scene), false);
  }
  // The vertices' w differ by 3.3x, so the two kinds of weights are far apart.
  const Expectation perspective = [](const ReferenceTriangle&, const Weights& w) {
    return glm::dvec3(w.perspective[0], w.perspective[1], w.perspective[2]);
  };
  const Expectation screen = [](const ReferenceTriangle&, const Weights& w) {
    return glm::dvec3(w.screen[0], w.screen[1], w.screen[2]);
  };
  EXPECT_GT(largest_difference(scene, perspective, screen), 0.2);
}

// The documented primitive-id hash (debug_views.h), written out again: a bijection of the
// id's low 24 bits, split into 8-bit red, green and blue.
uint32_t documented_primitive_hash(uint32_t id) {
  uint64_t h = id % (1u << 24);
  h = (h * 0x9E3779 + 0x7F4A7C) % (1u << 24);
  h ^= h >> 12;
  h = (h * 0x5BD1E9) % (1u << 24);
  h ^= h >> 12;
  return uint32_t(h);
}
glm::vec4 documented_primitive_color(uint32_t id) {
  const uint32_t h = documented_primitive_hash(id);
  return glm::vec4(float((h >> 16) / 255.0), float(((h >> 8) & 255) / 255.0),
                   float((h & 255) / 255.0), 1.0f);
}

TEST(DebugViews, PrimitiveIdHashIsABijectionOf24Bits) {
  std::vector<bool> seen(size_t(1) << 24);
  uint64_t repeats = 0;
  for (uint32_t id = 0; id < (1u << 24); ++id) {
    const uint32_t h = documented_primitive_hash(id);
    if (seen[h]) ++repeats;
    seen[h] = true;
  }
  EXPECT_EQ(repeats, 0u);
  // The shader's function is the documented one, low ids, high ids and wrap-around.
  for (uint32_t id = 0; id < 4096; ++id)
    EXPECT_EQ(shaders::primitive_id_color(id), documented_primitive_color(id)) << id;
  for (const uint32_t id : {0xFFFFFFu, 0x1000000u, 0x1234567u, 0xFFFFFFFFu})
    EXPECT_EQ(shaders::primitive_id_color(id), documented_primitive_color(id)) << id;
}

TEST(DebugViews, PrimitiveIdColorsDistinctIds) {
  // 8 x 8 cells of 8 x 8 pixels, two triangles each: ids 0 to 127, neighbours sharing
  // edges. Every pixel inside triangle i has colour primitive_color(i), and the 128
  // colours are distinct.
  const ShadingUniforms u = test_uniforms();
  Scene scene{u, {}};
  for (int cy = 0; cy < 8; ++cy) {
    for (int cx = 0; cx < 8; ++cx) {
      const glm::dvec2 a(8 * cx, 8 * cy), b(8 * cx + 8, 8 * cy), c(8 * cx + 8, 8 * cy + 8),
          d(8 * cx, 8 * cy + 8);
      const double distance = 2.0 + 0.05 * (cx + cy);
      const glm::dvec3 n(0, 0, 1);
      scene.triangles.push_back(
          place(u.model_view, {{{a, distance, n}, {b, distance, n}, {c, distance, n}}}));
      scene.triangles.push_back(
          place(u.model_view, {{{a, distance, n}, {c, distance, n}, {d, distance, n}}}));
    }
  }
  const Framebuffer image = draw<shaders::PrimitiveIdShader>(scene);
  const std::vector<ReferenceTriangle> reference = reference_of(scene);
  uint64_t pixels = 0, wrong_id = 0, wrong_color = 0;
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      for (uint32_t id = 0; id < reference.size(); ++id) {
        if (reference[id].edge_distance(x + 0.5, y + 0.5) < kInteriorMargin) continue;
        ++pixels;
        if (image.primitive_id(x, y) != id) ++wrong_id;
        if (!same_bits(image.color(x, y), documented_primitive_color(id))) ++wrong_color;
      }
    }
  }
  EXPECT_GE(pixels, 128u * 20);
  EXPECT_EQ(wrong_id, 0u);
  EXPECT_EQ(wrong_color, 0u);
  std::set<std::array<float, 3>> colors;
  for (uint32_t id = 0; id < 128; ++id) {
    const glm::vec4 color = documented_primitive_color(id);
    colors.insert({color.x, color.y, color.z});
  }
  EXPECT_EQ(colors.size(), 128u);
}

TEST(DebugViews, DepthIsFragCoordZ) {
  // gl_FragCoord.z is linear in screen space between the vertices' window depths. Window
  // depths here are 0.7 to 0.95 (ulp 6e-8), the weights good to a few ulps: 1e-6.
  constexpr double kDepthTolerance = 1e-6;
  const Scene scene = front_scene();
  for (const DepthRange range : {DepthRange{0.0f, 1.0f}, DepthRange{0.25f, 0.75f}}) {
    SCOPED_TRACE(::testing::Message()
                 << "depth range " << range.near_value << " " << range.far_value);
    PipelineState state;
    state.depth_range = range;
    const Framebuffer image = draw<shaders::DepthShader>(scene, state);
    Comparison c;
    for (const Triangle& t : scene.triangles) {
      const ReferenceTriangle reference(t, scene.uniforms, range.near_value, range.far_value);
      for_interior_pixels(
          {reference}, [&](const ReferenceTriangle& r, const Weights& w, uint32_t x, uint32_t y) {
            c.add(glm::dvec3(r.window_depth(w)), image.color(x, y), x, y);
          });
    }
    expect_matches(c, kDepthTolerance);
  }
}

TEST(DebugViews, OverdrawCountsFragmentsPerPixel) {
  // Three overlapping triangles drawn with additive blending onto black: every channel
  // of a pixel is the number of triangles covering it, exactly.
  const ShadingUniforms u = test_uniforms();
  const glm::dvec3 n(0, 0, 1);
  const Scene scene{
      u,
      {place(u.model_view, {{{{2, 2}, 2.0, n}, {{62, 6}, 3.0, n}, {{20, 60}, 4.0, n}}}),
       place(u.model_view, {{{{60, 2}, 2.5, n}, {{44, 62}, 2.0, n}, {{4, 30}, 3.5, n}}}),
       place(u.model_view, {{{{10, 40}, 3.0, n}, {{30, 4}, 2.0, n}, {{58, 50}, 2.0, n}}})}};
  PipelineState state;
  state.blend.enabled = true;
  state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
  state.blend.src_alpha = state.blend.dst_alpha = BlendFactor::One;
  const Framebuffer image = draw<shaders::OverdrawShader>(scene, state, glm::vec4(0.0f));

  const std::vector<ReferenceTriangle> reference = reference_of(scene);
  std::array<uint64_t, 4> pixels_with{};
  uint64_t wrong = 0;
  for (uint32_t y = 0; y < kSize; ++y) {
    for (uint32_t x = 0; x < kSize; ++x) {
      int inside = 0;
      bool near_edge = false;
      for (const ReferenceTriangle& t : reference) {
        const double distance = t.edge_distance(x + 0.5, y + 0.5);
        near_edge |= std::fabs(distance) < kInteriorMargin;
        inside += distance > 0 ? 1 : 0;
      }
      if (near_edge) continue;
      ++pixels_with[inside];
      if (image.color(x, y) != glm::vec4(float(inside))) ++wrong;
    }
  }
  EXPECT_EQ(wrong, 0u);
  for (int count = 0; count <= 3; ++count)
    EXPECT_GT(pixels_with[count], 50u) << count << " overlapping triangles";
}

}  // namespace
}  // namespace shadelab
