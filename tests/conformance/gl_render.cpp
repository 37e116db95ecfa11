#include "gl_render.h"

#include <cstdint>
#include <cstdio>
#include <utility>

namespace shadelab::conformance {
namespace {

constexpr const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_attr;
layout(location = 2) in vec4 a_flat;
layout(location = 3) in vec4 a_instance;
uniform vec2 u_pixel;  // 2 / framebuffer size
out vec4 v_smooth;
noperspective out vec4 v_noperspective;
flat out vec4 v_flat;
void main() {
  gl_Position = a_position + vec4(a_instance.xy * u_pixel * a_position.w, 0.0, 0.0);
  v_smooth = a_attr;
  v_noperspective = a_attr;
  v_flat = a_flat + vec4(0.0, 0.0, 0.0, 1000.0 * float(gl_InstanceID) + a_instance.z);
}
)";

constexpr const char* kFragmentShader = R"(#version 450 core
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

bool fail(std::string& error, const std::string& message) {
  error = message;
  return false;
}

GLenum gl_mode(sl::Topology topology) {
  switch (topology) {
    case sl::Topology::TriangleList:
      return GL_TRIANGLES;
    case sl::Topology::TriangleStrip:
      return GL_TRIANGLE_STRIP;
    case sl::Topology::TriangleFan:
      return GL_TRIANGLE_FAN;
    case sl::Topology::TrianglesAdjacency:
      return GL_TRIANGLES_ADJACENCY;
    case sl::Topology::TriangleStripAdjacency:
      return GL_TRIANGLE_STRIP_ADJACENCY;
  }
  return GL_TRIANGLES;
}

}  // namespace

GlRenderer::~GlRenderer() {
  llvmpipe::release_llvmpipe_context(context_);
}

bool GlRenderer::init(std::string& error) {
  if (!llvmpipe::make_llvmpipe_context(context_, error)) return false;
  program_ = glCreateProgram();
  for (auto [type, source] : {std::pair{GL_VERTEX_SHADER, kVertexShader},
                              std::pair{GL_FRAGMENT_SHADER, kFragmentShader}}) {
    const GLuint shader = llvmpipe::compile_shader(type, {source}, error);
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
  for (GLenum a = 0; a < 4; ++a) {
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
  glGenBuffers(1, &ibo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
  for (GLuint i = 0; i < 3; ++i) {
    glEnableVertexAttribArray(i);
    glVertexAttribPointer(i, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(uintptr_t(i * 4 * sizeof(float))));
  }
  glGenBuffers(1, &instance_buffer_);
  glUseProgram(program_);
  glUniform2f(glGetUniformLocation(program_, "u_pixel"), 2.0f / float(kW), 2.0f / float(kH));
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  if (glGetError() != GL_NO_ERROR) return fail(error, "GL error during setup");
  return true;
}

Image GlRenderer::render(const Scene& scene, std::string& error) {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(scene.viewport.x, scene.viewport.y, scene.viewport.width, scene.viewport.height);
  glDisable(GL_SCISSOR_TEST);
  const float zero[4] = {0, 0, 0, 0};
  for (GLint a = 0; a < 4; ++a) glClearBufferfv(GL_COLOR, a, zero);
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
    if (draw.restart_index) {
      glEnable(GL_PRIMITIVE_RESTART);
      glPrimitiveRestartIndex(*draw.restart_index);
    } else {
      glDisable(GL_PRIMITIVE_RESTART);
    }
    if (draw.instances.empty()) {
      glDisableVertexAttribArray(3);
      glVertexAttrib4f(3, 0.0f, 0.0f, 0.0f, 1.0f);
    } else {
      glBindBuffer(GL_ARRAY_BUFFER, instance_buffer_);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(draw.instances.size() * sizeof(vec4)),
                   draw.instances.data(), GL_STREAM_DRAW);
      glEnableVertexAttribArray(3);
      glVertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, sizeof(vec4), nullptr);
      glVertexAttribDivisor(3, draw.divisor);
      glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    }
    const GLsizei instances = GLsizei(draw.instance_count);
    if (draw.indices.empty()) {
      glDrawArraysInstancedBaseInstance(gl_mode(draw.topology), 0, GLsizei(draw.vertices.size()),
                                        instances, draw.base_instance);
    } else {
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(draw.indices.size() * sizeof(uint32_t)),
                   draw.indices.data(), GL_STREAM_DRAW);
      glDrawElementsInstancedBaseVertexBaseInstance(
          gl_mode(draw.topology), GLsizei(draw.indices.size()), GL_UNSIGNED_INT, nullptr, instances,
          draw.base_vertex, draw.base_instance);
    }
  }
  glFinish();
  Image image;
  for (GLenum a = 0; a < 4; ++a) {
    image.color[a].resize(size_t(kW) * kH);
    glReadBuffer(GL_COLOR_ATTACHMENT0 + a);
    glReadPixels(0, 0, kW, kH, GL_RGBA, GL_FLOAT, image.color[a].data());
  }
  image.depth.resize(size_t(kW) * kH);
  glReadPixels(0, 0, kW, kH, GL_DEPTH_COMPONENT, GL_FLOAT, image.depth.data());
  if (const GLenum gl_error = glGetError(); gl_error != GL_NO_ERROR) {
    char message[64];
    std::snprintf(message, sizeof message, "GL error 0x%x", gl_error);
    error = message;
  }
  return image;
}

}  // namespace shadelab::conformance
