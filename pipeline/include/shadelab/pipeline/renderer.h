// The entry point: a Renderer owns the threads and scratch memory, and draws.
//
//   shadelab::Renderer renderer({.threads = 2});
//   shadelab::Framebuffer framebuffer(640, 480);
//   shadelab::DrawStatistics stats =
//       renderer.draw<MyShader>(framebuffer, state, input, uniforms);
//
// A draw runs the whole pipeline: vertex stage -> primitive assembly, clipping, setup and
// binning -> tiles rasterized and shaded in parallel. The pipeline is compiled once, in the
// library; what depends on the shader is its kernel (kernel.h), which draw<S> builds from a
// C++ shader struct and draw(..., kernel, ...) takes from anywhere (a plugin, a GLSL
// program). The result is bit-identical for every thread count and tile size. One Renderer
// draws one draw at a time (concurrent calls are serialized); use one Renderer per thread to
// draw in parallel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/shader.h"
#include "shadelab/core/state.h"
#include "shadelab/core/statistics.h"
#include "shadelab/core/trace.h"
#include "shadelab/core/vertex_input.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Larger tiles than llvmpipe's 64 mean fewer bin entries and less per-tile setup of each
// triangle (docs/performance.md compares the sizes); 128 rather than 256 keeps 135 tiles at
// 1080p, enough to balance many more than two threads.
inline constexpr uint32_t kDefaultTileSize = 128;
inline constexpr uint32_t kMinTileSize = 8;
inline constexpr uint32_t kMaxTileSize = 1024;

// An instanced draw's bound on instance_count: each instance is a pass of the whole
// pipeline, and 2^24 passes of even a tiny draw take about a minute.
inline constexpr uint32_t kMaxInstances = 1u << 24;

// gl_VertexID bound for draws without attributes (vertex shaders that generate geometry
// from gl_VertexID); it bounds the per-draw vertex storage at 2^24 vertices.
inline constexpr uint32_t kMaxAttributelessVertices = 1u << 24;

// glClear's values; an attachment whose value is absent is left alone.
struct ClearValues {
  std::optional<glm::vec4> color{};  // every colour attachment
  std::optional<float> depth{};
  std::optional<uint32_t> primitive_id{};
  std::optional<uint32_t> draw_id{};
  bool fragment_counts = false;  // overdraw and the quad masks to 0
};

struct RendererOptions {
  uint32_t threads = 0;                   // 0: one per hardware thread; 1: the calling thread only
  uint32_t tile_size = kDefaultTileSize;  // even, kMinTileSize to kMaxTileSize
  // Split each draw's tile pass into rasterization, shading, output and idle time
  // (DrawStatistics): samples one batch of quads in 32, under 1 % of a frame. Off, those
  // four read as the whole pass in rasterization_ns.
  bool time_stages = false;
};

class Renderer {
 public:
  explicit Renderer(RendererOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  uint32_t threads() const;
  uint32_t tile_size() const;

  // Draws with `kernel`, whose uniforms are `uniforms` (of kernel.uniforms_size bytes).
  // Throws shadelab::Error, naming the draw, for invalid input (a kernel check_kernel
  // refuses, uniforms of another size, bad state or vertex input); exceptions a shader
  // throws propagate, with the renderer still usable. With `trace`, records every fragment
  // generated on trace->request's pixels into trace->fragments (core/trace.h); without,
  // the draw does no tracing work at all.
  DrawStatistics draw(Framebuffer& framebuffer, const PipelineState& state, const DrawInput& input,
                      const ShaderKernel& kernel, UniformBlock uniforms,
                      DrawTrace* trace = nullptr);

  // glMultiDrawElementsBaseVertex, glMultiDrawArrays: the draws of `draws` one after the
  // other, each its own draw (its own draw id and statistics, in order), with gl_DrawID
  // (VertexAttributes::draw_index()) its place in the list. Every draw is checked, its
  // indices included, before the first one is drawn: a refused list draws nothing.
  std::vector<DrawStatistics> multi_draw(Framebuffer& framebuffer, const PipelineState& state,
                                         std::span<const DrawInput> draws,
                                         const ShaderKernel& kernel, UniformBlock uniforms,
                                         DrawTrace* trace = nullptr);

  // Draws with the C++ shader struct S (shader.h): its kernel, instantiated here.
  template <Shader S>
  DrawStatistics draw(Framebuffer& framebuffer, const PipelineState& state, const DrawInput& input,
                      const typename S::Uniforms& uniforms, DrawTrace* trace = nullptr) {
    return draw(framebuffer, state, input, shader_kernel<S>(), UniformBlock::of(uniforms), trace);
  }

  template <Shader S>
  std::vector<DrawStatistics> multi_draw(Framebuffer& framebuffer, const PipelineState& state,
                                         std::span<const DrawInput> draws,
                                         const typename S::Uniforms& uniforms,
                                         DrawTrace* trace = nullptr) {
    return multi_draw(framebuffer, state, draws, shader_kernel<S>(), UniformBlock::of(uniforms),
                      trace);
  }

  // glClear on the renderer's threads (a 1080p colour + depth clear is 40 MB of stores).
  void clear(Framebuffer& framebuffer, const ClearValues& values);

  // Calls body(i) for every i in [0, count) on the renderer's threads, in the pipeline's
  // floating-point mode (denormals flushed, as llvmpipe computes), for work that should
  // share them (the cross-check's ray cast). Returns when all calls have; the first
  // exception a call throws is rethrown here.
  template <class Body>
  void for_each_index(size_t count, Body&& body) {
    using BodyType = std::remove_reference_t<Body>;
    for_each_index(
        count, [](void* context, size_t i) { (*static_cast<BodyType*>(context))(i); },
        const_cast<void*>(static_cast<const void*>(&body)));
  }
  void for_each_index(size_t count, void (*invoke)(void* context, size_t index), void* context);

 private:
  struct Impl;  // the threads, the draw's stages and their scratch (renderer.cpp)
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab

SHADELAB_API_END
