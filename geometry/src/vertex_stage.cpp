#include "vertex_stage.h"

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <type_traits>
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

// The vertex ids of a draw's indices: each plus the base vertex, the restart index (if
// any) naming no vertex.
struct IndexMapping {
  int64_t base_vertex = 0;
  std::optional<uint32_t> restart;
  // Past any index: the sentinel for "no restart" (an index is at most 0xFFFFFFFF).
  uint64_t restart_value() const { return restart ? *restart : uint64_t(1) << 32; }
};

// One past the largest vertex id `indices[first, first + count)` name (each plus the
// base vertex, the restart index skipped); throws for the first one out of range.
// kMapped: the draw restarts or has a base vertex (compiled apart, so that a plain draw's
// loop tests nothing more than an index's range).
template <bool kMapped, class Index>
uint32_t checked_vertex_end(ThreadPool& pool, uint64_t draw_id, std::span<const Index> indices,
                            uint32_t first, uint32_t count, uint32_t vertex_count,
                            const IndexMapping& mapping) {
  const uint64_t restart = kMapped ? mapping.restart_value() : uint64_t(1) << 32;
  const int64_t base = kMapped ? mapping.base_vertex : 0;
  const size_t tasks = (size_t(count) + kIndicesPerTask - 1) / kIndicesPerTask;
  std::vector<uint32_t> vertex_end(tasks, 0);
  std::vector<BadIndex> bad(tasks);
  pool.for_each_index(tasks, [&](size_t task) {
    const size_t begin = first + task * kIndicesPerTask;
    const size_t end = std::min(size_t(first) + count, begin + kIndicesPerTask);
    uint32_t past_largest = 0;
    for (size_t k = begin; k < end; ++k) {
      const uint32_t index = indices[k];
      if (kMapped && index == restart) continue;
      const int64_t vertex = kMapped ? int64_t(index) + base : int64_t(index);
      if ((kMapped && vertex < 0) || vertex >= int64_t(vertex_count)) {
        bad[task] = {k, index};
        return;
      }
      past_largest = std::max(past_largest, uint32_t(vertex) + 1);
    }
    vertex_end[task] = past_largest;
  });
  uint32_t past_largest = 0;
  for (size_t task = 0; task < tasks; ++task) {
    if (bad[task].position != std::numeric_limits<uint64_t>::max()) {
      std::ostringstream message;
      message << "draw " << draw_id << ": index buffer position " << bad[task].position
              << " holds vertex index " << bad[task].value;
      if (base != 0)
        message << ", which with base vertex " << base << " is vertex "
                << int64_t(bad[task].value) + base;
      message << ", but the vertex buffers hold " << vertex_count << " vertices";
      throw Error(message.str());
    }
    past_largest = std::max(past_largest, vertex_end[task]);
  }
  return past_largest;
}

template <bool kMapped, class Index>
void mark_indexed(ThreadPool& pool, uint64_t draw_id, std::span<const Index> indices,
                  uint32_t first, uint32_t count, uint32_t vertex_count,
                  const IndexMapping& mapping, ShadedVertices& shaded) {
  shaded.vertex_end =
      checked_vertex_end<kMapped>(pool, draw_id, indices, first, count, vertex_count, mapping);
  shaded.mark_slices = pool.threads();
  shaded.referenced.assign(size_t(shaded.vertex_end) * shaded.mark_slices, 0);
  const uint64_t restart = kMapped ? mapping.restart_value() : uint64_t(1) << 32;
  const int64_t base = kMapped ? mapping.base_vertex : 0;
  // Each thread marks in its own slice.
  const size_t tasks = (size_t(count) + kIndicesPerTask - 1) / kIndicesPerTask;
  pool.for_each_index(tasks, [&](size_t task, uint32_t thread) {
    const size_t begin = first + task * kIndicesPerTask;
    const size_t end = std::min(size_t(first) + count, begin + kIndicesPerTask);
    uint8_t* slice = shaded.referenced.data() + size_t(thread) * shaded.vertex_end;
    for (size_t k = begin; k < end; ++k)
      if (!kMapped || indices[k] != restart) slice[int64_t(indices[k]) + base] = 1;
  });
}

// Calls visit(indices, kMapped) with an indexed draw's indices and whether they are mapped.
template <class Visit>
void visit_indices(const DrawInput& input, const IndexMapping& mapping, Visit&& visit) {
  const auto by_mapping = [&](auto indices) {
    if (mapping.restart || mapping.base_vertex != 0)
      visit(indices, std::true_type{});
    else
      visit(indices, std::false_type{});
  };
  if (auto* u16 = std::get_if<std::span<const uint16_t>>(&input.indices))
    by_mapping(*u16);
  else
    by_mapping(std::get<std::span<const uint32_t>>(input.indices));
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

uint64_t shade_vertices(ThreadPool& pool, const DrawInput& input, uint32_t instance,
                        uint32_t draw_index, const ShaderKernel& kernel, const void* uniforms,
                        const VertexPostTransform& post, ShadedVertices& shaded) {
  const uint32_t end = shaded.vertex_end;
  const size_t tasks = (size_t(end) + kVerticesPerTask - 1) / kVerticesPerTask;
  std::vector<uint64_t> invocations(tasks, 0);
  const VertexKernelOutput out{shaded.position.data(), shaded.varyings.data()};
  pool.for_each_index(tasks, [&](size_t task) {
    const uint32_t begin = uint32_t(task * kVerticesPerTask);
    const uint32_t stop = std::min(end, begin + kVerticesPerTask);
    uint64_t count = 0;
    VertexBatch batch{input.attributes, {}, 0, instance, input.base_instance, draw_index};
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
                              std::optional<uint32_t> restart, uint32_t vertex_count,
                              uint32_t components, ShadedVertices& shaded) {
  shaded.components = components;
  const IndexMapping mapping{input.base_vertex, restart};
  if (std::holds_alternative<std::monostate>(input.indices)) {
    shaded.vertex_end = input.first + input.count;
    shaded.mark_slices = 1;
    shaded.referenced.assign(shaded.vertex_end, 0);
    std::fill(shaded.referenced.begin() + input.first, shaded.referenced.end(), uint8_t(1));
  } else {
    visit_indices(input, mapping, [&](auto indices, auto mapped) {
      mark_indexed<mapped()>(pool, draw_id, indices, input.first, input.count, vertex_count,
                             mapping, shaded);
    });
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

void check_vertex_indices(ThreadPool& pool, uint64_t draw_id, const DrawInput& input,
                          std::optional<uint32_t> restart, uint32_t vertex_count) {
  if (std::holds_alternative<std::monostate>(input.indices)) return;
  const IndexMapping mapping{input.base_vertex, restart};
  visit_indices(input, mapping, [&](auto indices, auto mapped) {
    checked_vertex_end<mapped()>(pool, draw_id, indices, input.first, input.count, vertex_count,
                                 mapping);
  });
}

}  // namespace shadelab
