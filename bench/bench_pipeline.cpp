// Frame benchmarks of the pipeline core against the reference figures of llvmpipe on this
// machine type (../shared/design/LIBRARIES.md): 1920x1080, per-fragment Phong,
//   - the 871k-triangle Stanford dragon (tools/fetch_dragon.sh; skipped with a message
//     without it), and a UV sphere of the same triangle count: llvmpipe ~150 ms with 2
//     threads, ~205 ms with 1; Gouraud (per-vertex Phong) on the dragon ~160-170 ms;
//   - 16 overlapping screen-filling quads drawn far to near, 33M shaded fragments:
//     llvmpipe ~195 ms with 2 threads, ~360 ms with 1.
// Each iteration is a whole frame: clear colour and depth, draw, as a GL frame would.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>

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

void report(benchmark::State& state, const DrawStatistics& last) {
  const double frames = double(state.iterations());
  state.counters["Mtri/s"] = benchmark::Counter(double(last.primitives_submitted) * frames / 1e6,
                                                benchmark::Counter::kIsRate);
  state.counters["Mfrag/s"] = benchmark::Counter(
      double(last.fragment_shader_invocations) * frames / 1e6, benchmark::Counter::kIsRate);
  state.counters["fragments"] = double(last.fragment_shader_invocations);
  state.counters["helpers"] = double(last.helper_invocations);
  state.counters["vs_invocations"] = double(last.vertex_shader_invocations);
  state.counters["vertex_ms"] = double(last.vertex_stage_ns) / 1e6;
  state.counters["setup_bin_ms"] = double(last.setup_and_binning_ns) / 1e6;
  state.counters["raster_frag_ms"] = double(last.raster_and_fragment_ns) / 1e6;
}

// The timed loop: whole frames (clear colour and depth, draw), then the last frame's counts.
template <class S = shaders::PhongPerFragmentShader<>>
void run_phong_frames(benchmark::State& state, Renderer& renderer, Framebuffer& framebuffer,
                      const PipelineState& pipeline, const DrawInput& input,
                      const shaders::ShadingUniforms& uniforms) {
  // One untimed frame first: the first frame touches the renderer's scratch memory for the
  // first time (page faults worth several frames on the dragon), and a benchmark that runs
  // a frame only once or twice would time that instead of the steady frame rate.
  renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
  renderer.draw<S>(framebuffer, pipeline, input, uniforms);
  DrawStatistics last;
  for (auto _ : state) {
    renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
    last = renderer.draw<S>(framebuffer, pipeline, input, uniforms);
  }
  report(state, last);
}

// The full dragon, loaded once for all its benchmarks; nothing when it is not fetched.
const Mesh* dragon() {
  static const std::optional<Mesh> mesh = []() -> std::optional<Mesh> {
    const std::optional<std::filesystem::path> path = find_dragon("full");
    if (!path) return std::nullopt;
    return load_mesh(*path);
  }();
  return mesh ? &*mesh : nullptr;
}

// Args: threads, evaluation (0: per fragment, 1: per vertex), back-face culling (0: off,
// 1: on; the dragon is closed and wound counter-clockwise). The camera of
// ../shared/assets/README.md, which frames the dragon.
void BM_DragonFrame(benchmark::State& state) {
  const Mesh* mesh = dragon();
  if (!mesh) {
    state.SkipWithError("the dragon is not fetched: run tools/fetch_dragon.sh");
    return;
  }
  const std::vector<VertexAttribute> attributes = mesh->attributes();
  Renderer renderer({.threads = uint32_t(state.range(0))});
  Framebuffer framebuffer(kWidth, kHeight);
  PipelineState pipeline;
  pipeline.depth.test = true;
  pipeline.rasterizer.cull = state.range(2) ? CullMode::Back : CullMode::None;
  const glm::mat4 view =
      glm::lookAt(glm::vec3(0, 0.12f, 0.25f), glm::vec3(0, 0.12f, 0), glm::vec3(0, 1, 0));
  shaders::ShadingUniforms uniforms = shaders::make_shading_uniforms(
      view, glm::perspective(glm::radians(45.0f), float(kWidth) / kHeight, 0.01f, 10.0f));
  uniforms.light.position = view * glm::vec4(0.3f, 0.4f, 0.5f, 1.0f);
  uniforms.material.shininess = 40.0f;
  const DrawInput input = indexed_draw(attributes, mesh->indices);
  if (state.range(1) == 0)
    run_phong_frames(state, renderer, framebuffer, pipeline, input, uniforms);
  else
    run_phong_frames<shaders::PhongPerVertexShader<>>(state, renderer, framebuffer, pipeline, input,
                                                      uniforms);
}
BENCHMARK(BM_DragonFrame)
    ->ArgNames({"threads", "per_vertex", "cull"})
    ->ArgsProduct({{1, 2}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Args: triangles, threads, tile size.
void BM_SphereFrame(benchmark::State& state) {
  const Mesh sphere = make_uv_sphere_with_triangles(1.0f, uint32_t(state.range(0)));
  const std::vector<VertexAttribute> attributes = sphere.attributes();
  Renderer renderer({.threads = uint32_t(state.range(1)), .tile_size = uint32_t(state.range(2))});
  Framebuffer framebuffer(kWidth, kHeight);
  const DrawInput input = indexed_draw(attributes, sphere.indices);
  PipelineState pipeline;
  pipeline.depth.test = true;
  pipeline.rasterizer.cull = CullMode::Back;
  // The sphere's diameter is about 85 % of the image height, like the framed dragon.
  const auto uniforms = phong_uniforms(glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -3.0f)),
                                       float(kWidth) / kHeight);
  run_phong_frames(state, renderer, framebuffer, pipeline, input, uniforms);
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

// Args: threads, tile size. 16 screen-filling quads, far to near with GL_LESS: every
// fragment passes the depth test and is shaded, 16 x 1920 x 1080 = 33.2M fragments.
void BM_OverdrawFrame(benchmark::State& state) {
  constexpr int kLayers = 16;
  std::vector<float> positions, normals;
  for (int layer = 0; layer < kLayers; ++layer) {
    const float z = 0.9f - 0.1f * float(layer);  // NDC depth, far to near
    const float corners[6][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, -1}, {1, 1}, {-1, 1}};
    for (const auto& c : corners) {
      positions.insert(positions.end(), {c[0], c[1], z});
      normals.insert(normals.end(), {0.0f, 0.0f, 1.0f});
    }
  }
  const std::array<VertexAttribute, 2> attributes{VertexAttribute{positions, 3},
                                                  VertexAttribute{normals, 3}};
  Renderer renderer({.threads = uint32_t(state.range(0)), .tile_size = uint32_t(state.range(1))});
  Framebuffer framebuffer(kWidth, kHeight);
  DrawInput input;
  input.attributes = attributes;
  input.count = uint32_t(positions.size() / 3);
  PipelineState pipeline;
  pipeline.depth.test = true;
  // The model-view-projection matrix is the identity, so positions are clip coordinates
  // (w = 1); the model-view matrix puts the quads 2 units in front of the eye for lighting.
  shaders::ShadingUniforms uniforms;
  uniforms.light.position = glm::vec4(0.5f, 0.5f, 2.0f, 1.0f);
  uniforms.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -2.0f));
  uniforms.material.shininess = 40.0f;
  run_phong_frames(state, renderer, framebuffer, pipeline, input, uniforms);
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
  DrawStatistics last;
  for (auto _ : state)
    last = renderer.draw<shaders::ConstantColorShader>(framebuffer, pipeline, input, {});
  report(state, last);
}
BENCHMARK(BM_TinyDraw)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
}  // namespace shadelab

BENCHMARK_MAIN();
