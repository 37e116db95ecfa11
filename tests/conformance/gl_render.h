// The llvmpipe side of the suite: Mesa's llvmpipe through EGL (surfaceless, OpenGL 4.5 core,
// gl/llvmpipe_context.h) renders a scene into four RGBA32F attachments and
// GL_DEPTH_COMPONENT32F, with scene.h's shader in GLSL.
#pragma once

#include <array>
#include <string>

#include "llvmpipe_context.h"
#include "scene.h"

namespace shadelab::conformance {

class GlRenderer {
 public:
  GlRenderer() = default;
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;
  ~GlRenderer();

  // Makes the context current on this thread and sets up the program and framebuffer.
  // Returns false with `error` set when there is no llvmpipe context or GL refuses the setup.
  bool init(std::string& error);

  const std::string& renderer() const { return context_.renderer; }

  // Sets `error` when GL reports one.
  Image render(const Scene& scene, std::string& error);

 private:
  llvmpipe::LlvmpipeContext context_;
  GLuint program_ = 0, fbo_ = 0, depth_ = 0, vao_ = 0, vbo_ = 0, ibo_ = 0, instance_buffer_ = 0;
  std::array<GLuint, 4> textures_{};
};

}  // namespace shadelab::conformance
