// Helpers shared by the tests: draw a list of triangles with one call, read pixels back.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/vec4.hpp>

#include "shadelab/shadelab.h"
#include "shadelab/shaders/unlit.h"

namespace shadelab::testing {

// Clip-space positions (x, y, z, w), three per triangle.
using ClipTriangles = std::vector<glm::vec4>;

inline std::vector<float> flatten(const std::vector<glm::vec4>& values) {
  std::vector<float> out;
  out.reserve(values.size() * 4);
  for (const glm::vec4& v : values) out.insert(out.end(), {v.x, v.y, v.z, v.w});
  return out;
}

// Window position (pixels, y up) and depth -> clip position with the given w, for a
// viewport covering a width x height framebuffer and depth range [0, 1].
inline glm::vec4 clip_from_window(double x, double y, double z, double w, uint32_t width,
                                  uint32_t height) {
  const double x_ndc = 2.0 * x / width - 1.0;
  const double y_ndc = 2.0 * y / height - 1.0;
  const double z_ndc = 2.0 * z - 1.0;
  return glm::vec4(float(x_ndc * w), float(y_ndc * w), float(z_ndc * w), float(w));
}

// A non-indexed draw of clip positions (attribute 0) with one scalar per vertex
// (attribute 1, zero unless given). It owns the data its DrawInput points into.
struct ScalarDraw {
  std::vector<float> positions, values;
  std::vector<VertexAttribute> attributes;
  DrawInput input;

  explicit ScalarDraw(const std::vector<glm::vec4>& clip,
                      const std::vector<float>& vertex_values = {})
      : positions(flatten(clip)),
        values(vertex_values.empty() ? std::vector<float>(clip.size(), 0.0f) : vertex_values) {
    attributes = {{positions, 4}, {values, 1}};
    input.attributes = attributes;
    input.count = uint32_t(clip.size());
  }
  ScalarDraw(const ScalarDraw&) = delete;
  ScalarDraw& operator=(const ScalarDraw&) = delete;
};

// A draw of window-space vertices (x, y, w) at depth 1/2 of a size x size framebuffer,
// whose attribute 1 is (x, y, 0, 1). It owns the data its DrawInput points into.
struct WindowDraw {
  std::vector<float> positions, windows;
  std::vector<VertexAttribute> attributes;
  DrawInput input;

  WindowDraw(const std::vector<std::array<double, 3>>& vertices, uint32_t size) {
    for (const auto& [x, y, w] : vertices) {
      const glm::vec4 clip = clip_from_window(x, y, 0.5, w, size, size);
      positions.insert(positions.end(), {clip.x, clip.y, clip.z, clip.w});
      windows.insert(windows.end(), {float(x), float(y), 0.0f, 1.0f});
    }
    attributes = {{positions, 4}, {windows, 4}};
    input.attributes = attributes;
    input.count = uint32_t(vertices.size());
  }
  WindowDraw(const WindowDraw&) = delete;
  WindowDraw& operator=(const WindowDraw&) = delete;
};

// The perspective-correct value of WindowDraw's attribute 1 x (the window x) at window
// point (px, py) of the triangle `v` ((x, y, w) each), in double.
inline double perspective_window_x(const std::vector<std::array<double, 3>>& v, double px,
                                   double py) {
  const auto area = [](double ax, double ay, double bx, double by, double cx, double cy) {
    return (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
  };
  const double total = area(v[0][0], v[0][1], v[1][0], v[1][1], v[2][0], v[2][1]);
  const std::array<double, 3> lambda{area(px, py, v[1][0], v[1][1], v[2][0], v[2][1]) / total,
                                     area(v[0][0], v[0][1], px, py, v[2][0], v[2][1]) / total,
                                     area(v[0][0], v[0][1], v[1][0], v[1][1], px, py) / total};
  double numerator = 0, denominator = 0;
  for (int i = 0; i < 3; ++i) {
    numerator += lambda[i] * v[i][0] / v[i][2];
    denominator += lambda[i] / v[i][2];
  }
  return numerator / denominator;
}

// Colour = (smooth, noperspective, flat, 1) of attribute 1's x, one varying of each
// qualifier; attribute 0 is the clip position.
struct ThreeQualifierShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"smooth", 1, Qualifier::Smooth},
                                       Varying{"linear", 1, Qualifier::NoPerspective},
                                       Varying{"flat", 1, Qualifier::Flat}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<3>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].x, in[1].x};
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.varying(0), in.varying(1), in.varying(2), 1.0f);
  }
};

// Writes gl_FragCoord as the colour.
struct FragCoordShader {
  struct Uniforms {};
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = in.frag_coord();
  }
};

// Red = gl_FrontFacing; the vertex shader passes attribute 0 through as the clip position.
struct FacingShader {
  struct Uniforms {};
  static constexpr std::array<Varying, 0> varyings{};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const Fragment<0>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.front_facing() ? 1.0f : 0.0f, 0.0f, 0.0f, 1.0f);
  }
};

// Draws `positions` (clip space) with ConstantColorShader and additive blending of
// `color`, so each pixel's red channel counts how many triangles covered it.
inline DrawStatistics draw_counting(Renderer& renderer, Framebuffer& framebuffer,
                                    const std::vector<glm::vec4>& positions,
                                    PipelineState state = {}, float color = 1.0f) {
  const std::vector<float> data = flatten(positions);
  const VertexAttribute attribute{data, 4};
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = uint32_t(positions.size());
  state.blend.enabled = true;
  state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
  state.blend.src_alpha = state.blend.dst_alpha = BlendFactor::One;
  shaders::ConstantColorShader::Uniforms uniforms;
  uniforms.color = glm::vec4(color, 0.0f, 0.0f, 1.0f);
  return renderer.draw<shaders::ConstantColorShader>(framebuffer, state, input, uniforms);
}

// The message of the shadelab::Error that `action` throws; fails the test when it throws
// nothing or something else.
inline std::string error_message(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  } catch (const std::exception& other) {
    ADD_FAILURE() << "threw something other than shadelab::Error: " << other.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

}  // namespace shadelab::testing
