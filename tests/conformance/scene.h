// Scenes of the llvmpipe conformance suite, what both renderers make of them, and how the
// shadelab side renders them (through the public API only).
//
// Both sides run the same shader: attribute 0 is the clip-space position, attribute 1 is
// passed to a smooth and to a noperspective varying, attribute 2 to a flat one (its w plus
// 1000 gl_InstanceID and the instance's tag), attribute 3 (per instance, (0, 0, 0, 1)
// when not given) moves the position by (x, y) pixels, and the fragment writes
//   out0 = smooth, out1 = noperspective, out2 = flat,
//   out3 = (gl_FragCoord.z, gl_FragCoord.w, 2 gl_PrimitiveID + gl_FrontFacing, 1/256).
// With additive blending (GL_ONE, GL_ONE) out3.a * 256 counts the hits of a pixel and
// out2.x sums the flat ids (triangle index + 1) of the triangles that hit it, which names
// the triangle behind a one-hit difference.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "shadelab/shadelab.h"
#include "triangle_generator.h"

namespace shadelab::conformance {

namespace sl = shadelab;
using glm::vec4;

// printf into a std::string, for the rows' messages.
std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string str(const vec4& v);

// Every scene renders into a framebuffer of this size.
constexpr int kW = 256;
constexpr int kH = 256;
constexpr sl::Viewport kFullViewport{0, 0, kW, kH};

struct Vertex {
  vec4 pos;   // clip space
  vec4 attr;  // -> smooth and noperspective varyings
  vec4 flat;  // -> flat varying
};
static_assert(sizeof(Vertex) == 12 * sizeof(float));

// One draw with the GL state shadelab's PipelineState mirrors.
struct DrawCall {
  sl::Topology topology = sl::Topology::TriangleList;
  std::vector<Vertex> vertices;
  sl::ProvokingVertex provoking = sl::ProvokingVertex::Last;
  sl::FrontFace front_face = sl::FrontFace::CounterClockwise;
  sl::CullMode cull = sl::CullMode::None;
  bool additive = false;  // glBlendFunc(GL_ONE, GL_ONE) on every attachment
  // glDrawElementsBaseVertex with 32-bit indices when there are indices, glDrawArrays
  // otherwise; GL_PRIMITIVE_RESTART with glPrimitiveRestartIndex when restart_index is set.
  std::vector<uint32_t> indices;
  int32_t base_vertex = 0;
  std::optional<uint32_t> restart_index;
  // Instanced (glDraw*InstancedBaseInstance) when `instances` holds the per-instance
  // attribute 3, (window x, y offset, tag, 0) with glVertexAttribDivisor(3, divisor).
  std::vector<vec4> instances;
  uint32_t divisor = 1;
  uint32_t instance_count = 1;
  uint32_t base_instance = 0;
};

struct Scene {
  std::string name;
  std::vector<DrawCall> draws;
  sl::Viewport viewport = kFullViewport;
};

using ClipTriangle = std::array<vec4, 3>;
using TriangleVertices = std::array<const Vertex*, 3>;

// Window position (pixels, y up), window depth and w -> clip position for a viewport.
inline vec4 clip_from_window(double x, double y, double z, double w,
                             const sl::Viewport& vp = kFullViewport) {
  const double x_ndc = 2.0 * (x - vp.x) / vp.width - 1.0;
  const double y_ndc = 2.0 * (y - vp.y) / vp.height - 1.0;
  const double z_ndc = 2.0 * z - 1.0;
  return vec4(float(x_ndc * w), float(y_ndc * w), float(z_ndc * w), float(w));
}

// A window triangle at depth 1/2 with every w equal.
inline ClipTriangle clip_triangle(const testing::WindowTriangle& t, double w = 1.0) {
  return {clip_from_window(t[0][0], t[0][1], 0.5, w), clip_from_window(t[1][0], t[1][1], 0.5, w),
          clip_from_window(t[2][0], t[2][1], 0.5, w)};
}

// Additive counting: the triangles as one list, or one draw each; triangle t's flat id is
// t + 1.
Scene counting_scene(const std::string& name, const std::vector<ClipTriangle>& triangles,
                     bool one_draw_per_triangle = false);

// A framebuffer read back: four RGBA32F attachments and 32-bit float depth, rows bottom up.
struct Image {
  std::array<std::vector<vec4>, 4> color;
  std::vector<float> depth;
  const vec4& at(int attachment, int x, int y) const {
    return color[size_t(attachment)][size_t(y) * kW + size_t(x)];
  }
  float depth_at(int x, int y) const { return depth[size_t(y) * kW + size_t(x)]; }
  int hits(int x, int y) const { return int(std::lround(at(3, x, y).w * 256.0f)); }
  bool covered(int x, int y) const { return at(3, x, y).w != 0.0f; }
  int primitive(int x, int y) const { return int(at(3, x, y).z) >> 1; }
  bool front(int x, int y) const { return (int(at(3, x, y).z) & 1) != 0; }
};

struct Rendered {
  Image gl, sl;
};

// Vertices as shadelab's three attributes (the position, attr and flat), owning their floats.
struct VertexStreams {
  std::vector<float> pos, attr, flat;
  explicit VertexStreams(const std::vector<Vertex>& vertices);
  std::array<sl::VertexAttribute, 3> attributes() const {
    return {sl::VertexAttribute{pos, 4}, sl::VertexAttribute{attr, 4},
            sl::VertexAttribute{flat, 4}};
  }
};

// The scene drawn by shadelab on one thread (the images are the same on any number).
Image render_shadelab(const Scene& scene);

}  // namespace shadelab::conformance
