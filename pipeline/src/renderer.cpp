#include "shadelab/pipeline/renderer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <variant>

#include "shadelab/pipeline/primitive_assembly.h"
#include "shadelab/raster/fixed_point.h"

namespace shadelab {

namespace {

// glViewport's bounds: GL_MAX_VIEWPORT_DIMS for the size, and GL's viewport bounds range
// [-32768, 32767] for the offset; together they keep the viewport inside the guard band.
constexpr int32_t kMaxViewportSize = int32_t(kMaxFramebufferSize);
constexpr int32_t kViewportBoundsMin = -32768;
constexpr int32_t kViewportBoundsMax = 32767;

template <class... Parts>
[[noreturn]] void fail(uint64_t draw_id, const Parts&... parts) {
  std::ostringstream message;
  message << "draw " << draw_id << ": ";
  (message << ... << parts);
  throw Error(message.str());
}

size_t index_count(const IndexBuffer& indices) {
  if (auto* u16 = std::get_if<std::span<const uint16_t>>(&indices)) return u16->size();
  if (auto* u32 = std::get_if<std::span<const uint32_t>>(&indices)) return u32->size();
  return 0;
}

uint32_t validate_vertex_input(uint64_t draw_id, const DrawInput& input) {
  if (input.attributes.size() > kMaxVertexAttributes)
    fail(draw_id, "the draw has ", input.attributes.size(), " vertex attributes; at most ",
         kMaxVertexAttributes, " are supported (GL_MAX_VERTEX_ATTRIBS)");
  uint64_t vertex_count = kMaxAttributelessVertices;
  for (size_t i = 0; i < input.attributes.size(); ++i) {
    const VertexAttribute& attribute = input.attributes[i];
    if (attribute.components < 1 || attribute.components > 4)
      fail(draw_id, "attribute ", i, " has ", attribute.components,
           " components; an attribute has 1 to 4");
    if (attribute.data.size() % attribute.components != 0)
      fail(draw_id, "attribute ", i, " holds ", attribute.data.size(),
           " floats, which is not a whole number of ", attribute.components, "-component vertices");
    const uint64_t count = attribute.data.size() / attribute.components;
    if (i == 0) {
      vertex_count = count;
    } else if (count != vertex_count) {
      fail(draw_id, "attribute ", i, " holds ", count, " vertices but attribute 0 holds ",
           vertex_count, "; every attribute must hold the same number");
    }
  }
  if (vertex_count > 0xFFFFFFFFull)
    fail(draw_id, "the attributes hold ", vertex_count,
         " vertices; at most 2^32 - 1 are supported");

  const bool indexed = !std::holds_alternative<std::monostate>(input.indices);
  const uint64_t end = uint64_t(input.first) + input.count;
  if (indexed) {
    const size_t available = index_count(input.indices);
    if (end > available)
      fail(draw_id, "indices ", input.first, " to ", end, " are drawn but the index buffer holds ",
           available);
  } else if (end > vertex_count) {
    fail(draw_id, "vertices ", input.first, " to ", end, " are drawn but ",
         input.attributes.empty() ? "draws without attributes allow " : "the vertex buffers hold ",
         vertex_count);
  }
  return uint32_t(vertex_count);
}

Viewport resolve_viewport(uint64_t draw_id, const Viewport& requested,
                          const Framebuffer& framebuffer) {
  Viewport viewport = requested;
  if (viewport.width == 0 && viewport.height == 0) {
    viewport.width = int32_t(framebuffer.width());
    viewport.height = int32_t(framebuffer.height());
  }
  if (viewport.width < 1 || viewport.width > kMaxViewportSize || viewport.height < 1 ||
      viewport.height > kMaxViewportSize)
    fail(draw_id, "viewport size ", viewport.width, "x", viewport.height, " is outside 1 to ",
         kMaxViewportSize, " (GL_MAX_VIEWPORT_DIMS)");
  if (viewport.x < kViewportBoundsMin || viewport.x > kViewportBoundsMax ||
      viewport.y < kViewportBoundsMin || viewport.y > kViewportBoundsMax)
    fail(draw_id, "viewport offset (", viewport.x, ", ", viewport.y, ") is outside [",
         kViewportBoundsMin, ", ", kViewportBoundsMax, "] (GL_VIEWPORT_BOUNDS_RANGE)");
  return viewport;
}

}  // namespace

Renderer::Renderer(RendererOptions options)
    : pool_(options.threads), tile_size_(options.tile_size) {
  if (tile_size_ < kMinTileSize || tile_size_ > kMaxTileSize || tile_size_ % 2 != 0) {
    std::ostringstream message;
    message << "tile size " << options.tile_size << " is not an even number from " << kMinTileSize
            << " to " << kMaxTileSize;
    throw Error(message.str());
  }
}

void Renderer::clear(Framebuffer& framebuffer, const ClearValues& values) {
  std::lock_guard lock(mutex_);
  // Bands of rows, a few per thread, so the stores spread over all threads.
  const uint32_t height = framebuffer.height();
  const uint32_t bands = std::min(height, 4 * threads());
  const size_t width = framebuffer.width();
  pool_.for_each_index(bands, [&](size_t band) {
    const size_t begin = width * (height * band / bands);
    const size_t end = width * (height * (band + 1) / bands);
    if (values.color) {
      for (uint32_t k = 0; k < framebuffer.layout().color_attachments; ++k)
        std::fill(framebuffer.color_data(k) + begin, framebuffer.color_data(k) + end,
                  *values.color);
    }
    if (values.depth && framebuffer.has_depth())
      std::fill(framebuffer.depth_data() + begin, framebuffer.depth_data() + end, *values.depth);
    if (values.primitive_id && framebuffer.has_primitive_id())
      std::fill(framebuffer.primitive_id_data() + begin, framebuffer.primitive_id_data() + end,
                *values.primitive_id);
    if (values.draw_id && framebuffer.has_draw_id())
      std::fill(framebuffer.draw_id_data() + begin, framebuffer.draw_id_data() + end,
                *values.draw_id);
    if (values.fragment_counts && framebuffer.has_overdraw())
      std::fill(framebuffer.overdraw_data() + begin, framebuffer.overdraw_data() + end, 0u);
    if (values.fragment_counts && framebuffer.has_quad_masks()) {
      std::fill(framebuffer.quad_coverage_data() + begin, framebuffer.quad_coverage_data() + end,
                uint8_t(0));
      std::fill(framebuffer.helper_mask_data() + begin, framebuffer.helper_mask_data() + end,
                uint8_t(0));
    }
  });
}

DrawPlan Renderer::plan_draw(uint64_t draw_id, const Framebuffer& framebuffer,
                             const PipelineState& state, const DrawInput& input,
                             const ShaderInterface& shader) const {
  DrawPlan plan;
  plan.vertex_count = validate_vertex_input(draw_id, input);

  PipelineState resolved = state;
  resolved.viewport = resolve_viewport(draw_id, state.viewport, framebuffer);
  // glDepthRangef clamps both values to [0, 1].
  for (float* value : {&resolved.depth_range.near_value, &resolved.depth_range.far_value}) {
    if (!std::isfinite(*value)) fail(draw_id, "depth range value ", *value, " is not finite");
    *value = std::clamp(*value, 0.0f, 1.0f);
  }
  if (state.scissor && (state.scissor->width < 0 || state.scissor->height < 0))
    fail(draw_id, "scissor size ", state.scissor->width, "x", state.scissor->height,
         " is negative");

  std::array<Qualifier, kMaxVaryingComponents> qualifier = shader.component_qualifier;
  for (const QualifierOverride& change : state.qualifier_overrides) {
    if (change.varying >= shader.varying_count)
      fail(draw_id, "qualifier override names varying ", change.varying,
           " but the shader declares ", shader.varying_count, " varyings");
    const uint32_t first = shader.varying_first_component[change.varying];
    for (uint32_t c = 0; c < shader.varying_components[change.varying]; ++c)
      qualifier[first + c] = change.qualifier;
  }

  PrimitiveStageState& primitive = plan.primitive;
  primitive.topology = state.topology;
  primitive.provoking_vertex = state.provoking_vertex;
  primitive.setup = make_setup_state(resolved, framebuffer.width(), framebuffer.height(),
                                     shader.components, qualifier.data());
  primitive.grid = make_tile_grid(framebuffer.width(), framebuffer.height(), tile_size_);
  // Guard-band planes: the NDC x (y) at which window x (y) reaches +-kGuardBandPixels.
  const SetupState& setup = primitive.setup;
  primitive.clip_planes =
      make_clip_planes((-kGuardBandPixels - setup.viewport_offset_x) / setup.viewport_scale_x,
                       (kGuardBandPixels - setup.viewport_offset_x) / setup.viewport_scale_x,
                       (-kGuardBandPixels - setup.viewport_offset_y) / setup.viewport_scale_y,
                       (kGuardBandPixels - setup.viewport_offset_y) / setup.viewport_scale_y);
  primitive.noperspective.fill(false);
  for (uint32_t c = 0; c < shader.components; ++c)
    primitive.noperspective[c] = qualifier[c] == Qualifier::NoPerspective;

  FragmentState& fragment = plan.fragment;
  fragment.depth_test = state.depth.test && framebuffer.has_depth();
  // GL writes depth only while the depth test is enabled.
  fragment.depth_write = fragment.depth_test && state.depth.write;
  fragment.depth_func = state.depth.func;
  fragment.early_depth = fragment.depth_test && !shader.discards && !shader.writes_depth;
  fragment.depth_min = std::min(resolved.depth_range.near_value, resolved.depth_range.far_value);
  fragment.depth_max = std::max(resolved.depth_range.near_value, resolved.depth_range.far_value);
  fragment.blend = state.blend;
  fragment.color_mask = state.color_mask;
  fragment.color_attachments =
      state.color_mask.none()
          ? 0
          : std::min(shader.color_outputs, framebuffer.layout().color_attachments);
  fragment.write_primitive_id = framebuffer.has_primitive_id();
  fragment.draw_id = uint32_t(draw_id);
  for (uint32_t c = 0; c < shader.components; ++c) {
    switch (qualifier[c]) {
      case Qualifier::Smooth:
        fragment.mode[c] = InterpolationMode::Smooth;
        fragment.any_perspective = true;
        break;
      case Qualifier::NoPerspective:
        fragment.mode[c] = InterpolationMode::NoPerspective;
        break;
      case Qualifier::Flat:
        fragment.mode[c] = InterpolationMode::Flat;
        break;
    }
  }
  return plan;
}

void Renderer::complete_trace(uint64_t draw_id, const PipelineState& state, const DrawInput& input,
                              std::vector<std::vector<FragmentTrace>>& tile_traces,
                              DrawTrace& trace) const {
  std::vector<FragmentTrace>& out = trace.fragments;
  const size_t first = out.size();
  for (std::vector<FragmentTrace>& tile : tile_traces)
    for (FragmentTrace& fragment : tile) out.push_back(std::move(fragment));
  // Primitive order, then pixel; a tile keeps the order of a primitive's clipped pieces,
  // and a pixel lies in one tile, so the order is the same for every tile size.
  std::stable_sort(out.begin() + std::ptrdiff_t(first), out.end(),
                   [](const FragmentTrace& a, const FragmentTrace& b) {
                     if (a.primitive_id != b.primitive_id) return a.primitive_id < b.primitive_id;
                     return a.y != b.y ? a.y < b.y : a.x < b.x;
                   });
  const auto* indices16 = std::get_if<std::span<const uint16_t>>(&input.indices);
  const auto* indices32 = std::get_if<std::span<const uint32_t>>(&input.indices);
  for (size_t i = first; i < out.size(); ++i) {
    FragmentTrace& fragment = out[i];
    fragment.draw_id = draw_id;
    fragment.convention = state.provoking_vertex;
    const AssembledTriangle triangle =
        assemble_triangle(state.topology, state.provoking_vertex, fragment.primitive_id);
    fragment.provoking = triangle.provoking;
    for (int k = 0; k < 3; ++k) {
      const uint64_t position = uint64_t(input.first) + triangle.element[k];
      fragment.vertex_index[k] = indices16   ? (*indices16)[position]
                                 : indices32 ? (*indices32)[position]
                                             : uint32_t(position);
    }
    // A set-up vertex is one of the primitive's when it snapped to the same point; the
    // clipper's new vertices lie elsewhere (on the clip planes).
    fragment.clipped = false;
    for (int v = 0; v < 3; ++v) {
      fragment.setup_vertex[v] = -1;
      for (int k = 0; k < 3; ++k) {
        const uint32_t id = fragment.vertex_index[k];
        if (shaded_.clip_code[id] != 0) continue;
        const WindowVertex& window = shaded_.window[id];
        if (window.x == fragment.fixed_x[v] && window.y == fragment.fixed_y[v])
          fragment.setup_vertex[v] = k;
      }
      if (fragment.setup_vertex[v] < 0) fragment.clipped = true;
    }
  }
}

DrawStatistics& DrawStatistics::operator+=(const DrawStatistics& other) {
  vertices_submitted += other.vertices_submitted;
  primitives_submitted += other.primitives_submitted;
  vertex_shader_invocations += other.vertex_shader_invocations;
  clipping_input_primitives += other.clipping_input_primitives;
  clipping_output_primitives += other.clipping_output_primitives;
  fragment_shader_invocations += other.fragment_shader_invocations;
  clipped_primitives += other.clipped_primitives;
  nonfinite_primitives += other.nonfinite_primitives;
  culled_primitives += other.culled_primitives;
  degenerate_primitives += other.degenerate_primitives;
  outside_scissor_primitives += other.outside_scissor_primitives;
  rasterized_primitives += other.rasterized_primitives;
  tiles_touched += other.tiles_touched;
  helper_invocations += other.helper_invocations;
  early_depth_rejects += other.early_depth_rejects;
  late_depth_rejects += other.late_depth_rejects;
  discarded_fragments += other.discarded_fragments;
  samples_passed += other.samples_passed;
  multi_triangle_batch_lanes += other.multi_triangle_batch_lanes;
  vertex_stage_ns += other.vertex_stage_ns;
  setup_and_binning_ns += other.setup_and_binning_ns;
  raster_and_fragment_ns += other.raster_and_fragment_ns;
  rasterization_ns += other.rasterization_ns;
  fragment_shading_ns += other.fragment_shading_ns;
  output_ns += other.output_ns;
  raster_idle_ns += other.raster_idle_ns;
  return *this;
}

}  // namespace shadelab
