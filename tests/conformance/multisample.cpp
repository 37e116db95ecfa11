// Case 7: 4x multisampling (llvmpipe's only count). Additive counting scenes of the coverage
// case's triangle families drawn into a 4-sample framebuffer, read back sample by sample
// (texelFetch of the multisample texture), must match shadelab's per-sample coverage exactly:
// each sample's hit count and the sum of the flat ids of the triangles that hit it. The
// sample positions must equal glGetMultisamplefv's, and the resolve (glBlitFramebuffer) must
// equal Framebuffer::resolved().
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

namespace gen = shadelab::testing;

constexpr uint32_t kSamples = 4;

constexpr const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 2) in vec4 a_flat;
flat out vec4 v_flat;
void main() {
  gl_Position = a_position;
  v_flat = a_flat;
}
)";

constexpr const char* kFragmentShader = R"(#version 450 core
flat in vec4 v_flat;
layout(location = 0) out vec4 o_count;
void main() { o_count = vec4(1.0, v_flat.x, 0.0, 1.0); }
)";

// The window position where a fragment's centroid varyings are interpolated: attribute 1
// holds each vertex's window position.
constexpr const char* kCentroidVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_window;
noperspective centroid out vec2 v_window;
void main() {
  gl_Position = a_position;
  v_window = a_window.xy;
}
)";
constexpr const char* kCentroidFragmentShader = R"(#version 450 core
noperspective centroid in vec2 v_window;
layout(location = 0) out vec4 o_position;
void main() { o_position = vec4(v_window, 0.0, 1.0); }
)";

// Copies sample `sample_index` of the multisample texture to a single-sample target.
constexpr const char* kSampleCopyVertexShader = R"(#version 450 core
void main() {
  const vec2 corner[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  gl_Position = vec4(corner[gl_VertexID], 0.0, 1.0);
}
)";
constexpr const char* kSampleCopyFragmentShader = R"(#version 450 core
uniform sampler2DMS samples;
uniform int sample_index;
layout(location = 0) out vec4 o_sample;
void main() { o_sample = texelFetch(samples, ivec2(gl_FragCoord.xy), sample_index); }
)";

// Per sample (pixel-major, then sample), the colour read back.
using SampleImage = std::vector<vec4>;

struct MultisampleGl {
  GLuint draw_program = 0, centroid_program = 0, copy_program = 0, vao = 0, vbo = 0;
  GLuint samples_texture = 0, samples_fbo = 0, single_texture = 0, single_fbo = 0;
};

GLuint link(const char* vertex, const char* fragment, std::string& error) {
  const GLuint program = glCreateProgram();
  for (auto [type, source] :
       {std::pair{GL_VERTEX_SHADER, vertex}, std::pair{GL_FRAGMENT_SHADER, fragment}}) {
    const GLuint shader = llvmpipe::compile_shader(type, {source}, error);
    if (!shader) return 0;
    glAttachShader(program, shader);
  }
  glLinkProgram(program);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  if (!linked) error = "program link failed";
  return linked ? program : 0;
}

GLuint color_target(GLenum target, GLuint& fbo) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(target, texture);
  if (target == GL_TEXTURE_2D_MULTISAMPLE)
    glTexImage2DMultisample(target, kSamples, GL_RGBA32F, kW, kH, GL_TRUE);
  else
    glTexStorage2D(target, 1, GL_RGBA32F, kW, kH);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, target, texture, 0);
  return texture;
}

class Multisample : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    if (!llvmpipe::make_llvmpipe_context(context_, error)) {
      if (llvmpipe_required()) GTEST_FAIL() << no_llvmpipe_reason(error);
      GTEST_SKIP() << no_llvmpipe_reason(error);
    }
    gl_.draw_program = link(kVertexShader, kFragmentShader, error);
    gl_.centroid_program = link(kCentroidVertexShader, kCentroidFragmentShader, error);
    gl_.copy_program = link(kSampleCopyVertexShader, kSampleCopyFragmentShader, error);
    ASSERT_TRUE(gl_.draw_program && gl_.centroid_program && gl_.copy_program) << error;
    gl_.single_texture = color_target(GL_TEXTURE_2D, gl_.single_fbo);
    gl_.samples_texture = color_target(GL_TEXTURE_2D_MULTISAMPLE, gl_.samples_fbo);
    ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), GLenum(GL_FRAMEBUFFER_COMPLETE));
    GLint samples = 0;
    glGetIntegerv(GL_SAMPLES, &samples);
    ASSERT_EQ(samples, GLint(kSamples));
    glGenVertexArrays(1, &gl_.vao);
    glBindVertexArray(gl_.vao);
    glGenBuffers(1, &gl_.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, gl_.vbo);
    for (GLuint i : {0u, 1u, 2u}) {
      glEnableVertexAttribArray(i);
      glVertexAttribPointer(i, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                            reinterpret_cast<const void*>(uintptr_t(i * 4 * sizeof(float))));
    }
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    ASSERT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  }
  void TearDown() override { llvmpipe::release_llvmpipe_context(context_); }

  // The triangles drawn into the multisample target, which stays bound: additively with
  // the counting program, or overwriting with the centroid one.
  void draw(const std::vector<Vertex>& vertices, bool centroid = false,
            std::optional<uint32_t> sample_mask = std::nullopt) {
    glBindFramebuffer(GL_FRAMEBUFFER, gl_.samples_fbo);
    if (sample_mask) {
      glEnable(GL_SAMPLE_MASK);
      glSampleMaski(0, *sample_mask);
    } else {
      glDisable(GL_SAMPLE_MASK);
    }
    glViewport(0, 0, kW, kH);
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, zero);
    if (centroid) {
      glDisable(GL_BLEND);
    } else {
      glEnable(GL_BLEND);
      glBlendFunc(GL_ONE, GL_ONE);
    }
    glUseProgram(centroid ? gl_.centroid_program : gl_.draw_program);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
                 GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size()));
  }

  SampleImage read_samples() {
    SampleImage image(size_t(kW) * kH * kSamples);
    std::vector<vec4> plane(size_t(kW) * kH);
    glBindFramebuffer(GL_FRAMEBUFFER, gl_.single_fbo);
    glDisable(GL_BLEND);
    glUseProgram(gl_.copy_program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, gl_.samples_texture);
    glUniform1i(glGetUniformLocation(gl_.copy_program, "samples"), 0);
    for (uint32_t s = 0; s < kSamples; ++s) {
      glUniform1i(glGetUniformLocation(gl_.copy_program, "sample_index"), GLint(s));
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, plane.data());
      for (size_t pixel = 0; pixel < plane.size(); ++pixel)
        image[pixel * kSamples + s] = plane[pixel];
    }
    return image;
  }

  std::vector<vec4> read_resolved() {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gl_.samples_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, gl_.single_fbo);
    glBlitFramebuffer(0, 0, kW, kH, 0, 0, kW, kH, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, gl_.single_fbo);
    std::vector<vec4> image(size_t(kW) * kH);
    glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, image.data());
    return image;
  }

  llvmpipe::LlvmpipeContext context_;
  MultisampleGl gl_;
};

// Colour = (1, flat id, 0, 1): additively, a sample's hits and the sum of its triangles' ids.
struct CountShader {
  struct Uniforms {};
  static constexpr std::array varyings{sl::Varying{"flat", 1, sl::Qualifier::Flat}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[2].x);
  }
  static void fragment(const sl::Fragment<1>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = vec4(1.0f, in.varying(0), 0.0f, 1.0f);
  }
};

// Colour = the window position of attribute 1, noperspective centroid: the centroid.
struct CentroidShader {
  struct Uniforms {};
  static constexpr std::array varyings{
      sl::Varying{"window", 2, sl::Qualifier::NoPerspectiveCentroid}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<2>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
    out.write(1, in[1].y);
  }
  static void fragment(const sl::Fragment<2>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = vec4(in.varying(0), in.varying(1), 0.0f, 1.0f);
  }
};

template <class Shader = CountShader>
sl::Framebuffer render_shadelab_samples(const std::vector<Vertex>& vertices,
                                        std::optional<uint32_t> sample_mask = std::nullopt) {
  sl::Renderer renderer({.threads = 1});
  sl::Framebuffer framebuffer(kW, kH, {.samples = kSamples, .depth = false});
  const VertexStreams streams(vertices);
  const std::array<sl::VertexAttribute, 3> attributes = streams.attributes();
  sl::DrawInput input;
  input.attributes = attributes;
  input.count = uint32_t(vertices.size());
  sl::PipelineState state;
  state.blend.enabled = std::is_same_v<Shader, CountShader>;
  state.multisample.sample_mask = sample_mask;
  state.blend.src_rgb = state.blend.dst_rgb = sl::BlendFactor::One;
  state.blend.src_alpha = state.blend.dst_alpha = sl::BlendFactor::One;
  renderer.draw<Shader>(framebuffer, state, input, {});
  return framebuffer;
}

TEST_F(Multisample, SamplePositionsAreLlvmpipes) {
  const auto positions = sl::sample_positions(kSamples);
  for (uint32_t s = 0; s < kSamples; ++s) {
    float position[2] = {-1, -1};
    glGetMultisamplefv(GL_SAMPLE_POSITION, s, position);
    EXPECT_EQ(positions[s].x, position[0]) << "sample " << s;
    EXPECT_EQ(positions[s].y, position[1]) << "sample " << s;
  }
}

// Sample positions in GL's y-up convention, checked by coverage rather than by the query: a
// rectangle over the bottom 0.3 of row 0 covers only 4x sample 0 (y = 0.125) on both sides.
TEST_F(Multisample, SampleOrientationByCoverage) {
  std::vector<Vertex> vertices;
  const double top = 0.3;
  for (const auto& [x, y] : {std::pair{0.0, 0.0},
                             {double(kW), 0.0},
                             {double(kW), top},
                             {0.0, 0.0},
                             {double(kW), top},
                             {0.0, top}})
    vertices.push_back({clip_from_window(x, y, 0.5, 1.0), vec4(0.0f), vec4(1.0f)});
  draw(vertices);
  const SampleImage gl = read_samples();
  const sl::Framebuffer ours = render_shadelab_samples(vertices);
  for (uint32_t s = 0; s < kSamples; ++s) {
    EXPECT_EQ(gl[7 * kSamples + s].x, s == 0 ? 1.0f : 0.0f) << "llvmpipe, sample " << s;
    EXPECT_EQ(ours.sample_color(7, 0, s).x, s == 0 ? 1.0f : 0.0f) << "shadelab, sample " << s;
  }
}

std::vector<Vertex> counting_vertices(const std::vector<gen::WindowTriangle>& triangles) {
  std::vector<Vertex> vertices;
  for (size_t t = 0; t < triangles.size(); ++t) {
    const ClipTriangle clip = clip_triangle(triangles[t]);
    for (const vec4& p : clip) vertices.push_back({p, vec4(0.0f), vec4(float(t + 1))});
  }
  return vertices;
}

struct Family {
  const char* name;
  std::vector<gen::WindowTriangle> triangles;
};

std::vector<Family> families() {
  gen::Rng rng(7007);
  std::vector<Family> out;
  out.push_back({"random on the 1/256 grid", gen::triangles(300, [&] {
                   return gen::random_triangle(rng, gen::Quantize::Grid);
                 })});
  out.push_back({"random on pixel corners", gen::triangles(300, [&] {
                   return gen::random_triangle(rng, gen::Quantize::PixelCorner);
                 })});
  out.push_back(
      {"axis-aligned", gen::triangles(400, [&] { return gen::axis_aligned_triangle(rng); })});
  out.push_back({"small", gen::triangles(2000, [&] { return gen::small_triangle(rng); })});
  out.push_back({"slivers", gen::triangles(2000, [&] { return gen::sliver_triangle(rng); })});
  for (Family& family : out) gen::shuffle_winding(rng, family.triangles);
  return out;
}

TEST_F(Multisample, PerSampleCoverageIsLlvmpipes) {
  for (const Family& family : families()) {
    const std::vector<Vertex> vertices = counting_vertices(family.triangles);
    draw(vertices);
    const SampleImage gl = read_samples();
    const std::vector<vec4> gl_resolved = read_resolved();
    const sl::Framebuffer ours = render_shadelab_samples(vertices);
    int differences = 0;
    uint64_t covered = 0;
    for (size_t i = 0; i < gl.size(); ++i) {
      const vec4 a = gl[i], b = ours.color_data()[i];
      covered += a.x > 0 ? 1 : 0;
      if ((a.x != b.x || a.y != b.y) && ++differences <= 5)
        ADD_FAILURE() << family.name << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe " << str(a)
                      << ", shadelab " << str(b);
    }
    EXPECT_EQ(differences, 0) << family.name;
    EXPECT_GT(covered, 2000u) << family.name;  // the scene covers samples at all
    const sl::Framebuffer resolved = ours.resolved();
    int resolve_differences = 0;
    for (size_t p = 0; p < gl_resolved.size(); ++p)
      if (gl_resolved[p] != resolved.color_data()[p] && ++resolve_differences <= 5)
        ADD_FAILURE() << family.name << ": resolved pixel " << p << ": llvmpipe "
                      << str(gl_resolved[p]) << ", shadelab " << str(resolved.color_data()[p]);
    EXPECT_EQ(resolve_differences, 0) << family.name;
  }
}

// Each sample holds the centroid of the last fragment written there: llvmpipe's and
// shadelab's must be the same choice of position. llvmpipe's is the candidate (the centre
// or one of the 4 samples, 1/4 pixel apart or more each way) nearest its interpolated value
// (vertices on the 1/256 grid, so both start from the same window positions). Not on
// slivers: there llvmpipe's float plane equations put the value up to 0.65 pixel off, so
// its choice cannot be read back.
int nearest_candidate(const vec4& value, int x, int y) {
  const auto positions = sl::sample_positions(kSamples);
  int best = -1;
  double best_distance = std::hypot(value.x - (x + 0.5), value.y - (y + 0.5));
  for (int s = 0; s < int(kSamples); ++s) {
    const double d = std::hypot(value.x - (x + double(positions[size_t(s)].x)),
                                value.y - (y + double(positions[size_t(s)].y)));
    if (d < best_distance) {
      best = s;
      best_distance = d;
    }
  }
  return best;
}

TEST_F(Multisample, CentroidPositionsAreLlvmpipes) {
  for (const Family& family : families()) {
    if (std::string(family.name) == "slivers") continue;
    std::vector<Vertex> vertices;
    for (const gen::WindowTriangle& t : family.triangles)
      for (const auto& [x, y] : t)
        vertices.push_back(
            {clip_from_window(x, y, 0.5, 1.0), vec4(float(x), float(y), 0.0f, 1.0f), vec4(0.0f)});
    draw(vertices, true);
    const SampleImage gl = read_samples();
    const sl::Framebuffer ours = render_shadelab_samples<CentroidShader>(vertices);
    int differences = 0;
    for (size_t i = 0; i < gl.size(); ++i) {
      const vec4 a = gl[i], b = ours.color_data()[i];
      const int x = int(i / kSamples) % kW, y = int(i / kSamples / kW);
      const bool same =
          a.w == b.w && (a.w == 0 || nearest_candidate(a, x, y) == nearest_candidate(b, x, y));
      if (!same && ++differences <= 5)
        ADD_FAILURE() << family.name << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe " << str(a)
                      << ", shadelab " << str(b);
    }
    EXPECT_EQ(differences, 0) << family.name;
  }
}

// glSampleMaski: the same samples left, on the random triangles, for a few masks.
TEST_F(Multisample, SampleMaskIsLlvmpipes) {
  const std::vector<Vertex> vertices = counting_vertices(families()[0].triangles);
  for (const uint32_t mask : {0b0110u, 0b1001u, 0b0001u}) {
    draw(vertices, false, mask);
    const SampleImage gl = read_samples();
    const sl::Framebuffer ours = render_shadelab_samples(vertices, mask);
    int differences = 0;
    for (size_t i = 0; i < gl.size(); ++i)
      if ((gl[i].x != ours.color_data()[i].x || gl[i].y != ours.color_data()[i].y) &&
          ++differences <= 5)
        ADD_FAILURE() << "mask " << mask << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe "
                      << str(gl[i]) << ", shadelab " << str(ours.color_data()[i]);
    EXPECT_EQ(differences, 0) << mask;
  }
  glDisable(GL_SAMPLE_MASK);
}

}  // namespace
}  // namespace shadelab::conformance
