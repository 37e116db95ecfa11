// The multisample cases' llvmpipe side and their shared scenes: a 4-sample RGBA32F target
// (llvmpipe's only count), read back sample by sample through texelFetch of the multisample
// texture, or resolved by glBlitFramebuffer; the shadelab side drawn into a 4-sample
// Framebuffer through the public API.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "llvmpipe_context.h"
#include "scene.h"

namespace shadelab::conformance {

constexpr uint32_t kSamples = 4;

// Per sample (pixel-major, then sample), the colour read back.
using SampleImage = std::vector<vec4>;

// "pixel (x, y) sample s" of index i of a SampleImage, for messages.
std::string sample_name(size_t i);

class MultisampleTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

  // A program of the two stages; fails the test where GL refuses it.
  GLuint program(const char* vertex, const char* fragment);

  // Clears the multisample target to `clear` and draws `vertices` (attribute i of the
  // program = Vertex's pos, attr, flat) with `program`, additively (GL_ONE, GL_ONE) when
  // `additive`. `state` runs just before the draw to set GL state (glEnable, glSampleMaski,
  // uniforms); every multisample operation is disabled again after it.
  void draw(GLuint program, const std::vector<Vertex>& vertices, bool additive,
            const std::function<void()>& state = {}, vec4 clear = vec4(0.0f));

  SampleImage read_samples();
  std::vector<vec4> read_resolved();

 private:
  llvmpipe::LlvmpipeContext context_;
  GLuint copy_program_ = 0, vao_ = 0, vbo_ = 0;
  GLuint samples_texture_ = 0, samples_fbo_ = 0, single_texture_ = 0, single_fbo_ = 0;
};

// `vertices` drawn by shadelab with shader S into a 4-sample framebuffer cleared to
// `clear`, additively when `additive`.
template <class S>
sl::Framebuffer render_shadelab_samples(const std::vector<Vertex>& vertices, bool additive,
                                        sl::PipelineState state = {}, vec4 clear = vec4(0.0f)) {
  sl::Renderer renderer({.threads = 1});
  sl::Framebuffer framebuffer(kW, kH, {.samples = kSamples, .depth = false});
  renderer.clear(framebuffer, {.color = clear});
  const VertexStreams streams(vertices);
  const std::array<sl::VertexAttribute, 3> attributes = streams.attributes();
  sl::DrawInput input;
  input.attributes = attributes;
  input.count = uint32_t(vertices.size());
  state.blend.enabled = additive;
  state.blend.src_rgb = state.blend.dst_rgb = sl::BlendFactor::One;
  state.blend.src_alpha = state.blend.dst_alpha = sl::BlendFactor::One;
  renderer.draw<S>(framebuffer, state, input, {});
  return framebuffer;
}

// Colour = (window position at Q, 0, 1), attribute 1 holding each vertex's window position
// (window_vertices).
template <sl::Qualifier Q>
struct PositionShader {
  struct Uniforms {};
  static constexpr std::array varyings{sl::Varying{"window", 2, Q}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<2>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
    out.write(1, in[1].y);
  }
  static void fragment(const sl::Fragment<2>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = vec4(in.varying(0), in.varying(1), 0.0f, 1.0f);
  }
};

// The coverage case's triangle families, in a 256 x 256 window, windings shuffled.
struct Family {
  const char* name;
  std::vector<testing::WindowTriangle> triangles;
};
std::vector<Family> families();

// The triangles at depth 1/2, triangle t's flat id t + 1 (Vertex::flat).
std::vector<Vertex> counting_vertices(const std::vector<testing::WindowTriangle>& triangles);
// The triangles at depth 1/2 with each vertex's window position as Vertex::attr.
std::vector<Vertex> window_vertices(const std::vector<testing::WindowTriangle>& triangles);

}  // namespace shadelab::conformance
