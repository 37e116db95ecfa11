#include "multisample_gl.h"

#include <utility>

#include "conformance.h"

namespace shadelab::conformance {

namespace gen = shadelab::testing;

namespace {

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

}  // namespace

std::string sample_name(size_t i) {
  return fmt("pixel (%zu, %zu) sample %zu", (i / kSamples) % kW, i / kSamples / kW, i % kSamples);
}

void MultisampleTest::SetUp() {
  std::string error;
  if (!llvmpipe::make_llvmpipe_context(context_, error)) {
    if (llvmpipe_required()) GTEST_FAIL() << no_llvmpipe_reason(error);
    GTEST_SKIP() << no_llvmpipe_reason(error);
  }
  copy_program_ = program(kSampleCopyVertexShader, kSampleCopyFragmentShader);
  single_texture_ = color_target(GL_TEXTURE_2D, single_fbo_);
  samples_texture_ = color_target(GL_TEXTURE_2D_MULTISAMPLE, samples_fbo_);
  ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), GLenum(GL_FRAMEBUFFER_COMPLETE));
  GLint samples = 0;
  glGetIntegerv(GL_SAMPLES, &samples);
  ASSERT_EQ(samples, GLint(kSamples));
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  for (GLuint i : {0u, 1u, 2u}) {
    glEnableVertexAttribArray(i);
    glVertexAttribPointer(i, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(uintptr_t(i * 4 * sizeof(float))));
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  ASSERT_EQ(glGetError(), GLenum(GL_NO_ERROR));
}

void MultisampleTest::TearDown() {
  llvmpipe::release_llvmpipe_context(context_);
}

GLuint MultisampleTest::program(const char* vertex, const char* fragment) {
  std::string error;
  const GLuint linked = link(vertex, fragment, error);
  EXPECT_NE(linked, 0u) << error;
  return linked;
}

void MultisampleTest::draw(GLuint program, const std::vector<Vertex>& vertices, bool additive,
                           const std::function<void()>& state, vec4 clear) {
  glBindFramebuffer(GL_FRAMEBUFFER, samples_fbo_);
  glViewport(0, 0, kW, kH);
  const float clear_value[4] = {clear.x, clear.y, clear.z, clear.w};
  glClearBufferfv(GL_COLOR, 0, clear_value);
  if (additive) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
  } else {
    glDisable(GL_BLEND);
  }
  glUseProgram(program);
  if (state) state();
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
               GL_STREAM_DRAW);
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size()));
  for (GLenum operation : {GL_SAMPLE_MASK, GL_SAMPLE_COVERAGE, GL_SAMPLE_ALPHA_TO_COVERAGE,
                           GL_SAMPLE_SHADING, GL_BLEND})
    glDisable(operation);
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
}

SampleImage MultisampleTest::read_samples() {
  SampleImage image(size_t(kW) * kH * kSamples);
  std::vector<vec4> plane(size_t(kW) * kH);
  glBindFramebuffer(GL_FRAMEBUFFER, single_fbo_);
  glUseProgram(copy_program_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, samples_texture_);
  glUniform1i(glGetUniformLocation(copy_program_, "samples"), 0);
  for (uint32_t s = 0; s < kSamples; ++s) {
    glUniform1i(glGetUniformLocation(copy_program_, "sample_index"), GLint(s));
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, plane.data());
    for (size_t pixel = 0; pixel < plane.size(); ++pixel)
      image[pixel * kSamples + s] = plane[pixel];
  }
  return image;
}

std::vector<vec4> MultisampleTest::read_resolved() {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, samples_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, single_fbo_);
  glBlitFramebuffer(0, 0, kW, kH, 0, 0, kW, kH, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, single_fbo_);
  std::vector<vec4> image(size_t(kW) * kH);
  glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, image.data());
  return image;
}

std::vector<Vertex> counting_vertices(const std::vector<gen::WindowTriangle>& triangles) {
  std::vector<Vertex> vertices;
  for (size_t t = 0; t < triangles.size(); ++t) {
    const ClipTriangle clip = clip_triangle(triangles[t]);
    for (const vec4& p : clip) vertices.push_back({p, vec4(0.0f), vec4(float(t + 1))});
  }
  return vertices;
}

std::vector<Vertex> window_vertices(const std::vector<gen::WindowTriangle>& triangles) {
  std::vector<Vertex> vertices;
  for (const gen::WindowTriangle& t : triangles)
    for (const auto& [x, y] : t)
      vertices.push_back(
          {clip_from_window(x, y, 0.5, 1.0), vec4(float(x), float(y), 0.0f, 1.0f), vec4(0.0f)});
  return vertices;
}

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

}  // namespace shadelab::conformance
