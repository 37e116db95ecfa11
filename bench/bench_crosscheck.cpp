// Benchmarks of the Embree ray-cast cross-check mode (shadelab::crosscheck::RayCaster) at
// 1920x1080 with per-fragment Phong on 2 threads, on the Stanford dragon framed as in
// bench_pipeline.cpp, at two levels: "full" (871,414 triangles) and "res3" (47,794), with the
// same camera (tools/fetch_dragon.sh; skipped with a message without it). Measured:
//   - BM_EmbreeCoherentStreams: the reference, Embree alone on the ray cast's own rays and
//     geometry: the 16x16-pixel blocks traced as coherent streams of 256 rays with
//     rtcIntersect1M, nothing else (docs/crosscheck.md has the figures);
//   - BM_RayCastTrace: a whole ray-cast draw, with the split of its time (vertex stage, BVH
//     build, tracing, shading); its trace rate is what to hold against the reference;
//   - BM_RayCastTraceCulled: the same with back faces culled, which the ray cast emulates
//     with an intersection filter function: the filter's cost;
//   - BM_RayCastVsRaster: the ray-cast draw against the rasterizer's draw of the same frame.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "dragon_frame.h"
#include "shadelab/crosscheck/ray_cast.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/phong.h"

namespace shadelab {
namespace {

using crosscheck::kRayBlockSize;
using Clock = std::chrono::steady_clock;

constexpr uint32_t kWidth = 1920, kHeight = 1080;
constexpr uint32_t kThreads = 2;
constexpr uint32_t kRaysPerBlock = kRayBlockSize * kRayBlockSize;
constexpr uint32_t kBlocksX = (kWidth + kRayBlockSize - 1) / kRayBlockSize;
constexpr uint32_t kBlocksY = (kHeight + kRayBlockSize - 1) / kRayBlockSize;

// Every attachment the ray cast writes, so each draw starts from the same framebuffer.
const ClearValues kClearAll{
    .color = glm::vec4(0.0f), .depth = 1.0f, .primitive_id = kNoPrimitive, .draw_id = kNoDraw};

using Phong = shaders::PhongPerFragmentShader<>;

const Mesh* dragon(const std::string& level) {
  return bench::dragon_mesh(level);
}

// The dragon's draw with bench_pipeline.cpp's camera, which frames it; depth test on with
// GL_LESS and no blending, so the ray cast takes its nearest-hit way.
struct DragonFrame {
  std::vector<VertexAttribute> attributes;
  DrawInput input;
  PipelineState pipeline;
  shaders::ShadingUniforms uniforms;
  glm::mat4 projection{1.0f};
};

DragonFrame dragon_frame(const Mesh& mesh, bool cull_back) {
  DragonFrame frame;
  frame.attributes = mesh.attributes();
  frame.input = indexed_draw(frame.attributes, mesh.indices);
  frame.pipeline.depth.test = true;
  frame.pipeline.rasterizer.cull = cull_back ? CullMode::Back : CullMode::None;
  const bench::DragonCamera camera = bench::dragon_camera(float(kWidth) / kHeight);
  frame.projection = camera.projection;
  frame.uniforms = camera.uniforms;
  return frame;
}

// Maps the frame's clip space back to eye space, where the ray cast casts its rays.
crosscheck::RayCastDrawSettings ray_cast_settings(const DragonFrame& frame) {
  return {.inverse_projection = glm::inverse(glm::dmat4(frame.projection)), .draw_id = 0};
}

// The reference's Embree scene: the mesh's triangles in eye space (model-view applied in
// double, the positions the ray cast recovers from the clip positions), robust as the ray
// cast's, with no filter function.
class EyeSpaceScene {
 public:
  EyeSpaceScene(const Mesh& mesh, const glm::mat4& model_view) {
    const std::string config = "threads=" + std::to_string(kThreads);
    device_ = rtcNewDevice(config.c_str());
    if (!device_) {
      error_ = "Embree: rtcNewDevice(\"" + config + "\") failed";
      return;
    }
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree pads the buffers it allocates itself, as its 16-byte vertex loads need.
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.vertex_count()));
    auto* indices = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(uint32_t), mesh.triangle_count()));
    if (vertices && indices) {
      const glm::dmat4 to_eye(model_view);
      for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const glm::dvec4 eye = to_eye * glm::dvec4(mesh.positions[3 * v], mesh.positions[3 * v + 1],
                                                   mesh.positions[3 * v + 2], 1.0);
        for (int i = 0; i < 3; ++i) vertices[3 * v + i] = float(eye[i]);
      }
      std::copy(mesh.indices.begin(), mesh.indices.end(), indices);
      rtcCommitGeometry(geometry);
      scene_ = rtcNewScene(device_);
      rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
      rtcAttachGeometry(scene_, geometry);
      rtcCommitScene(scene_);
    }
    rtcReleaseGeometry(geometry);
    if (const RTCError code = rtcGetDeviceError(device_); code != RTC_ERROR_NONE)
      error_ = "Embree: building the reference scene failed with error " + std::to_string(code);
  }
  ~EyeSpaceScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }
  EyeSpaceScene(const EyeSpaceScene&) = delete;
  EyeSpaceScene& operator=(const EyeSpaceScene&) = delete;

  RTCScene scene() const { return scene_; }
  const std::string& error() const { return error_; }  // empty when the scene is built

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::string error_;
};

// The frame's primary rays as RayCaster::trace_block generates them: block by block (16x16
// pixels, left to right, then bottom to top), within a block quad by quad, and within a quad
// (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1); from the pixel centre's near point to its
// far point, tnear 0, tfar 1. The blocks of the top row reach past the image and hold fewer
// rays.
struct PrimaryRays {
  std::vector<RTCRayHit> rays;
  std::vector<size_t> block_start;  // block b's rays are [block_start[b], block_start[b + 1])

  size_t blocks() const { return block_start.size() - 1; }
};

PrimaryRays primary_rays(const glm::dmat4& inverse_projection) {
  PrimaryRays result;
  result.rays.reserve(size_t(kWidth) * kHeight);
  for (uint32_t block = 0; block < kBlocksX * kBlocksY; ++block) {
    result.block_start.push_back(result.rays.size());
    const uint32_t x0 = (block % kBlocksX) * kRayBlockSize, y0 = (block / kBlocksX) * kRayBlockSize;
    for (uint32_t quad = 0; quad < kRaysPerBlock / 4; ++quad) {
      for (uint32_t lane = 0; lane < 4; ++lane) {
        const uint32_t x = x0 + 2 * (quad % (kRayBlockSize / 2)) + (lane & 1);
        const uint32_t y = y0 + 2 * (quad / (kRayBlockSize / 2)) + (lane >> 1);
        if (x >= kWidth || y >= kHeight) continue;
        const double ndc_x = (x + 0.5) / (kWidth / 2.0) - 1.0;
        const double ndc_y = (y + 0.5) / (kHeight / 2.0) - 1.0;
        const glm::dvec4 near = inverse_projection * glm::dvec4(ndc_x, ndc_y, -1.0, 1.0);
        const glm::dvec4 far = inverse_projection * glm::dvec4(ndc_x, ndc_y, 1.0, 1.0);
        const glm::dvec3 origin = glm::dvec3(near) / near.w;
        const glm::dvec3 direction = glm::dvec3(far) / far.w - origin;
        RTCRayHit r{};
        r.ray.org_x = float(origin.x);
        r.ray.org_y = float(origin.y);
        r.ray.org_z = float(origin.z);
        r.ray.dir_x = float(direction.x);
        r.ray.dir_y = float(direction.y);
        r.ray.dir_z = float(direction.z);
        r.ray.tnear = 0.0f;
        r.ray.tfar = 1.0f;
        r.ray.mask = 0xFFFFFFFFu;
        r.ray.id = 4 * quad + lane;
        r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        r.hit.primID = RTC_INVALID_GEOMETRY_ID;
        result.rays.push_back(r);
      }
    }
  }
  result.block_start.push_back(result.rays.size());
  return result;
}

// Traces every block as one coherent stream; returns the rays that hit.
uint64_t trace_streams(Renderer& pool, RTCScene scene, const PrimaryRays& rays) {
  std::vector<uint32_t> block_hits(rays.blocks());
  pool.for_each_index(rays.blocks(), [&](size_t block) {
    // Embree overwrites the rays it traces (tfar, hit), so each pass traces fresh copies.
    std::array<RTCRayHit, kRaysPerBlock> stream;
    const size_t start = rays.block_start[block];
    const auto count = unsigned(rays.block_start[block + 1] - start);
    std::copy_n(rays.rays.begin() + ptrdiff_t(start), count, stream.begin());
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    // A pool thread: flush-to-zero and denormals-are-zero, as Embree asks, are set.
    rtcIntersect1M(scene, &context, stream.data(), count, sizeof(RTCRayHit));
    block_hits[block] =
        uint32_t(std::count_if(stream.begin(), stream.begin() + count, [](const RTCRayHit& r) {
          return r.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }));
  });
  uint64_t hits = 0;
  for (const uint32_t h : block_hits) hits += h;
  return hits;
}

void skip_without_dragon(benchmark::State& state, const std::string& level) {
  state.SkipWithError(
      ("the dragon (" + level + ") is not fetched: run tools/fetch_dragon.sh").c_str());
}

// The reference: Embree alone, on the ray cast's rays and geometry; only the tracing is timed.
void BM_EmbreeCoherentStreams(benchmark::State& state, const std::string& level) {
  const Mesh* mesh = dragon(level);
  if (!mesh) return skip_without_dragon(state, level);
  const DragonFrame frame = dragon_frame(*mesh, false);
  const EyeSpaceScene scene(*mesh, frame.uniforms.model_view);
  if (!scene.error().empty()) {
    state.SkipWithError(scene.error().c_str());
    return;
  }
  const PrimaryRays rays = primary_rays(ray_cast_settings(frame).inverse_projection);
  Renderer pool({.threads = kThreads});
  // One untimed pass first, so the BVH is in memory before the first timed one.
  uint64_t hits = trace_streams(pool, scene.scene(), rays);
  for (auto _ : state) hits = trace_streams(pool, scene.scene(), rays);
  state.counters["Mrays/s"] = benchmark::Counter(
      double(rays.rays.size()) * double(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
  state.counters["rays"] = double(rays.rays.size());
  state.counters["hits"] = double(hits);
}

// A whole ray-cast draw per iteration, into a cleared target (the clear is not timed); the
// counters split the last draw's time.
void run_ray_cast(benchmark::State& state, const std::string& level, bool cull_back) {
  const Mesh* mesh = dragon(level);
  if (!mesh) return skip_without_dragon(state, level);
  const DragonFrame frame = dragon_frame(*mesh, cull_back);
  const crosscheck::RayCastDrawSettings settings = ray_cast_settings(frame);
  Renderer renderer({.threads = kThreads});
  crosscheck::RayCaster caster(renderer);
  crosscheck::RayCastTarget target(kWidth, kHeight);
  // One untimed draw first: the first touches the target's and Embree's memory for the
  // first time.
  renderer.clear(target.framebuffer, kClearAll);
  crosscheck::RayCastStatistics last =
      caster.draw<Phong>(target, frame.pipeline, frame.input, frame.uniforms, settings);
  for (auto _ : state) {
    state.PauseTiming();
    renderer.clear(target.framebuffer, kClearAll);
    state.ResumeTiming();
    last = caster.draw<Phong>(target, frame.pipeline, frame.input, frame.uniforms, settings);
  }
  state.counters["trace_Mrays/s"] = double(last.rays) / double(last.trace_ns) * 1e3;
  state.counters["vertex_ms"] = double(last.vertex_ns) / 1e6;
  state.counters["build_ms"] = double(last.build_ns) / 1e6;
  state.counters["trace_ms"] = double(last.trace_ns) / 1e6;
  state.counters["shade_ms"] = double(last.shade_ns) / 1e6;
  state.counters["rays"] = double(last.rays);
  state.counters["hits"] = double(last.hits);
  if (cull_back) state.counters["culled_hits"] = double(last.culled_hits);
}

// Nearest hit without a filter function: Embree's own traversal.
void BM_RayCastTrace(benchmark::State& state, const std::string& level) {
  run_ray_cast(state, level, false);
}

// Back faces culled: every hit goes through the filter function, which rejects the back
// faces and lets the traversal go on.
void BM_RayCastTraceCulled(benchmark::State& state, const std::string& level) {
  run_ray_cast(state, level, true);
}

// Each iteration draws the frame once with the rasterizer and once with the ray cast, back
// to back, so the machine's drift moves both alike; each is timed from the draw call to its
// return, its clear before it left out.
void BM_RayCastVsRaster(benchmark::State& state, const std::string& level) {
  const Mesh* mesh = dragon(level);
  if (!mesh) return skip_without_dragon(state, level);
  const DragonFrame frame = dragon_frame(*mesh, false);
  const crosscheck::RayCastDrawSettings settings = ray_cast_settings(frame);
  Renderer renderer({.threads = kThreads});
  crosscheck::RayCaster caster(renderer);
  Framebuffer framebuffer(kWidth, kHeight);
  crosscheck::RayCastTarget target(kWidth, kHeight);
  auto raster = [&] {
    renderer.clear(framebuffer, {.color = glm::vec4(0.0f), .depth = 1.0f});
    const auto start = Clock::now();
    renderer.draw<Phong>(framebuffer, frame.pipeline, frame.input, frame.uniforms);
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  };
  auto ray_cast = [&] {
    renderer.clear(target.framebuffer, kClearAll);
    const auto start = Clock::now();
    caster.draw<Phong>(target, frame.pipeline, frame.input, frame.uniforms, settings);
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  };
  // Untimed first draws: both touch their scratch memory for the first time.
  raster();
  ray_cast();
  double raster_ms = 0, ray_cast_ms = 0;
  for (auto _ : state) {
    raster_ms += raster();
    ray_cast_ms += ray_cast();
  }
  const double iterations = double(state.iterations());
  state.counters["raster_ms"] = raster_ms / iterations;
  state.counters["raycast_ms"] = ray_cast_ms / iterations;
  state.counters["ratio"] = ray_cast_ms / raster_ms;
}

// Each benchmark on both levels of the dragon, named BM_.../full and BM_.../res3.
#define SHADELAB_DRAGON_BENCHMARK(function)              \
  BENCHMARK_CAPTURE(function, full, std::string("full")) \
      ->Unit(benchmark::kMillisecond)                    \
      ->UseRealTime();                                   \
  BENCHMARK_CAPTURE(function, res3, std::string("res3")) \
      ->Unit(benchmark::kMillisecond)                    \
      ->UseRealTime()

SHADELAB_DRAGON_BENCHMARK(BM_EmbreeCoherentStreams);
SHADELAB_DRAGON_BENCHMARK(BM_RayCastTrace);
SHADELAB_DRAGON_BENCHMARK(BM_RayCastTraceCulled);
SHADELAB_DRAGON_BENCHMARK(BM_RayCastVsRaster);

}  // namespace
}  // namespace shadelab

BENCHMARK_MAIN();
