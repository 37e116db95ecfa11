// The per-vertex against per-fragment sweep: mesh density x resolution x shading model x
// threads, each run one frame (clear, one draw) of a mesh framed to fill most of the
// image, back faces culled, depth test GL_LESS. Each run reports, besides the frame time,
// the counts and stage times tools/bench_report.py plots (docs/benchmarks.md has the
// list): what per-vertex and per-fragment lighting cost as triangles per covered pixel
// grow, and where the two cross. The sample count is a dimension too: per-fragment Phong
// into 4 samples shaded per pixel and per sample (min_sample_shading 1), the multisample
// version of the same question.
//
// Run names: sweep/MESH/WxH/MODEL/threads:N. tools/bench_sweep.sh runs all of them and
// writes the report; --benchmark_filter picks a subset (e.g. sweep/sphere-.*/256x256/).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/phong.h"

namespace shadelab {
namespace {

struct Resolution {
  uint32_t width, height;
};
constexpr Resolution kResolutions[] = {{256, 256}, {512, 512}, {1280, 720}, {1920, 1080}};

// UV spheres of n x n stacks and slices: 2 n (n - 1) triangles, from about a hundred to
// about four million.
constexpr uint32_t kSphereSubdivisions[] = {8, 16, 32, 64, 128, 256, 512, 1024, 1448};

// A mesh of the sweep, built on first use and kept: the largest sphere takes seconds.
struct SweepMesh {
  std::string name;
  std::function<Mesh()> build;
  std::unique_ptr<Mesh> mesh;
  const Mesh& get() {
    if (!mesh) mesh = std::make_unique<Mesh>(build());
    return *mesh;
  }
};

std::string count_name(uint64_t count) {
  if (count >= 1000000) return std::to_string((count + 500000) / 1000000) + "m";
  if (count >= 1000) return std::to_string((count + 500) / 1000) + "k";
  return std::to_string(count);
}

std::vector<SweepMesh>& sweep_meshes() {
  static std::vector<SweepMesh> meshes = [] {
    std::vector<SweepMesh> list;
    for (const uint32_t n : kSphereSubdivisions)
      list.push_back({"sphere-" + count_name(2ull * n * (n - 1)),
                      [n] { return make_uv_sphere(1.0f, n, n); },
                      {}});
    list.push_back({"bunny", [] { return load_mesh(asset_path("bunny.obj")); }, {}});
    list.push_back({"teapot", [] { return load_mesh(asset_path("teapot.obj")); }, {}});
    // The dragon's levels by their names in the sweep (not fetched: tools/fetch_dragon.sh).
    const std::pair<const char*, const char*> dragons[] = {{"res4", "dragon-res4"},
                                                           {"res3", "dragon-res3"},
                                                           {"res2", "dragon-res2"},
                                                           {"full", "dragon"}};
    for (const auto& [level, name] : dragons)
      if (const std::optional<std::filesystem::path> path = find_dragon(level))
        list.push_back({name, [file = *path] { return load_mesh(file); }, {}});
    return list;
  }();
  return meshes;
}

// A camera that frames the mesh's bounding sphere (about its bounding box's centre) in
// 85 % of the image height (or width, when that is smaller), looking down -z from slightly above,
// with the light over the viewer's right shoulder.
shaders::ShadingUniforms framing_uniforms(const Mesh& mesh, const Resolution& resolution) {
  glm::vec3 low(INFINITY), high(-INFINITY);
  for (size_t i = 0; i + 2 < mesh.positions.size(); i += 3) {
    const glm::vec3 p(mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]);
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  const glm::vec3 center = (low + high) * 0.5f;
  float radius = 0.0f;
  for (size_t i = 0; i + 2 < mesh.positions.size(); i += 3)
    radius = std::max(radius, glm::length(glm::vec3(mesh.positions[i], mesh.positions[i + 1],
                                                    mesh.positions[i + 2]) -
                                          center));
  const float aspect = float(resolution.width) / float(resolution.height);
  const float fovy = glm::radians(45.0f);
  const float half_fov = std::atan(std::tan(fovy / 2) * std::min(1.0f, aspect));
  const float distance = radius / std::sin(half_fov) / 0.85f;
  const glm::vec3 eye = center + glm::normalize(glm::vec3(0.0f, 0.3f, 1.0f)) * distance;
  const glm::mat4 view = glm::lookAt(eye, center, glm::vec3(0, 1, 0));
  const glm::mat4 projection =
      glm::perspective(fovy, aspect, distance * 0.05f, distance + 2.0f * radius);
  shaders::ShadingUniforms uniforms = shaders::make_shading_uniforms(view, projection);
  uniforms.light.position = view * glm::vec4(eye + glm::vec3(distance, distance, 0.0f), 1.0f);
  uniforms.material.shininess = 40.0f;
  return uniforms;
}

using DrawFunction = DrawStatistics (*)(Renderer&, Framebuffer&, const PipelineState&,
                                        const DrawInput&, const shaders::ShadingUniforms&);

template <class S>
DrawStatistics draw_with(Renderer& renderer, Framebuffer& framebuffer, const PipelineState& state,
                         const DrawInput& input, const shaders::ShadingUniforms& uniforms) {
  return renderer.draw<S>(framebuffer, state, input, uniforms);
}

struct Model {
  const char* name;  // the registry's name (docs/scene-format.md), or a multisample one
  DrawFunction draw;
  uint32_t samples = 1;
  float min_sample_shading = 0.0f;
};
const Model kModels[] = {
    {"phong.per-vertex", draw_with<shaders::PhongPerVertexShader<>>},
    {"phong.per-fragment", draw_with<shaders::PhongPerFragmentShader<>>},
    {"diffuse.per-vertex", draw_with<shaders::DiffusePerVertexShader<>>},
    {"diffuse.per-fragment", draw_with<shaders::DiffusePerFragmentShader<>>},
    {"phong.per-vertex.flat",
     draw_with<shaders::PhongPerVertexShader<shaders::Sides::One, Qualifier::Flat>>},
    {"phong.per-pixel-4x", draw_with<shaders::PhongPerFragmentShader<>>, 4, 0.0f},
    {"phong.per-sample-4x", draw_with<shaders::PhongPerFragmentShader<>>, 4, 1.0f},
};

double ms(uint64_t ns) {
  return double(ns) / 1e6;
}

void run_sweep(benchmark::State& state, SweepMesh& sweep_mesh, Resolution resolution,
               const Model& model, uint32_t threads) {
  const Mesh& mesh = sweep_mesh.get();
  const std::vector<VertexAttribute> attributes = mesh.attributes();
  const DrawInput input = indexed_draw(attributes, mesh.indices);
  PipelineState pipeline;
  pipeline.depth.test = true;
  pipeline.rasterizer.cull = CullMode::Back;
  pipeline.multisample.min_sample_shading = model.min_sample_shading;
  const shaders::ShadingUniforms uniforms = framing_uniforms(mesh, resolution);
  // The split of the tile pass (RendererOptions::time_stages) is what the report fits.
  Renderer renderer({.threads = threads, .time_stages = true});
  Framebuffer framebuffer(resolution.width, resolution.height, {.samples = model.samples});
  // A frame is a clear and the draw; the clear is timed apart, as no stage of the draw.
  uint64_t clear_ns = 0;
  const auto frame = [&] {
    const auto start = std::chrono::steady_clock::now();
    renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
    clear_ns += uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::steady_clock::now() - start)
                             .count());
    return model.draw(renderer, framebuffer, pipeline, input, uniforms);
  };
  // One untimed frame: the first touches the renderer's scratch memory (page faults).
  frame();
  clear_ns = 0;
  // The counts are the same in every frame; the stage times are means over the timed
  // frames, like the frame time. One frame's split alone is at the mercy of a single
  // preemption inside one of its sampled batches (fragment_stage.h), which the split
  // scales up by the sampling interval.
  DrawStatistics last, sum;
  for (auto _ : state) {
    last = frame();
    sum += last;
  }
  const double frames = double(state.iterations());
  const auto mean_ms = [frames](uint64_t total_ns) { return ms(total_ns) / frames; };

  // A pixel is covered where its sample 0 is (the one a resolve takes the depth of).
  uint64_t covered = 0;
  for (size_t p = 0; p < framebuffer.pixel_count(); ++p)
    covered += framebuffer.depth_data()[p * model.samples] < 1.0f ? 1 : 0;
  const uint64_t lanes = last.fragment_shader_invocations + last.helper_invocations;
  auto& c = state.counters;
  c["triangles"] = double(mesh.indices.size() / 3);
  c["vertices"] = double(mesh.vertex_count());
  c["covered_pixels"] = double(covered);
  c["vs_invocations"] = double(last.vertex_shader_invocations);
  c["fs_invocations"] = double(last.fragment_shader_invocations);
  c["helpers"] = double(last.helper_invocations);
  c["multi_triangle_lanes"] = double(last.multi_triangle_batch_lanes);
  c["vertex_ms"] = mean_ms(sum.vertex_stage_ns);
  c["setup_bin_ms"] = mean_ms(sum.setup_and_binning_ns);
  c["raster_ms"] = mean_ms(sum.rasterization_ns);
  c["shading_ms"] = mean_ms(sum.fragment_shading_ns);
  c["output_ms"] = mean_ms(sum.output_ns);
  c["idle_ms"] = mean_ms(sum.raster_idle_ns);
  c["clear_ms"] = mean_ms(clear_ns);
  c["ns_per_vertex"] = last.vertex_shader_invocations ? mean_ms(sum.vertex_stage_ns) * 1e6 /
                                                            double(last.vertex_shader_invocations)
                                                      : 0.0;
  c["ns_per_fragment"] = lanes ? mean_ms(sum.fragment_shading_ns) * 1e6 / double(lanes) : 0.0;
  c["Mtri/s"] = benchmark::Counter(double(mesh.indices.size() / 3) * frames / 1e6,
                                   benchmark::Counter::kIsRate);
  c["Mfrag/s"] = benchmark::Counter(double(last.fragment_shader_invocations) * frames / 1e6,
                                    benchmark::Counter::kIsRate);
  c["threads"] = double(renderer.threads());
  c["samples"] = double(model.samples);
  c["width"] = double(resolution.width);
  c["height"] = double(resolution.height);
}

// 1, 2 and the machine's count of threads, each once.
std::vector<uint32_t> thread_counts() {
  std::vector<uint32_t> counts{1, 2, std::max(1u, std::thread::hardware_concurrency())};
  std::sort(counts.begin(), counts.end());
  counts.erase(std::unique(counts.begin(), counts.end()), counts.end());
  return counts;
}

void register_sweep() {
  for (SweepMesh& mesh : sweep_meshes())
    for (const Resolution& resolution : kResolutions)
      for (const Model& model : kModels)
        for (const uint32_t threads : thread_counts()) {
          const std::string name = "sweep/" + mesh.name + "/" + std::to_string(resolution.width) +
                                   "x" + std::to_string(resolution.height) + "/" + model.name +
                                   "/threads:" + std::to_string(threads);
          benchmark::RegisterBenchmark(name.c_str(), run_sweep, std::ref(mesh), resolution,
                                       std::cref(model), threads)
              ->Unit(benchmark::kMillisecond)
              ->UseRealTime();
        }
}

}  // namespace
}  // namespace shadelab

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  shadelab::register_sweep();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
