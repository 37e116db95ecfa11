// The GL context the llvmpipe conformance suite (tests/conformance) and tools/llvmpipe_bench
// render with: OpenGL 4.5 core on Mesa's llvmpipe, made current on the calling thread through
// EGL's surfaceless platform (no window and no display server), so both run headless. A
// folder of its own (CMake target shadelab_llvmpipe_context), so that neither tests/ nor
// tools/ includes the other's files.
#pragma once

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <cstdlib>
#include <initializer_list>
#include <string>
#include <vector>

namespace shadelab::llvmpipe {

struct LlvmpipeContext {
  std::string renderer;  // GL_RENDERER
  std::string version;   // GL_VERSION
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

// Makes the context current. Returns false with `error` set when EGL cannot make it, or
// when the driver it gets is not llvmpipe (a GPU or another Gallium driver would make
// every comparison and timing meaningless).
inline bool make_llvmpipe_context(LlvmpipeContext& context, std::string& error) {
  // Ask Mesa for its software rasterizer, unless the caller's environment says otherwise.
  setenv("EGL_PLATFORM", "surfaceless", 0);
  setenv("GALLIUM_DRIVER", "llvmpipe", 0);
  setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);
  // No shader cache: its writer thread may still be running when the process exits, where
  // LeakSanitizer stops every thread to look for leaks (its tracer crashed once, after a
  // passing test, under ctest's parallel load); the images do not depend on it, and the
  // shaders compile in milliseconds.
  setenv("MESA_SHADER_CACHE_DISABLE", "true", 0);
  const auto fail = [&](const std::string& message) {
    error = message;
    return false;
  };
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_platform_display) return fail("eglGetPlatformDisplayEXT is missing");
  const EGLDisplay display =
      get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) return fail("no surfaceless EGL display");
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return fail("eglInitialize failed");
  if (!eglBindAPI(EGL_OPENGL_API)) return fail("eglBindAPI(EGL_OPENGL_API) failed");
  const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (!eglChooseConfig(display, config_attributes, &config, 1, &configs) || configs == 0)
    config = nullptr;  // EGL_KHR_no_config_context
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                       4,
                                       EGL_CONTEXT_MINOR_VERSION,
                                       5,
                                       EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                       EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                       EGL_NONE};
  const EGLContext egl_context =
      eglCreateContext(display, config, EGL_NO_CONTEXT, context_attributes);
  if (egl_context == EGL_NO_CONTEXT)
    return fail("eglCreateContext failed (EGL error " + std::to_string(eglGetError()) + ")");
  context.display = display;
  context.context = egl_context;
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context))
    return fail("eglMakeCurrent failed");
  context.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  context.version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (context.renderer.find("llvmpipe") == std::string::npos)
    return fail("GL_RENDERER is '" + context.renderer + "', not llvmpipe");
  return true;
}

// Releases a context make_llvmpipe_context made (or began to make), for programs that make
// more than one in turn; a program that keeps one until it exits need not.
inline void release_llvmpipe_context(LlvmpipeContext& context) {
  if (context.context != EGL_NO_CONTEXT) {
    eglMakeCurrent(context.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(context.display, context.context);
    context.context = EGL_NO_CONTEXT;
  }
}

// Compiles a shader from `sources`, concatenated. Returns 0 with `error` holding the
// compiler's log when it does not compile.
inline GLuint compile_shader(GLenum type, std::initializer_list<const char*> sources,
                             std::string& error) {
  const GLuint shader = glCreateShader(type);
  const std::vector<const char*> parts(sources);
  glShaderSource(shader, GLsizei(parts.size()), parts.data(), nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok) return shader;
  char log[2048];
  glGetShaderInfoLog(shader, sizeof log, nullptr, log);
  error = std::string("shader compile: ") + log;
  glDeleteShader(shader);
  return 0;
}

}  // namespace shadelab::llvmpipe
