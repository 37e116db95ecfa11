// llvmpipe_bench: times Mesa's llvmpipe on the frames bench/bench_pipeline.cpp times with
// shadelab, so the two can be compared like for like: same meshes, camera, light, material,
// matrices, depth test and culling, and the same Phong formula (shaders/phong.h) in GLSL.
// Cases: the Stanford dragon per fragment and per vertex (Gouraud), culling off and on
// (BM_DragonFrame); the 871,414-triangle UV sphere, culled, per fragment (BM_SphereFrame);
// 16 screen-filling quads drawn far to near (BM_OverdrawFrame).
//
//   LP_NUM_THREADS=1 llvmpipe_bench [--frames N] [--width W --height H] [--float]
//                                   [--samples S] [--default-malloc] [-v]
//   LP_NUM_THREADS=2 llvmpipe_bench ...
//
// --samples S draws into multisample renderbuffers of S samples (llvmpipe has 4 only), as
// BM_MultisampleDragonFrame does (no resolve in the frame). -v prints every timed frame. The
// columns "CPUs used" and "other CPU" (see Result and CpuTimes) say how many cores llvmpipe kept
// busy and whether another process took some.
//
// A frame is glClear (colour and depth), the draw and glFinish, so the whole frame's work
// is inside the timing, as in the benchmark's loop. Each case runs 3 untimed frames (the
// first draw JIT-compiles llvmpipe's shader variants), then N timed ones (default 20); it
// prints the median and the minimum. llvmpipe reads LP_NUM_THREADS once, when the context
// is made, so one run measures one thread count: run the tool once per count.
//
// The FBO is W x H (default 1920x1080) of GL_RGBA8, or GL_RGBA32F with --float (shadelab's
// framebuffer is RGBA32F), with GL_DEPTH_COMPONENT32F depth in both (shadelab's depth is
// 32-bit float). After the timed frames each case draws one more frame inside a
// GL_SAMPLES_PASSED query and reads the colour back: the samples that passed the depth
// test and the covered pixels are the sanity check against shadelab's fragment counts
// (dragon at 1920x1080: ~555,857 shaded fragments culled, ~1,111,400 not). The query is
// kept out of the timed frames because an active occlusion query changes llvmpipe's
// fragment code (it counts).
//
// glibc's allocator is pinned (no mmap, no trimming) unless --default-malloc: llvmpipe
// allocates its per-draw buffers (shaded vertices, 35+ MB for the dragon; scene bins)
// afresh every frame, and with glibc's defaults whether they come back as already mapped
// heap or as fresh pages depends on its adaptive mmap threshold, so a run can spend whole
// seconds, or all its frames, at up to 3x the frame time in page faults (seen on the
// per-fragment dragon at 640x360: ~310 ms per frame against ~115 ms, with 5x the faults)
// and drop to the fast state at a random frame. Pinned, every frame reuses mapped memory,
// as shadelab's renderer reuses its scratch memory: the timings compare rendering work.
//
// Needs the dragon (tools/fetch_dragon.sh); its cases are skipped with a message without it.
// Exit status: 0 on success, 1 on a GL error or a bad argument, 2 when no llvmpipe context
// could be made.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <malloc.h>
#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "llvmpipe_context.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/shaders/lighting.h"

namespace {

namespace sl = shadelab;
namespace sh = shadelab::shaders;

// Attribute 0: object-space position, 1: object-space normal, as shadelab's lighting
// shaders read them (shaders/lighting_shaders.h: transform_vertex).
constexpr const char* kPerFragmentVertexShader = R"(#version 450 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 model_view;
uniform mat3 normal_matrix;
uniform mat4 model_view_projection;
out vec3 eye_position;
out vec3 eye_normal;
void main() {
  eye_position = vec3(model_view * vec4(position, 1.0));
  eye_normal = normalize(normal_matrix * normal);
  gl_Position = model_view_projection * vec4(position, 1.0);
}
)";

// PhongModel::shade() of shaders/phong.h, shared by both evaluations.
constexpr const char* kPhongFunction = R"(
uniform vec4 light_position;  // eye space
uniform vec3 La, Ld, Ls;
uniform vec3 Ka, Kd, Ks;
uniform float shininess;
vec3 phong(vec3 p, vec3 n) {
  vec3 color = La * Ka;
  vec3 s = normalize(light_position.xyz - p);
  float s_dot_n = dot(s, n);
  color += Ld * Kd * max(s_dot_n, 0.0);
  if (s_dot_n > 0.0) {
    vec3 v = normalize(-p);
    vec3 r = reflect(-s, n);
    color += Ls * Ks * pow(max(dot(r, v), 0.0), shininess);
  }
  return color;
}
)";

constexpr const char* kPerFragmentFragmentShader = R"(
in vec3 eye_position;
in vec3 eye_normal;
layout(location = 0) out vec4 frag_color;
void main() {
  // Interpolation shortens the unit vertex normals, as PerFragmentLighting renormalizes.
  frag_color = vec4(phong(eye_position, normalize(eye_normal)), 1.0);
}
)";

constexpr const char* kPerVertexVertexShader = R"(
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 model_view;
uniform mat3 normal_matrix;
uniform mat4 model_view_projection;
out vec3 color;
void main() {
  color = phong(vec3(model_view * vec4(position, 1.0)), normalize(normal_matrix * normal));
  gl_Position = model_view_projection * vec4(position, 1.0);
}
)";

constexpr const char* kPerVertexFragmentShader = R"(#version 450 core
in vec3 color;
layout(location = 0) out vec4 frag_color;
void main() { frag_color = vec4(color, 1.0); }
)";

enum class Evaluation { PerFragment, PerVertex };

// One benchmark frame: its geometry in GL buffers and its state.
struct Case {
  std::string name;
  Evaluation evaluation = Evaluation::PerFragment;
  bool cull = false;
  sh::ShadingUniforms uniforms;
  GLuint vao = 0;
  GLsizei count = 0;  // indices, or vertices when not indexed
  bool indexed = false;
};

struct Result {
  double median_ms = 0, min_ms = 0;
  double other_cpu_percent = 0;  // see CpuTimes
  // This process's CPU time over the wall time of the timed frames: the cores llvmpipe
  // kept busy. It can exceed LP_NUM_THREADS, which counts rasterizer threads only: vertex
  // shading, setup and binning run on the calling thread, overlapping the rasterizer
  // threads whenever a draw's bins fill a scene before glFinish.
  double cpus_used = 0;
  GLuint64 samples_passed = 0;
  uint64_t covered_pixels = 0;
};

// The CPU time (clock ticks) the whole machine spent busy and this process (all its
// threads, llvmpipe's rasterizer threads included) spent, from /proc. On a small shared
// machine another process's work steals cores from llvmpipe's threads and inflates the
// frame times; the busy time that was not ours, as a share of all the CPU time that
// passed, says whether a row was measured on a quiet machine (a few percent at most).
struct CpuTimes {
  uint64_t machine_busy = 0, machine_total = 0, self = 0;

  static CpuTimes now() {
    CpuTimes t;
    if (FILE* stat = std::fopen("/proc/stat", "r")) {
      unsigned long long v[8] = {};  // user nice system idle iowait irq softirq steal
      if (std::fscanf(stat, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2],
                      &v[3], &v[4], &v[5], &v[6], &v[7]) == 8) {
        t.machine_busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];
        t.machine_total = t.machine_busy + v[3] + v[4];
      }
      std::fclose(stat);
    }
    if (FILE* stat = std::fopen("/proc/self/stat", "r")) {
      char line[1024] = {};
      if (std::fgets(line, sizeof line, stat)) {
        // Fields after the parenthesized command name, which may contain spaces: state is
        // field 3, utime and stime are fields 14 and 15.
        if (const char* rest = std::strrchr(line, ')')) {
          unsigned long long utime = 0, stime = 0;
          if (std::sscanf(rest + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
                          &stime) == 2)
            t.self = utime + stime;
        }
      }
      std::fclose(stat);
    }
    return t;
  }

  static double cpus_used(const CpuTimes& a, const CpuTimes& b, double wall_seconds) {
    return double(b.self - a.self) / double(sysconf(_SC_CLK_TCK)) / wall_seconds;
  }

  static double other_percent(const CpuTimes& a, const CpuTimes& b) {
    const double total = double(b.machine_total - a.machine_total);
    if (total <= 0) return 0;
    const double other = double(b.machine_busy - a.machine_busy) - double(b.self - a.self);
    return std::max(other, 0.0) * 100.0 / total;
  }
};

struct Options {
  int frames = 20;
  int width = 1920, height = 1080;
  int samples = 1;
  bool float_color = false;
  bool verbose = false;  // print every frame's time, in the order they ran
  bool default_malloc = false;
};

bool parse_int(const char* text, int min, int max, int& value) {
  char* end = nullptr;
  const long parsed = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || parsed < min || parsed > max) return false;
  value = int(parsed);
  return true;
}

std::optional<Options> parse_options(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--float") {
      options.float_color = true;
    } else if (arg == "-v" || arg == "--verbose") {
      options.verbose = true;
    } else if (arg == "--default-malloc") {
      options.default_malloc = true;
    } else if (arg == "--frames" && has_value &&
               parse_int(argv[i + 1], 1, 100000, options.frames)) {
      ++i;
    } else if (arg == "--width" && has_value && parse_int(argv[i + 1], 1, 16384, options.width)) {
      ++i;
    } else if (arg == "--height" && has_value && parse_int(argv[i + 1], 1, 16384, options.height)) {
      ++i;
    } else if (arg == "--samples" && has_value && parse_int(argv[i + 1], 1, 8, options.samples)) {
      ++i;
    } else {
      std::fprintf(stderr,
                   "llvmpipe_bench: bad argument '%s'\n"
                   "usage: LP_NUM_THREADS=T llvmpipe_bench [--frames N] [--width W --height H] "
                   "[--float] [--samples S] [--default-malloc] [-v]\n",
                   arg.c_str());
      return std::nullopt;
    }
  }
  return options;
}

// The llvmpipe context (llvmpipe_context.h). Returns the GL_RENDERER string, or nothing
// after printing why.
std::optional<std::string> make_context() {
  shadelab::llvmpipe::LlvmpipeContext context;
  std::string error;
  if (!shadelab::llvmpipe::make_llvmpipe_context(context, error)) {
    std::fprintf(stderr, "llvmpipe_bench: %s\n", error.c_str());
    return std::nullopt;
  }
  return context.renderer;
}

GLuint compile(GLenum type, std::initializer_list<const char*> sources) {
  std::string error;
  const GLuint shader = shadelab::llvmpipe::compile_shader(type, sources, error);
  if (!shader) {
    std::fprintf(stderr, "llvmpipe_bench: %s\n", error.c_str());
    std::exit(1);
  }
  return shader;
}

GLuint link(GLuint vertex, GLuint fragment) {
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  if (!linked) {
    std::fprintf(stderr, "llvmpipe_bench: program link failed\n");
    std::exit(1);
  }
  return program;
}

void set_uniforms(GLuint program, const sh::ShadingUniforms& u) {
  glUseProgram(program);
  auto at = [program](const char* name) { return glGetUniformLocation(program, name); };
  glUniformMatrix4fv(at("model_view"), 1, GL_FALSE, glm::value_ptr(u.model_view));
  glUniformMatrix3fv(at("normal_matrix"), 1, GL_FALSE, glm::value_ptr(u.normal_matrix));
  glUniformMatrix4fv(at("model_view_projection"), 1, GL_FALSE,
                     glm::value_ptr(u.model_view_projection));
  glUniform4fv(at("light_position"), 1, glm::value_ptr(u.light.position));
  glUniform3fv(at("La"), 1, glm::value_ptr(u.light.La));
  glUniform3fv(at("Ld"), 1, glm::value_ptr(u.light.Ld));
  glUniform3fv(at("Ls"), 1, glm::value_ptr(u.light.Ls));
  glUniform3fv(at("Ka"), 1, glm::value_ptr(u.material.Ka));
  glUniform3fv(at("Kd"), 1, glm::value_ptr(u.material.Kd));
  glUniform3fv(at("Ks"), 1, glm::value_ptr(u.material.Ks));
  glUniform1f(at("shininess"), u.material.shininess);
}

// A VAO with attribute 0 (xyz) and 1 (xyz) in separate buffers, as shadelab's Mesh holds
// them, and the index buffer when there is one.
GLuint make_vao(const std::vector<float>& positions, const std::vector<float>& normals,
                const std::vector<uint32_t>& indices) {
  GLuint vao = 0, buffers[3] = {};
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(3, buffers);
  const std::vector<float>* attributes[2] = {&positions, &normals};
  for (GLuint a = 0; a < 2; ++a) {
    glBindBuffer(GL_ARRAY_BUFFER, buffers[a]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(attributes[a]->size() * sizeof(float)),
                 attributes[a]->data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  }
  if (!indices.empty()) {
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[2]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)),
                 indices.data(), GL_STATIC_DRAW);
  }
  glBindVertexArray(0);
  return vao;
}

// The benchmark's frame: clear colour to 0 and depth to 1, draw, and wait for llvmpipe to
// finish (its rasterizer threads run behind the API calls until glFinish).
void draw_frame(const Case& c) {
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glBindVertexArray(c.vao);
  if (c.indexed)
    glDrawElements(GL_TRIANGLES, c.count, GL_UNSIGNED_INT, nullptr);
  else
    glDrawArrays(GL_TRIANGLES, 0, c.count);
  glFinish();
}

// The bound framebuffer's colour as RGBA bytes; a multisample one resolved first
// (glReadPixels refuses to read one), through a single-sample copy.
void read_resolved(const Options& options, std::vector<uint8_t>& pixels) {
  if (options.samples == 1) {
    glReadPixels(0, 0, options.width, options.height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    return;
  }
  GLint drawn = 0;
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &drawn);
  GLuint fbo = 0, color = 0;
  glGenFramebuffers(1, &fbo);
  glGenRenderbuffers(1, &color);
  glBindRenderbuffer(GL_RENDERBUFFER, color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, options.width, options.height);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
  glFramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(drawn));
  glBlitFramebuffer(0, 0, options.width, options.height, 0, 0, options.width, options.height,
                    GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  glReadPixels(0, 0, options.width, options.height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  glBindFramebuffer(GL_FRAMEBUFFER, GLuint(drawn));
  glDeleteRenderbuffers(1, &color);
  glDeleteFramebuffers(1, &fbo);
}

Result run_case(const Case& c, GLuint program, const Options& options) {
  set_uniforms(program, c.uniforms);
  if (c.cull) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
  for (int i = 0; i < 3; ++i) draw_frame(c);
  std::vector<double> ms;
  const CpuTimes cpu_before = CpuTimes::now();
  const auto timed_start = std::chrono::steady_clock::now();
  for (int i = 0; i < options.frames; ++i) {
    const auto start = std::chrono::steady_clock::now();
    draw_frame(c);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
  }
  Result result;
  const CpuTimes cpu_after = CpuTimes::now();
  result.other_cpu_percent = CpuTimes::other_percent(cpu_before, cpu_after);
  result.cpus_used = CpuTimes::cpus_used(
      cpu_before, cpu_after,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - timed_start).count());
  if (options.verbose) {
    std::printf("  %s frames (ms):", c.name.c_str());
    for (double t : ms) std::printf(" %.1f", t);
    std::printf("\n");
  }
  std::sort(ms.begin(), ms.end());
  const size_t n = ms.size();
  result.median_ms = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
  result.min_ms = ms.front();

  GLuint query = 0;
  glGenQueries(1, &query);
  glBeginQuery(GL_SAMPLES_PASSED, query);
  draw_frame(c);
  glEndQuery(GL_SAMPLES_PASSED);
  glGetQueryObjectui64v(query, GL_QUERY_RESULT, &result.samples_passed);
  glDeleteQueries(1, &query);
  // Every shaded fragment writes alpha 1 over the cleared alpha 0, so alpha tells covered
  // pixels from the background whatever the colour format (GL converts to unsigned bytes).
  std::vector<uint8_t> pixels(size_t(options.width) * options.height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  read_resolved(options, pixels);
  for (size_t i = 3; i < pixels.size(); i += 4) result.covered_pixels += pixels[i] != 0;
  return result;
}

bool check_gl(const char* where) {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return true;
  std::fprintf(stderr, "llvmpipe_bench: GL error 0x%x %s\n", error, where);
  return false;
}

// Every case, with the options read. Throws what the library throws (shadelab::Error for a
// dragon file that cannot be loaded), which main reports.
int run_cases(const Options& options) {
  // Before Mesa is loaded, so its first allocation already sees the setting (see the top
  // of the file).
  if (!options.default_malloc) {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  }
  const std::optional<std::string> renderer = make_context();
  if (!renderer) return 2;
  const char* threads = std::getenv("LP_NUM_THREADS");
  std::printf("GL_RENDERER: %s\nGL_VERSION: %s\n", renderer->c_str(),
              reinterpret_cast<const char*>(glGetString(GL_VERSION)));
  std::printf("LP_NUM_THREADS=%s\n", threads ? threads : "(unset: llvmpipe's default)");
  std::printf(
      "framebuffer %dx%d, %d sample(s), %s + DEPTH_COMPONENT32F, %d timed frames after 3 warm-up\n",
      options.width, options.height, options.samples, options.float_color ? "RGBA32F" : "RGBA8",
      options.frames);
  std::printf("malloc: %s\n",
              options.default_malloc ? "glibc defaults" : "pinned (no mmap, no trimming)");

  GLuint fbo = 0, color = 0, depth = 0;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &color);
  glBindRenderbuffer(GL_RENDERBUFFER, color);
  const GLenum color_format = options.float_color ? GL_RGBA32F : GL_RGBA8;
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, options.samples > 1 ? options.samples : 0,
                                   color_format, options.width, options.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
  glGenRenderbuffers(1, &depth);
  glBindRenderbuffer(GL_RENDERBUFFER, depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, options.samples > 1 ? options.samples : 0,
                                   GL_DEPTH_COMPONENT32F, options.width, options.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    std::fprintf(stderr, "llvmpipe_bench: framebuffer incomplete\n");
    return 1;
  }
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glViewport(0, 0, options.width, options.height);
  glClearColor(0, 0, 0, 0);
  glClearDepth(1.0);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glFrontFace(GL_CCW);

  const GLuint per_fragment =
      link(compile(GL_VERTEX_SHADER, {kPerFragmentVertexShader}),
           compile(GL_FRAGMENT_SHADER,
                   {"#version 450 core\n", kPhongFunction, kPerFragmentFragmentShader}));
  const GLuint per_vertex = link(
      compile(GL_VERTEX_SHADER, {"#version 450 core\n", kPhongFunction, kPerVertexVertexShader}),
      compile(GL_FRAGMENT_SHADER, {kPerVertexFragmentShader}));

  const float aspect = float(options.width) / float(options.height);
  std::vector<Case> cases;

  // BM_DragonFrame: the camera that frames the dragon (bench/dragon_frame.h).
  std::optional<sl::Mesh> dragon;
  if (const std::optional<std::filesystem::path> path = sl::find_dragon("full"))
    dragon = sl::load_mesh(*path);
  else
    std::printf("the dragon is not fetched (tools/fetch_dragon.sh): its cases are skipped\n");
  if (dragon) {
    const glm::mat4 view =
        glm::lookAt(glm::vec3(0, 0.12f, 0.25f), glm::vec3(0, 0.12f, 0), glm::vec3(0, 1, 0));
    sh::ShadingUniforms u = sh::make_shading_uniforms(
        view, glm::perspective(glm::radians(45.0f), aspect, 0.01f, 10.0f));
    u.light.position = view * glm::vec4(0.3f, 0.4f, 0.5f, 1.0f);
    u.material.shininess = 40.0f;
    const GLuint vao = make_vao(dragon->positions, dragon->normals, dragon->indices);
    const GLsizei count = GLsizei(dragon->indices.size());
    for (Evaluation evaluation : {Evaluation::PerFragment, Evaluation::PerVertex})
      for (bool cull : {false, true})
        cases.push_back(
            {.name = std::string("dragon ") +
                     (evaluation == Evaluation::PerFragment ? "per-fragment" : "per-vertex") +
                     (cull ? " cull" : " no-cull"),
             .evaluation = evaluation,
             .cull = cull,
             .uniforms = u,
             .vao = vao,
             .count = count,
             .indexed = true});
  }

  // BM_SphereFrame: the sphere's diameter is about 85 % of the image height.
  const sl::Mesh sphere = sl::make_uv_sphere_with_triangles(1.0f, 871414);
  {
    sh::ShadingUniforms u;
    u.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -3.0f));
    u.normal_matrix = glm::mat3(glm::transpose(glm::inverse(u.model_view)));
    u.model_view_projection =
        glm::perspective(glm::radians(45.0f), aspect, 0.1f, 100.0f) * u.model_view;
    u.light.position = glm::vec4(3.0f, 4.0f, 2.0f, 1.0f);
    u.material.shininess = 40.0f;
    cases.push_back({.name = "sphere " + std::to_string(sphere.triangle_count()) + " tri cull",
                     .evaluation = Evaluation::PerFragment,
                     .cull = true,
                     .uniforms = u,
                     .vao = make_vao(sphere.positions, sphere.normals, sphere.indices),
                     .count = GLsizei(sphere.indices.size()),
                     .indexed = true});
  }

  // BM_OverdrawFrame: positions are clip coordinates (the model-view-projection matrix is
  // the identity); the model-view matrix puts the quads 2 units in front of the eye for
  // lighting. Far to near with GL_LESS, so every fragment passes and is shaded.
  {
    constexpr int kLayers = 16;
    std::vector<float> positions, normals;
    for (int layer = 0; layer < kLayers; ++layer) {
      const float z = 0.9f - 0.1f * float(layer);
      const float corners[6][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        positions.insert(positions.end(), {c[0], c[1], z});
        normals.insert(normals.end(), {0.0f, 0.0f, 1.0f});
      }
    }
    sh::ShadingUniforms u;
    u.light.position = glm::vec4(0.5f, 0.5f, 2.0f, 1.0f);
    u.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -2.0f));
    u.material.shininess = 40.0f;
    cases.push_back({.name = "overdraw 16 quads",
                     .evaluation = Evaluation::PerFragment,
                     .cull = false,
                     .uniforms = u,
                     .vao = make_vao(positions, normals, {}),
                     .count = GLsizei(positions.size() / 3),
                     .indexed = false});
  }
  glFinish();
  if (!check_gl("during setup")) return 1;

  std::printf("\n%-28s %10s %10s %14s %12s %10s %10s\n", "case", "median ms", "min ms",
              "samples passed", "covered px", "CPUs used", "other CPU");
  for (const Case& c : cases) {
    const Result r =
        run_case(c, c.evaluation == Evaluation::PerFragment ? per_fragment : per_vertex, options);
    std::printf("%-28s %10.2f %10.2f %14llu %12llu %10.2f %9.1f%%\n", c.name.c_str(), r.median_ms,
                r.min_ms, static_cast<unsigned long long>(r.samples_passed),
                static_cast<unsigned long long>(r.covered_pixels), r.cpus_used,
                r.other_cpu_percent);
    std::fflush(stdout);
  }
  return check_gl("at the end") ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> parsed = parse_options(argc, argv);
  if (!parsed) return 1;
  try {
    return run_cases(*parsed);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "llvmpipe_bench: %s\n", error.what());
    return 1;
  }
}
