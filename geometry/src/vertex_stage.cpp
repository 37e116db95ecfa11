#include "vertex_stage.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <variant>

#include "shadelab/core/types.h"

namespace shadelab {

namespace {

// Indices checked per task when marking.
constexpr size_t kIndicesPerTask = 16384;

struct BadIndex {
  uint64_t position = std::numeric_limits<uint64_t>::max();
  uint64_t value = 0;
};

template <class Index>
void mark_indexed(ThreadPool& pool, uint64_t draw_id, std::span<const Index> indices,
                  uint32_t first, uint32_t count, uint32_t vertex_count, ShadedVertices& shaded) {
  // Pass 1: the largest index, and the first one out of range.
  const size_t tasks = (size_t(count) + kIndicesPerTask - 1) / kIndicesPerTask;
  std::vector<uint32_t> largest(tasks, 0);
  std::vector<BadIndex> bad(tasks);
  pool.for_each_index(tasks, [&](size_t task) {
    const size_t begin = first + task * kIndicesPerTask;
    const size_t end = std::min(size_t(first) + count, begin + kIndicesPerTask);
    uint32_t max_index = 0;
    for (size_t k = begin; k < end; ++k) {
      const uint32_t index = indices[k];
      if (index >= vertex_count) {
        bad[task] = {k, index};
        return;
      }
      max_index = std::max(max_index, index);
    }
    largest[task] = max_index;
  });
  uint32_t max_index = 0;
  for (size_t task = 0; task < tasks; ++task) {
    if (bad[task].position != std::numeric_limits<uint64_t>::max()) {
      std::ostringstream message;
      message << "draw " << draw_id << ": index buffer position " << bad[task].position
              << " holds vertex index " << bad[task].value << ", but the vertex buffers hold "
              << vertex_count << " vertices";
      throw Error(message.str());
    }
    max_index = std::max(max_index, largest[task]);
  }
  shaded.vertex_end = count > 0 ? max_index + 1 : 0;
  shaded.mark_slices = pool.threads();
  shaded.referenced.assign(size_t(shaded.vertex_end) * shaded.mark_slices, 0);
  // Pass 2: mark, each thread in its own slice.
  pool.for_each_index(tasks, [&](size_t task, uint32_t thread) {
    const size_t begin = first + task * kIndicesPerTask;
    const size_t end = std::min(size_t(first) + count, begin + kIndicesPerTask);
    uint8_t* slice = shaded.referenced.data() + size_t(thread) * shaded.vertex_end;
    for (size_t k = begin; k < end; ++k) slice[indices[k]] = 1;
  });
}

// Classifies the batch's shaded vertices against the clip planes, and transforms those
// inside them to the window.
void post_transform(const VertexBatch& batch, const VertexPostTransform& post,
                    ShadedVertices& shaded) {
  for (uint32_t lane = 0; lane < batch.count; ++lane) {
    const uint32_t v = batch.vertex_ids[lane];
    const glm::vec4& p = shaded.position[v];
    const bool finite =
        std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.w);
    const uint8_t code = finite ? uint8_t(clip_outcode(*post.clip_planes, p)) : kNonFiniteVertex;
    shaded.clip_code[v] = code;
    if (code == 0) shaded.window[v] = to_window(*post.viewport, p);
  }
}

}  // namespace

uint64_t shade_vertices(ThreadPool& pool, const DrawInput& input, const ShaderKernel& kernel,
                        const void* uniforms, const VertexPostTransform& post,
                        ShadedVertices& shaded) {
  const uint32_t end = shaded.vertex_end;
  const size_t tasks = (size_t(end) + kVerticesPerTask - 1) / kVerticesPerTask;
  std::vector<uint64_t> invocations(tasks, 0);
  const VertexKernelOutput out{shaded.position.data(), shaded.varyings.data()};
  pool.for_each_index(tasks, [&](size_t task) {
    const uint32_t begin = uint32_t(task * kVerticesPerTask);
    const uint32_t stop = std::min(end, begin + kVerticesPerTask);
    uint64_t count = 0;
    VertexBatch batch{input.attributes, {}, 0};
    const auto flush = [&] {
      shade_vertex_batch(kernel, uniforms, batch, out);
      post_transform(batch, post, shaded);
      count += batch.count;
      batch.count = 0;
    };
    for (uint32_t v = begin; v < stop; ++v) {
      if (!shaded.is_referenced(v)) continue;
      batch.vertex_ids[batch.count++] = v;
      if (batch.count == kVertexBatchSize) flush();
    }
    if (batch.count > 0) flush();
    invocations[task] = count;
  });
  uint64_t total = 0;
  for (uint64_t n : invocations) total += n;
  return total;
}

void mark_referenced_vertices(ThreadPool& pool, uint64_t draw_id, const DrawInput& input,
                              uint32_t vertex_count, uint32_t components, ShadedVertices& shaded) {
  shaded.components = components;
  if (std::holds_alternative<std::monostate>(input.indices)) {
    shaded.vertex_end = input.first + input.count;
    shaded.mark_slices = 1;
    shaded.referenced.assign(shaded.vertex_end, 0);
    std::fill(shaded.referenced.begin() + input.first, shaded.referenced.end(), uint8_t(1));
  } else if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices)) {
    mark_indexed(pool, draw_id, *u16, input.first, input.count, vertex_count, shaded);
  } else {
    mark_indexed(pool, draw_id, std::get<std::span<const uint32_t>>(input.indices), input.first,
                 input.count, vertex_count, shaded);
  }
  // Sized, not cleared: only referenced entries are written and read.
  if (shaded.position.size() < shaded.vertex_end) {
    shaded.position.resize(shaded.vertex_end);
    shaded.clip_code.resize(shaded.vertex_end);
    shaded.window.resize(shaded.vertex_end);
  }
  const size_t floats = size_t(shaded.vertex_end) * components;
  if (shaded.varyings.size() < floats) shaded.varyings.resize(floats);
}

}  // namespace shadelab
