// Frame benchmarks of the pipeline, the same frames tools/llvmpipe_bench times with Mesa's
// llvmpipe (docs/performance.md has both sides' figures): 1920x1080, Phong,
//   - the 871k-triangle Stanford dragon (tools/fetch_dragon.sh; skipped with a message
//     without it), per fragment and per vertex, and a UV sphere of the same triangle count;
//   - 16 overlapping screen-filling quads drawn far to near, 33M shaded fragments.
// Each iteration is a whole frame: clear colour and depth, draw, as a GL frame would.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>

#include "dragon_frame.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/phong.h"
#include "shadelab/shaders/unlit.h"

namespace shadelab {
namespace {

constexpr uint32_t kWidth = 1920, kHeight = 1080;

shaders::ShadingUniforms phong_uniforms(const glm::mat4& model_view, float aspect) {
  shaders::ShadingUniforms u;
  u.model_view = model_view;
  u.normal_matrix = glm::mat3(glm::transpose(glm::inverse(model_view)));
  u.model_view_projection =
      glm::perspective(glm::radians(45.0f), aspect, 0.1f, 100.0f) * model_view;
  u.light.position = glm::vec4(3.0f, 4.0f, 2.0f, 1.0f);
  u.material.shininess = 40.0f;
  return u;
}

// The counters of a benchmark's frames: `last` is the last frame's statistics (the counts
// are the same in every frame), `sum` every timed frame's added up. Stage times are means
// over the frames, like the frame time. The frames are drawn as a program draws them, with
// the renderer's defaults, so the tile pass is not split (bench_sweep splits it).
void report(benchmark::State& state, const DrawStatistics& last, const DrawStatistics& sum) {
  const double frames = double(state.iterations());
  const auto mean_ms = [frames](uint64_t total_ns) { return double(total_ns) / 1e6 / frames; };
  state.counters["Mtri/s"] = benchmark::Counter(double(last.primitives_submitted) * frames / 1e6,
                                                benchmark::Counter::kIsRate);
  state.counters["Mfrag/s"] = benchmark::Counter(
      double(last.fragment_shader_invocations) * frames / 1e6, benchmark::Counter::kIsRate);
  state.counters["fragments"] = double(last.fragment_shader_invocations);
  state.counters["helpers"] = double(last.helper_invocations);
  state.counters["vs_invocations"] = double(last.vertex_shader_invocations);
  state.counters["vertex_ms"] = mean_ms(sum.vertex_stage_ns);
  state.counters["setup_bin_ms"] = mean_ms(sum.setup_and_binning_ns);
  state.counters["raster_frag_ms"] = mean_ms(sum.raster_and_fragment_ns);
}

// One frame's draw: its mesh data, state and uniforms, and which Phong evaluation.
struct Frame {
  std::vector<float> positions, normals;  // owned geometry (the overdraw quads)
  std::vector<VertexAttribute> attributes;
  DrawInput input;
  PipelineState pipeline;
  shaders::ShadingUniforms uniforms;
  bool per_vertex = false;
};

DrawStatistics draw_frame(Renderer& renderer, Framebuffer& framebuffer, const Frame& frame) {
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
  if (frame.per_vertex)
    return renderer.draw<shaders::PhongPerVertexShader<>>(framebuffer, frame.pipeline, frame.input,
                                                          frame.uniforms);
  return renderer.draw<shaders::PhongPerFragmentShader<>>(framebuffer, frame.pipeline, frame.input,
                                                          frame.uniforms);
}

// The timed loop: whole frames (clear colour and depth, draw), then the last frame's counts.
void run_frames(benchmark::State& state, Renderer& renderer, const Frame& frame,
                const FramebufferLayout& layout = {}) {
  Framebuffer framebuffer(kWidth, kHeight, layout);
  // One untimed frame first: the first frame touches the renderer's scratch memory for the
  // first time (page faults worth several frames on the dragon), and a benchmark that runs
  // a frame only once or twice would time that instead of the steady frame rate.
  draw_frame(renderer, framebuffer, frame);
  DrawStatistics last, sum;
  for (auto _ : state) {
    last = draw_frame(renderer, framebuffer, frame);
    sum += last;
  }
  report(state, last, sum);
}

// The full dragon, loaded once for all its benchmarks; nothing when it is not fetched.
const Mesh* dragon() {
  return bench::dragon_mesh("full");
}

// The dragon with the camera that frames it (dragon_frame.h); back faces
// culled or not (it is closed and wound counter-clockwise).
Frame dragon_frame(const Mesh& mesh, bool per_vertex, bool cull) {
  Frame frame;
  frame.attributes = mesh.attributes();
  frame.input = indexed_draw(frame.attributes, mesh.indices);
  frame.pipeline.depth.test = true;
  frame.pipeline.rasterizer.cull = cull ? CullMode::Back : CullMode::None;
  frame.uniforms = bench::dragon_camera(float(kWidth) / kHeight).uniforms;
  frame.per_vertex = per_vertex;
  return frame;
}

// The sphere, back faces culled, its diameter about 85 % of the image height.
Frame sphere_frame(const Mesh& sphere) {
  Frame frame;
  frame.attributes = sphere.attributes();
  frame.input = indexed_draw(frame.attributes, sphere.indices);
  frame.pipeline.depth.test = true;
  frame.pipeline.rasterizer.cull = CullMode::Back;
  frame.uniforms = phong_uniforms(glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -3.0f)),
                                  float(kWidth) / kHeight);
  return frame;
}

// 16 screen-filling quads, far to near with GL_LESS: every fragment passes the depth test
// and is shaded, 16 x 1920 x 1080 = 33.2M fragments.
Frame overdraw_frame() {
  constexpr int kLayers = 16;
  Frame frame;
  for (int layer = 0; layer < kLayers; ++layer) {
    const float z = 0.9f - 0.1f * float(layer);  // NDC depth, far to near
    const float corners[6][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, -1}, {1, 1}, {-1, 1}};
    for (const auto& c : corners) {
      frame.positions.insert(frame.positions.end(), {c[0], c[1], z});
      frame.normals.insert(frame.normals.end(), {0.0f, 0.0f, 1.0f});
    }
  }
  frame.attributes = {VertexAttribute{frame.positions, 3}, VertexAttribute{frame.normals, 3}};
  frame.input.attributes = frame.attributes;
  frame.input.count = uint32_t(frame.positions.size() / 3);
  frame.pipeline.depth.test = true;
  // The model-view-projection matrix is the identity, so positions are clip coordinates
  // (w = 1); the model-view matrix puts the quads 2 units in front of the eye for lighting.
  frame.uniforms.light.position = glm::vec4(0.5f, 0.5f, 2.0f, 1.0f);
  frame.uniforms.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -2.0f));
  frame.uniforms.material.shininess = 40.0f;
  return frame;
}

// Args: threads, evaluation (0: per fragment, 1: per vertex), back-face culling (0, 1).
void BM_DragonFrame(benchmark::State& state) {
  const Mesh* mesh = dragon();
  if (!mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  Renderer renderer({.threads = uint32_t(state.range(0))});
  run_frames(state, renderer, dragon_frame(*mesh, state.range(1) != 0, state.range(2) != 0));
}
BENCHMARK(BM_DragonFrame)
    ->ArgNames({"threads", "per_vertex", "cull"})
    ->ArgsProduct({{1, 2}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The dragon frame (per-fragment Phong, no culling) into a framebuffer of 1, 2, 4 or 8
// samples, shaded once per pixel: what multisampling costs (issue 30's frame at 4).
void BM_MultisampleDragonFrame(benchmark::State& state) {
  const Mesh* mesh = dragon();
  if (!mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  Renderer renderer({.threads = uint32_t(state.range(0))});
  run_frames(state, renderer, dragon_frame(*mesh, false, false),
             {.samples = uint32_t(state.range(1))});
}
BENCHMARK(BM_MultisampleDragonFrame)
    ->ArgNames({"threads", "samples"})
    ->ArgsProduct({{1, 2}, {1, 2, 4, 8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same frame at 4 samples shaded per sample (min_sample_shading 1: Phong at every
// covered sample), against BM_MultisampleDragonFrame's per-pixel 4x frame.
void BM_SampleShadedDragonFrame(benchmark::State& state) {
  const Mesh* mesh = dragon();
  if (!mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  Renderer renderer({.threads = uint32_t(state.range(0))});
  Frame frame = dragon_frame(*mesh, false, false);
  frame.pipeline.multisample.min_sample_shading = 1.0f;
  run_frames(state, renderer, frame, {.samples = 4});
}
BENCHMARK(BM_SampleShadedDragonFrame)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// What tracing costs: the dragon frame (2 threads, per-fragment Phong) drawn without a
// trace (arg 0), with one traced pixel at the image centre (1), and with a 32x32 traced
// rectangle there (2). Without a trace the fragment stage tests one pointer per batch.
void BM_TracedDragonFrame(benchmark::State& state) {
  const Mesh* mesh = dragon();
  if (!mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  Renderer renderer({.threads = 2});
  const Frame frame = dragon_frame(*mesh, false, false);
  Framebuffer framebuffer(kWidth, kHeight);
  const int32_t half = state.range(0) == 2 ? 16 : state.range(0) == 1 ? 1 : 0;
  const int32_t cx = int32_t(kWidth / 2), cy = int32_t(kHeight / 2);
  auto draw = [&] {
    renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
    if (half == 0)
      return std::pair{renderer.draw<shaders::PhongPerFragmentShader<>>(
                           framebuffer, frame.pipeline, frame.input, frame.uniforms),
                       size_t(0)};
    DrawTrace trace{{{cx - half + 1, cy - half + 1, cx + half, cy + half}}, {}};
    const DrawStatistics stats = renderer.draw<shaders::PhongPerFragmentShader<>>(
        framebuffer, frame.pipeline, frame.input, frame.uniforms, &trace);
    return std::pair{stats, trace.fragments.size()};
  };
  draw();
  std::pair<DrawStatistics, size_t> last;
  DrawStatistics sum;
  for (auto _ : state) {
    last = draw();
    sum += last.first;
  }
  report(state, last.first, sum);
  state.counters["traced_fragments"] = double(last.second);
}
BENCHMARK(BM_TracedDragonFrame)
    ->ArgName("trace")
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Args: triangles, threads, tile size.
void BM_SphereFrame(benchmark::State& state) {
  const Mesh sphere = make_uv_sphere_with_triangles(1.0f, uint32_t(state.range(0)));
  Renderer renderer({.threads = uint32_t(state.range(1)), .tile_size = uint32_t(state.range(2))});
  run_frames(state, renderer, sphere_frame(sphere));
}
BENCHMARK(BM_SphereFrame)
    ->ArgNames({"triangles", "threads", "tile"})
    ->Args({871414, 1, 128})
    ->Args({871414, 2, 128})
    ->Args({871414, 2, 16})
    ->Args({871414, 2, 32})
    ->Args({871414, 2, 64})
    ->Args({871414, 2, 256})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Args: threads, tile size.
void BM_OverdrawFrame(benchmark::State& state) {
  Renderer renderer({.threads = uint32_t(state.range(0)), .tile_size = uint32_t(state.range(1))});
  run_frames(state, renderer, overdraw_frame());
}
BENCHMARK(BM_OverdrawFrame)
    ->ArgNames({"threads", "tile"})
    ->Args({1, 128})
    ->Args({2, 128})
    ->Args({2, 16})
    ->Args({2, 32})
    ->Args({2, 64})
    ->Args({2, 256})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The 1 -> 2 thread speed-up, measured so that the machine's drift cannot bias it: each
// iteration draws the frame once with a 1-thread and once with a 2-thread renderer, back
// to back, and the speed-up is the median over iterations of the pair's time ratio: a shared
// VM's speed drifts between runs, so two benchmarks run minutes apart would give a ratio
// that says more about the drift than about the pipeline. The iteration's
// time is the pair's. Args: the frame (0: sphere, 1: dragon culled, 2: dragon, 3: overdraw),
// tile size.
void BM_ThreadScaling(benchmark::State& state) {
  const Mesh* mesh = dragon();
  const int kind = int(state.range(0));
  if ((kind == 1 || kind == 2) && !mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  const Mesh sphere = kind == 0 ? make_uv_sphere_with_triangles(1.0f, 871414) : Mesh{};
  const Frame frame = kind == 0   ? sphere_frame(sphere)
                      : kind == 3 ? overdraw_frame()
                                  : dragon_frame(*mesh, false, kind == 1);
  const uint32_t tile = uint32_t(state.range(1));
  Renderer one({.threads = 1, .tile_size = tile}), two({.threads = 2, .tile_size = tile});
  Framebuffer framebuffer(kWidth, kHeight);
  draw_frame(one, framebuffer, frame);
  draw_frame(two, framebuffer, frame);
  using Clock = std::chrono::steady_clock;
  std::vector<double> ratios, one_ms, two_ms;
  for (auto _ : state) {
    const auto start = Clock::now();
    draw_frame(one, framebuffer, frame);
    const auto middle = Clock::now();
    draw_frame(two, framebuffer, frame);
    const auto end = Clock::now();
    one_ms.push_back(std::chrono::duration<double, std::milli>(middle - start).count());
    two_ms.push_back(std::chrono::duration<double, std::milli>(end - middle).count());
    ratios.push_back(one_ms.back() / two_ms.back());
  }
  const auto median = [](std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
  };
  state.counters["speedup"] = median(ratios);
  state.counters["1thread_ms"] = median(one_ms);
  state.counters["2threads_ms"] = median(two_ms);
}
BENCHMARK(BM_ThreadScaling)
    ->ArgNames({"frame", "tile"})
    ->ArgsProduct({{0, 1, 2, 3}, {128}})
    ->MinTime(3.0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// glClear of a 1080p colour and depth buffer (41 MB of stores), which every frame above
// includes. Arg: threads.
void BM_ClearFrame(benchmark::State& state) {
  Renderer renderer({.threads = uint32_t(state.range(0))});
  Framebuffer framebuffer(kWidth, kHeight);
  for (auto _ : state) renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
}
BENCHMARK(BM_ClearFrame)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The fixed cost of a draw: one small triangle into a 64x64 framebuffer.
void BM_TinyDraw(benchmark::State& state) {
  const std::vector<float> positions{-0.5f, -0.5f, 0, 1, 0.5f, -0.5f, 0, 1, 0, 0.5f, 0, 1};
  const VertexAttribute attribute{positions, 4};
  Renderer renderer({.threads = uint32_t(state.range(0))});
  Framebuffer framebuffer(64, 64);
  DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 3;
  const PipelineState pipeline;
  DrawStatistics last, sum;
  for (auto _ : state) {
    last = renderer.draw<shaders::ConstantColorShader>(framebuffer, pipeline, input, {});
    sum += last;
  }
  report(state, last, sum);
}
BENCHMARK(BM_TinyDraw)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// What the isolated import costs (load_mesh.h): the fork and the mesh sent back through a
// pipe, against the import in this process. Args: isolated (0, 1); the bunny's OBJ and
// the full dragon's PLY (skipped unless fetched).
void BM_LoadMesh(benchmark::State& state, const std::string& mesh) {
  std::optional<std::filesystem::path> path;
  if (mesh == "bunny") path = asset_path("bunny.obj");
  if (mesh == "dragon") path = find_dragon("full");
  if (!path) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  MeshLoadOptions options;
  options.isolate_import = state.range(0) != 0;
  uint32_t triangles = 0;
  for (auto _ : state) triangles = load_mesh(*path, options).triangle_count();
  state.counters["triangles"] = triangles;
}
BENCHMARK_CAPTURE(BM_LoadMesh, bunny, std::string("bunny"))
    ->ArgName("isolated")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_LoadMesh, dragon, std::string("dragon"))
    ->ArgName("isolated")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace shadelab

BENCHMARK_MAIN();
