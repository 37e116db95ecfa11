// The ray cast: the Embree device and its errors, the draw prepared (assembly, qualifiers,
// window, operations), its vertices shaded by the kernel, the Embree scene, the rays traced
// in blocks, and each block's quads shaded by the kernel and put through the per-fragment
// operations.
#include "shadelab/crosscheck/ray_cast.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>

#include "fixed_point.h"
#include "float_mode.h"
#include "primitive_assembly.h"
#include "shadelab/core/types.h"

namespace shadelab::crosscheck {

// One surface a ray found: which triangle, and where on it.
struct RayHit {
  uint32_t ray = 0;        // index within the block, 4 * quad + lane
  uint32_t primitive = 0;  // gl_PrimitiveID
  float u = 0, v = 0;      // Embree's barycentrics: hit = (1 - u - v) p0 + u p1 + v p2
  float t = 0;
  bool front_facing = false;
};

// The draw as the ray cast sees it once its vertices are shaded: everything the tracing and
// shading need.
struct PreparedDraw {
  uint64_t draw_number = 0;  // for messages
  uint32_t components = 0;   // the shader's varying floats per vertex
  std::array<Qualifier, kMaxVaryingComponents> qualifier{};
  std::vector<uint32_t> vertex_ids;  // referenced vertex ids, ascending
  std::vector<glm::dvec4> clip;      // by vertex id (valid where referenced)
  std::vector<float> varyings;       // by vertex id * components
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint8_t> provoking;  // which corner of each triangle: 0, 1 or 2
  glm::dmat4 inverse_projection{1.0};
  WindowTransform window;  // the viewport
  double depth_near = 0, depth_far = 1;
  float depth_min = 0, depth_max = 1;
  PixelRect rect{0, 0, -1, -1};  // viewport, scissor and framebuffer intersected
  bool every_hit = false;
  bool cull_front = false, cull_back = false;
  bool clockwise_front = false;
  // The per-fragment operations.
  bool depth_test = false, depth_write = false;
  CompareFunc depth_func = CompareFunc::Less;
  BlendState blend;
  ColorMask color_mask;
  bool write_color = true;  // the framebuffer has colour 0 and the mask lets a channel through
  uint32_t draw_id = 0;
  double sample_shift = 0;    // sample_shift_pixels() of the framebuffer
  bool probe_layers = false;  // blends: look for layer edges near each pixel (layer_edge)
  // Where in its pixel each ray goes: the centre, or sample `sample` of `samples`; then
  // whether the fragment is shaded for that sample (gl_SampleID, gl_FragCoord there), and
  // where each component is interpolated (the ray's point is Sample), as the fragment stage
  // decides them (fragment_stage.cpp, site_of).
  double ray_x = 0.5, ray_y = 0.5;
  int32_t sample = -1;
  uint32_t samples = 1;
  bool per_sample = false;
  std::array<InterpolationSite, kMaxVaryingComponents> site{};
};

namespace {

using Clock = std::chrono::steady_clock;

template <class... Parts>
[[noreturn]] void fail(uint64_t draw, const Parts&... parts) {
  std::ostringstream message;
  message << "ray cast draw " << draw << ": ";
  (message << ... << parts);
  throw Error(message.str());
}

// What the filter function reads: the draw's culling and facing rules (geometry user data)
// and, through the intersect context, where the block's hits go.
struct FilterRules {
  bool every_hit = false;
  bool cull_front = false, cull_back = false;
  bool clockwise_front = false;
  bool ccw_positive = true;  // sign of Ng . dir for a triangle counter-clockwise on screen
};

struct BlockContext {
  RTCIntersectContext embree;  // first, so Embree's context pointer is this struct's
  std::vector<RayHit>* hits;
  uint64_t culled = 0;
};

bool front_facing(const FilterRules& rules, double ng_dot_dir) {
  const bool ccw = (ng_dot_dir > 0) == rules.ccw_positive;
  return ccw != rules.clockwise_front;
}

// Emulates culling (Embree never culls) and, in every-hit mode, records each surface and
// rejects it so the traversal goes on to the next.
void filter_hits(const RTCFilterFunctionNArguments* args) {
  const FilterRules& rules = *static_cast<const FilterRules*>(args->geometryUserPtr);
  auto* context = reinterpret_cast<BlockContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const double dot =
        double(RTCHitN_Ng_x(args->hit, args->N, i)) * RTCRayN_dir_x(args->ray, args->N, i) +
        double(RTCHitN_Ng_y(args->hit, args->N, i)) * RTCRayN_dir_y(args->ray, args->N, i) +
        double(RTCHitN_Ng_z(args->hit, args->N, i)) * RTCRayN_dir_z(args->ray, args->N, i);
    const bool front = front_facing(rules, dot);
    if (front ? rules.cull_front : rules.cull_back) {
      args->valid[i] = 0;
      ++context->culled;
      continue;
    }
    if (rules.every_hit) {
      // During the filter call the ray's tfar holds this hit's distance.
      context->hits->push_back({RTCRayN_id(args->ray, args->N, i),
                                RTCHitN_primID(args->hit, args->N, i),
                                RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i),
                                RTCRayN_tfar(args->ray, args->N, i), front});
      args->valid[i] = 0;
    }
  }
}

glm::dvec3 project(const glm::dvec4& p) {
  return glm::dvec3(p) / p.w;
}

}  // namespace

class EmbreeScene {
 public:
  EmbreeScene(uint32_t threads, const std::string& extra_config) {
    std::string config = "threads=" + std::to_string(threads);
    if (!extra_config.empty()) config += "," + extra_config;
    device_ = rtcNewDevice(config.c_str());
    if (!device_)
      throw Error("Embree: cannot create a device with configuration \"" + config +
                  "\": " + describe(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(device_, &EmbreeScene::on_error, this);
  }
  ~EmbreeScene() {
    release();
    rtcReleaseDevice(device_);
  }
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCDevice device() const { return device_; }
  RTCScene scene = nullptr;
  FilterRules rules;

  void release() {
    if (scene) rtcReleaseScene(scene);
    scene = nullptr;
  }

  // Throws the first error Embree reported since the last check, naming `what`.
  void check(uint64_t draw, const char* what) {
    std::string message;
    {
      std::lock_guard lock(mutex_);
      message.swap(error_);
    }
    if (!message.empty()) fail(draw, "Embree: ", what, ": ", message);
  }

 private:
  static const char* describe(RTCError code) {
    switch (code) {
      case RTC_ERROR_NONE:
        return "no error";
      case RTC_ERROR_INVALID_ARGUMENT:
        return "invalid argument";
      case RTC_ERROR_INVALID_OPERATION:
        return "invalid operation";
      case RTC_ERROR_OUT_OF_MEMORY:
        return "out of memory";
      case RTC_ERROR_UNSUPPORTED_CPU:
        return "unsupported CPU";
      case RTC_ERROR_CANCELLED:
        return "cancelled";
      case RTC_ERROR_UNKNOWN:
        break;
    }
    return "unknown error";
  }
  // Embree's error callback runs inside Embree: it records, and the next check() throws.
  static void on_error(void* self, RTCError code, const char* text) {
    auto* scene = static_cast<EmbreeScene*>(self);
    std::lock_guard lock(scene->mutex_);
    if (scene->error_.empty())
      scene->error_ = std::string(describe(code)) + (text ? std::string(" (") + text + ")" : "");
  }

  RTCDevice device_ = nullptr;
  std::mutex mutex_;
  std::string error_;
};

RayCastStatistics& RayCastStatistics::operator+=(const RayCastStatistics& other) {
  primitives += other.primitives;
  nonfinite_primitives += other.nonfinite_primitives;
  culled_hits += other.culled_hits;
  rays += other.rays;
  hits += other.hits;
  fragment_shader_invocations += other.fragment_shader_invocations;
  helper_invocations += other.helper_invocations;
  samples_passed += other.samples_passed;
  vertex_ns += other.vertex_ns;
  build_ns += other.build_ns;
  trace_ns += other.trace_ns;
  shade_ns += other.shade_ns;
  return *this;
}

double sample_shift_pixels(uint32_t size) {
  const float largest = float(size);
  return 0.5 / kSubpixelOne + double(std::nextafter(largest, 2 * largest) - largest);
}

RayCaster::RayCaster(Renderer& renderer, const RayCasterOptions& options)
    : renderer_(renderer),
      embree_(std::make_unique<EmbreeScene>(renderer.threads(), options.embree_config)) {}

RayCaster::~RayCaster() = default;

void RayCaster::release_scene() {
  embree_->release();
}

namespace {

// The draw's triangles as vertex ids, with their provoking corners, and the vertices they
// reference; the vertex input checked as the rasterizer checks it (the messages name the
// same things).
void assemble(const DrawInput& input, const PipelineState& state, PreparedDraw& draw) {
  const uint64_t number = draw.draw_number;
  if (std::holds_alternative<std::monostate>(input.indices) && input.base_vertex != 0)
    fail(number, "base vertex ", input.base_vertex,
         " is given to a draw without indices; it applies to indexed draws only");
  if (input.instance_count != 1)
    fail(number, "the draw has ", input.instance_count,
         " instances; the ray cast draws one instance of a draw");
  uint32_t vertex_count = UINT32_MAX;
  for (size_t i = 0; i < input.attributes.size(); ++i) {
    const VertexAttribute& attribute = input.attributes[i];
    if (attribute.components < 1 || attribute.components > 4)
      fail(number, "attribute ", i, " has ", attribute.components, " components");
    const uint32_t elements = uint32_t(attribute.data.size() / attribute.components);
    if (attribute.divisor == 0)
      vertex_count = std::min(vertex_count, elements);
    else if (elements <= input.base_instance)
      fail(number, "attribute ", i, " holds ", elements, " elements, none at base instance ",
           input.base_instance);
  }
  if (vertex_count == UINT32_MAX) vertex_count = kMaxAttributelessVertices;
  const auto* indices16 = std::get_if<std::span<const uint16_t>>(&input.indices);
  const auto* indices32 = std::get_if<std::span<const uint32_t>>(&input.indices);
  const size_t index_count = indices16   ? indices16->size()
                             : indices32 ? indices32->size()
                                         : size_t(UINT32_MAX);
  if (uint64_t(input.first) + input.count > index_count)
    fail(number, "indices ", input.first, " to ", uint64_t(input.first) + input.count,
         " are drawn but the index buffer holds ", index_count);
  auto vertex_of = [&](uint32_t element) -> uint32_t {
    const uint64_t position = uint64_t(input.first) + element;
    const int64_t vertex = (indices16   ? int64_t((*indices16)[position])
                            : indices32 ? int64_t((*indices32)[position])
                                        : int64_t(position)) +
                           input.base_vertex;
    if (vertex < 0 || uint64_t(vertex) >= vertex_count)
      fail(number, "element ", element, " names vertex ", vertex, " but the attributes hold ",
           vertex_count, " vertices");
    return uint32_t(vertex);
  };
  const DrawAssembly assembly = assemble_draw(state, input);
  const uint32_t primitives = assembly.primitive_count();
  draw.triangles.resize(primitives);
  draw.provoking.resize(primitives);
  uint32_t vertex_end = 0;
  for (uint32_t p = 0; p < primitives; ++p) {
    const AssembledTriangle triangle = assembly.triangle(p);
    for (int i = 0; i < 3; ++i) {
      draw.triangles[p][i] = vertex_of(triangle.element[i]);
      vertex_end = std::max(vertex_end, draw.triangles[p][i] + 1);
    }
    draw.provoking[p] = uint8_t(triangle.provoking);
  }
  std::vector<uint8_t> referenced(vertex_end, 0);
  for (const auto& triangle : draw.triangles)
    for (uint32_t v : triangle) referenced[v] = 1;
  for (uint32_t v = 0; v < vertex_end; ++v)
    if (referenced[v]) draw.vertex_ids.push_back(v);
  draw.clip.assign(vertex_end, glm::dvec4(0.0));
  draw.varyings.assign(size_t(vertex_end) * draw.components, 0.0f);
}

// Qualifiers as the kernel declares them, then the draw's overrides.
void resolve_qualifiers(const ShaderKernel& kernel, const PipelineState& state,
                        PreparedDraw& draw) {
  const std::span<const Varying> varyings = kernel.varying_list();
  uint32_t component = 0;
  std::vector<uint32_t> first_component;
  for (const Varying& varying : varyings) {
    first_component.push_back(component);
    for (uint32_t c = 0; c < varying.components; ++c)
      draw.qualifier[component++] = varying.qualifier;
  }
  for (const QualifierOverride& change : state.qualifier_overrides) {
    if (change.varying >= varyings.size())
      fail(draw.draw_number, "qualifier override names varying ", change.varying,
           " but the shader declares ", varyings.size(), " varyings");
    for (uint32_t c = 0; c < varyings[change.varying].components; ++c)
      draw.qualifier[first_component[change.varying] + c] = change.qualifier;
  }
}

// A multisample draw's: whether it is shaded per sample and where each component is
// interpolated, by GL's rules as the fragment stage applies them (docs/gl-rules.md,
// "Multisampling"): every non-flat component at the sample under minimum sample shading,
// else `sample` ones there, centroid ones at the centroid and the others at the centre.
void resolve_sites(const ShaderKernel& kernel, const PipelineState& state, PreparedDraw& draw) {
  const float min_sample_shading = std::clamp(state.multisample.min_sample_shading, 0.0f, 1.0f);
  const bool all_at_sample = min_sample_shading * float(draw.samples) > 1.0f;
  draw.per_sample = all_at_sample || kernel.sample_shading;
  for (uint32_t c = 0; c < draw.components; ++c) {
    const Qualifier q = draw.qualifier[c];
    draw.per_sample = draw.per_sample || is_sample(q);
    draw.site[c] = q == Qualifier::Flat            ? InterpolationSite::None
                   : all_at_sample || is_sample(q) ? InterpolationSite::Sample
                   : is_centroid(q)                ? InterpolationSite::Centroid
                                                   : InterpolationSite::Centre;
  }
}

// The viewport (0 x 0: the framebuffer's), the depth range, the pixels the draw may write.
void resolve_window(const Framebuffer& framebuffer, const PipelineState& state,
                    PreparedDraw& draw) {
  Viewport viewport = state.viewport;
  if (viewport.width == 0 && viewport.height == 0) {
    viewport.width = int32_t(framebuffer.width());
    viewport.height = int32_t(framebuffer.height());
  }
  if (viewport.width < 1 || viewport.height < 1)
    fail(draw.draw_number, "viewport size ", viewport.width, "x", viewport.height,
         " is not positive");
  draw.window = {viewport.width / 2.0, viewport.height / 2.0, viewport.x + viewport.width / 2.0,
                 viewport.y + viewport.height / 2.0};
  const float depth_near = std::clamp(state.depth_range.near_value, 0.0f, 1.0f);
  const float depth_far = std::clamp(state.depth_range.far_value, 0.0f, 1.0f);
  if (!std::isfinite(depth_near) || !std::isfinite(depth_far))
    fail(draw.draw_number, "depth range (", state.depth_range.near_value, ", ",
         state.depth_range.far_value, ") is not finite");
  draw.depth_near = depth_near;
  draw.depth_far = depth_far;
  draw.depth_min = std::min(depth_near, depth_far);
  draw.depth_max = std::max(depth_near, depth_far);
  draw.rect = draw_pixel_rect(viewport, state.scissor, framebuffer.width(), framebuffer.height());
  draw.sample_shift = sample_shift_pixels(std::max(framebuffer.width(), framebuffer.height()));
}

// Culling, facing and the per-fragment operations, and so which of the two ways to cast.
void resolve_operations(const Framebuffer& framebuffer, const PipelineState& state,
                        const ShaderKernel& kernel, PreparedDraw& draw) {
  const CullMode cull = state.rasterizer.cull;
  draw.cull_front = cull == CullMode::Front || cull == CullMode::FrontAndBack;
  draw.cull_back = cull == CullMode::Back || cull == CullMode::FrontAndBack;
  draw.clockwise_front = state.rasterizer.front_face == FrontFace::Clockwise;
  draw.depth_test = state.depth.test && framebuffer.has_depth();
  draw.depth_write = draw.depth_test && state.depth.write;
  draw.depth_func = state.depth.func;
  draw.blend = state.blend;
  draw.color_mask = state.color_mask;
  draw.write_color = framebuffer.has_color(0) && !state.color_mask.none();
  const bool nearest_wins =
      draw.depth_test && draw.depth_write &&
      (draw.depth_func == CompareFunc::Less || draw.depth_func == CompareFunc::LessEqual) &&
      !state.blend.enabled && !kernel.discards && !kernel.writes_depth;
  draw.every_hit = !nearest_wins;
  draw.probe_layers = state.blend.enabled;
}

}  // namespace

namespace {

// Outside one clip plane at all three vertices: the rasterizer's trivial reject, which no
// fragment survives, whatever the inverse projection makes of it.
bool outside_one_plane(const PreparedDraw& draw, const std::array<uint32_t, 3>& t) {
  for (int plane = 0; plane < 6; ++plane) {
    bool all = true;
    for (uint32_t v : t) {
      const glm::dvec4& c = draw.clip[v];
      const double coordinate = plane < 2 ? c.x : plane < 4 ? c.y : c.z;
      all = all && (plane % 2 == 0 ? coordinate > c.w : coordinate < -c.w);
    }
    if (all) return true;
  }
  return false;
}

// The facing reference: a triangle counter-clockwise in NDC, mapped as the vertices are by
// the inverse projection `m`, gives the sign of Ng . dir that means counter-clockwise on
// screen (`ccw_positive`). False when the inverse projection maps the view volume's centre
// line to w <= 0.
bool calibrate_facing(const glm::dmat4& m, bool& ccw_positive) {
  for (double z : {0.0, -0.5, 0.5, -0.9, 0.9}) {
    const glm::dvec4 r0 = m * glm::dvec4(-0.5, -0.5, z, 1), r1 = m * glm::dvec4(0.5, -0.5, z, 1),
                     r2 = m * glm::dvec4(0.0, 0.5, z, 1);
    if (!(r0.w > 0 && r1.w > 0 && r2.w > 0)) continue;
    const glm::dvec3 p0 = project(r0), p1 = project(r1), p2 = project(r2);
    const glm::dvec3 normal = glm::cross(p1 - p0, p2 - p0);
    const glm::dvec4 near = m * glm::dvec4(0, 0, -1, 1), far = m * glm::dvec4(0, 0, 1, 1);
    if (!(near.w > 0 && far.w > 0)) return false;
    const double dot = glm::dot(normal, project(far) - project(near));
    if (dot == 0 || !std::isfinite(dot)) continue;
    ccw_positive = dot > 0;
    return true;
  }
  return false;
}

}  // namespace

PreparedDraw RayCaster::prepare(const Framebuffer& framebuffer, const PipelineState& state,
                                const DrawInput& input, const ShaderKernel& kernel,
                                const RayCastDrawSettings& settings) {
  PreparedDraw draw;
  draw.draw_number = draws_++;
  draw.components = kernel.components;
  draw.inverse_projection = settings.inverse_projection;
  draw.draw_id = settings.draw_id;
  assemble(input, state, draw);
  resolve_qualifiers(kernel, state, draw);
  resolve_window(framebuffer, state, draw);
  resolve_operations(framebuffer, state, kernel, draw);
  if (settings.sample >= 0) {
    if (!valid_sample_count(settings.samples) || uint32_t(settings.sample) >= settings.samples)
      fail(draw.draw_number, "sample ", settings.sample, " of ", settings.samples,
           " samples: a framebuffer has 1, 2, 4 or 8, numbered from 0");
    const SamplePosition at = sample_positions(settings.samples)[size_t(settings.sample)];
    draw.sample = settings.sample;
    draw.samples = settings.samples;
    draw.ray_x = at.x;
    draw.ray_y = at.y;
    resolve_sites(kernel, state, draw);
  }
  return draw;
}

void RayCaster::build(const PreparedDraw& draw, RayCastStatistics& stats) {
  const uint64_t number = draw.draw_number;
  const glm::dmat4& m = draw.inverse_projection;
  const size_t vertex_end = draw.clip.size();
  ray_space_w_.assign(vertex_end, 1.0);
  std::vector<glm::dvec3> position(vertex_end, glm::dvec3(0.0));
  std::vector<uint8_t> finite(vertex_end, 0);
  for (uint32_t v : draw.vertex_ids) {
    const glm::dvec4& c = draw.clip[v];
    finite[v] =
        std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w);
    if (!finite[v]) continue;
    const glm::dvec4 q = m * c;
    ray_space_w_[v] = q.w;
    position[v] = glm::dvec3(q) / q.w;
  }

  embree_->release();
  RTCDevice device = embree_->device();
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  embree_->check(number, "rtcNewGeometry");
  // One vertex past the draw's: the degenerate triangle every dropped primitive becomes,
  // so that primID stays gl_PrimitiveID. Embree's buffers are padded as it requires.
  const uint32_t unused_vertex = uint32_t(vertex_end);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertex_end + 1));
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), std::max<size_t>(1, draw.triangles.size())));
  if (!vertices || !indices) {
    rtcReleaseGeometry(geometry);
    embree_->check(number, "rtcSetNewGeometryBuffer");
    fail(number, "Embree: cannot allocate the geometry's buffers");
  }
  for (size_t v = 0; v <= vertex_end; ++v) {
    const glm::dvec3 p = v < vertex_end ? position[v] : glm::dvec3(0.0);
    vertices[3 * v + 0] = float(p.x);
    vertices[3 * v + 1] = float(p.y);
    vertices[3 * v + 2] = float(p.z);
  }
  indices[0] = indices[1] = indices[2] = unused_vertex;
  for (size_t t = 0; t < draw.triangles.size(); ++t) {
    const std::array<uint32_t, 3>& corner = draw.triangles[t];
    bool dropped = false;
    if (!finite[corner[0]] || !finite[corner[1]] || !finite[corner[2]]) {
      ++stats.nonfinite_primitives;
      dropped = true;
    } else if (outside_one_plane(draw, corner)) {
      dropped = true;
    } else {
      for (int i = 0; i < 3; ++i) {
        const double w = ray_space_w_[corner[i]];
        if (!(w > 0) || !std::isfinite(position[corner[i]].x) ||
            !std::isfinite(position[corner[i]].y) || !std::isfinite(position[corner[i]].z)) {
          rtcReleaseGeometry(geometry);
          fail(number, "primitive ", t, ": vertex ", corner[i], " maps to w = ", w,
               " through the inverse projection, so the ray cast cannot place ",
               "it; pass the inverse of the projection the vertex shader applies");
        }
      }
    }
    for (int i = 0; i < 3; ++i) indices[3 * t + i] = dropped ? unused_vertex : corner[i];
  }

  // Culling and facing, with the sign that means counter-clockwise on screen.
  FilterRules& rules = embree_->rules;
  rules = {draw.every_hit, draw.cull_front, draw.cull_back, draw.clockwise_front, true};
  if (!calibrate_facing(m, rules.ccw_positive)) {
    rtcReleaseGeometry(geometry);
    fail(number, "the inverse projection maps the view volume's centre line to w <= 0; ",
         "pass the inverse of the projection the vertex shader applies");
  }
  if (draw.every_hit || draw.cull_front || draw.cull_back) {
    rtcSetGeometryUserData(geometry, &rules);
    rtcSetGeometryIntersectFilterFunction(geometry, &filter_hits);
  }
  rtcCommitGeometry(geometry);
  embree_->scene = rtcNewScene(device);
  // Robust: watertight along shared edges and at shared vertices, as the rasterizer is.
  rtcSetSceneFlags(embree_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcAttachGeometry(embree_->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(embree_->scene);
  embree_->check(number, "building the scene");
}

namespace {

// The hits of `stream`, sorted by ray and then primitive, each (ray, primitive) once: Embree
// may report a primitive twice on one ray, from two BVH leaves.
void sort_hits(std::vector<RayHit>& hits) {
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) {
    return a.ray != b.ray ? a.ray < b.ray : a.primitive < b.primitive;
  });
  hits.erase(std::unique(hits.begin(), hits.end(),
                         [](const RayHit& a, const RayHit& b) {
                           return a.ray == b.ray && a.primitive == b.primitive;
                         }),
             hits.end());
}

}  // namespace

void RayCaster::trace_block(const PreparedDraw& draw, int32_t x0, int32_t y0,
                            std::vector<RayHit>& hits,
                            std::array<uint8_t, kRayBlockSize * kRayBlockSize>& layer_edge,
                            uint64_t& culled) const {
  constexpr uint32_t kRays = kRayBlockSize * kRayBlockSize;
  std::array<RTCRayHit, kRays> stream;
  const glm::dmat4& m = draw.inverse_projection;
  const PixelRect& rect = draw.rect;
  // Traces one ray per pixel of the block, at the pixel centre moved by (dx, dy), into
  // `out`; returns the number of rays.
  // The near and far points are affine in NDC x and y before the division by w.
  const glm::dvec4 near_base = m * glm::dvec4(0, 0, -1, 1), far_base = m * glm::dvec4(0, 0, 1, 1);
  const glm::dvec4 per_x = m[0], per_y = m[1];
  const double inverse_scale_x = 1.0 / draw.window.scale_x,
               inverse_scale_y = 1.0 / draw.window.scale_y;
  auto trace = [&](double dx, double dy, std::vector<RayHit>& out) {
    uint32_t count = 0;
    for (uint32_t ray = 0; ray < kRays; ++ray) {
      const auto [x, y] = block_ray_pixel(x0, y0, ray);
      if (x < rect.min_x || x > rect.max_x || y < rect.min_y || y > rect.max_y) continue;
      // The pixel centre in NDC, unprojected at the near (z = -1) and far (z = +1) planes.
      const double ndc_x = (x + 0.5 + dx - draw.window.offset_x) * inverse_scale_x;
      const double ndc_y = (y + 0.5 + dy - draw.window.offset_y) * inverse_scale_y;
      const glm::dvec4 offset = ndc_x * per_x + ndc_y * per_y;
      const glm::dvec4 near = near_base + offset, far = far_base + offset;
      if (!(near.w > 0 && far.w > 0))
        fail(draw.draw_number, "the inverse projection maps pixel (", x, ", ", y,
             ")'s near or far point to w <= 0");
      const glm::dvec3 origin = glm::dvec3(near) * (1.0 / near.w);
      const glm::dvec3 direction = glm::dvec3(far) * (1.0 / far.w) - origin;
      RTCRayHit& r = stream[count++];
      r.ray.org_x = float(origin.x);
      r.ray.org_y = float(origin.y);
      r.ray.org_z = float(origin.z);
      r.ray.dir_x = float(direction.x);
      r.ray.dir_y = float(direction.y);
      r.ray.dir_z = float(direction.z);
      r.ray.tnear = 0.0f;
      r.ray.tfar = 1.0f;  // the far plane
      r.ray.time = 0.0f;
      r.ray.mask = 0xFFFFFFFFu;
      r.ray.id = ray;
      r.ray.flags = 0;
      r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      r.hit.primID = RTC_INVALID_GEOMETRY_ID;
    }
    if (count == 0) return count;
    BlockContext context;
    rtcInitIntersectContext(&context.embree);
    context.embree.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    context.hits = &out;
    // On a pool thread, so with the flush-to-zero and denormals-are-zero Embree asks for.
    rtcIntersect1M(embree_->scene, &context.embree, stream.data(), count, sizeof(RTCRayHit));
    culled += context.culled;
    if (!draw.every_hit) {
      // At most one hit per ray, in ray order already.
      out.reserve(count);
      for (uint32_t i = 0; i < count; ++i) {
        const RTCRayHit& r = stream[i];
        if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const double dot = double(r.hit.Ng_x) * r.ray.dir_x + double(r.hit.Ng_y) * r.ray.dir_y +
                           double(r.hit.Ng_z) * r.ray.dir_z;
        out.push_back({r.ray.id, r.hit.primID, r.hit.u, r.hit.v, r.ray.tfar,
                       front_facing(embree_->rules, dot)});
      }
    } else {
      sort_hits(out);
    }
    return count;
  };
  const double at_x = draw.ray_x - 0.5, at_y = draw.ray_y - 0.5;
  if (trace(at_x, at_y, hits) == 0 || !draw.probe_layers) return;

  // A line within d of the centre leaves at least one corner of the square of half-width d
  // on its other side, so four diagonal neighbours find every edge that close.
  std::vector<RayHit> probe;
  for (const auto& [dx, dy] :
       {std::pair{1, 1}, std::pair{1, -1}, std::pair{-1, 1}, std::pair{-1, -1}}) {
    probe.clear();
    trace(at_x + dx / double(kSubpixelOne), at_y + dy / double(kSubpixelOne), probe);
    // Both lists are sorted by ray, then primitive: compare each ray's primitives.
    size_t a = 0, b = 0;
    for (uint32_t ray = 0; ray < kRays; ++ray) {
      const size_t a_end = std::find_if(hits.begin() + a, hits.end(),
                                        [&](const RayHit& hit) { return hit.ray != ray; }) -
                           hits.begin();
      const size_t b_end = std::find_if(probe.begin() + b, probe.end(),
                                        [&](const RayHit& hit) { return hit.ray != ray; }) -
                           probe.begin();
      const bool same =
          a_end - a == b_end - b &&
          std::equal(hits.begin() + a, hits.begin() + a_end, probe.begin() + b,
                     [](const RayHit& x, const RayHit& y) { return x.primitive == y.primitive; });
      if (!same) layer_edge[ray] = 1;
      a = a_end;
      b = b_end;
    }
  }
}

glm::dvec3 RayCaster::hit_barycentrics(const PreparedDraw& draw, const RayHit& hit) const {
  const std::array<uint32_t, 3>& corner = draw.triangles[hit.primitive];
  // Embree's barycentrics are those of the triangle in ray space; divided by each vertex's
  // ray-space w they become clip-space (perspective-correct) weights. With the inverse of
  // the shader's own projection every w is 1 and this changes nothing.
  const double mu[3] = {1.0 - double(hit.u) - double(hit.v), double(hit.u), double(hit.v)};
  glm::dvec3 lambda;
  for (int i = 0; i < 3; ++i) lambda[i] = mu[i] / ray_space_w_[corner[i]];
  return lambda / (lambda[0] + lambda[1] + lambda[2]);
}

RayCastStatistics RayCaster::draw(RayCastTarget& target, const PipelineState& state,
                                  const DrawInput& input, const ShaderKernel& kernel,
                                  UniformBlock uniforms, const RayCastDrawSettings& settings,
                                  DrawGeometry* geometry) {
  // Building the scene and recording hits run on this thread: in the rasterizer's mode, as
  // the pool's loops.
  const PipelineFloatMode mode;
  if (const std::optional<std::string> problem = kernel_problem(kernel)) fail(draws_, *problem);
  // Its rays give each lane its varyings, not the planes interpolate_at_* evaluates.
  if (kernel.interpolates_at)
    fail(draws_,
         "the shader calls interpolateAtCentroid, -Sample or -Offset, which the ray cast "
         "cannot evaluate");
  if (uniforms.size != kernel.uniforms_size)
    fail(draws_, "the shader reads ", kernel.uniforms_size, " bytes of uniforms but the draw ",
         "passes ", uniforms.size);
  RayCastStatistics stats;
  const auto vertex_start = Clock::now();
  PreparedDraw draw = prepare(target.framebuffer, state, input, kernel, settings);
  stats.every_hit = draw.every_hit;
  stats.primitives = draw.triangles.size();
  shade_vertices(draw, input, kernel, uniforms.data);
  const auto build_start = Clock::now();
  stats.vertex_ns = uint64_t((build_start - vertex_start).count());
  build(draw, stats);
  trace_and_shade(draw, kernel, uniforms.data, target, settings, stats);
  if (geometry) {
    geometry->draw_id = settings.draw_id;
    geometry->clip = std::move(draw.clip);
    geometry->triangles = std::move(draw.triangles);
    geometry->window = draw.window;
    geometry->depth_near = draw.depth_near;
    geometry->depth_far = draw.depth_far;
    geometry->sample_shift = draw.sample_shift;
    geometry->ray_x = draw.ray_x;
    geometry->ray_y = draw.ray_y;
  }
  return stats;
}

// The vertex stage, run again here: the vertices are the shader's, the rest is ours. The
// batches differ from the rasterizer's vertex stage's, but a kernel shades each lane of a
// batch on its own, so a vertex gets the same values on both paths.
void RayCaster::shade_vertices(PreparedDraw& draw, const DrawInput& input,
                               const ShaderKernel& kernel, const void* uniforms) {
  constexpr size_t kVerticesPerTask = 1024;
  const size_t vertex_count = draw.vertex_ids.size();
  const uint32_t vertex_end = uint32_t(draw.clip.size());
  std::vector<glm::vec4> position(vertex_end);
  const VertexKernelOutput out{position.data(), draw.varyings.data()};
  renderer_.for_each_index(
      (vertex_count + kVerticesPerTask - 1) / kVerticesPerTask, [&](size_t task) {
        const size_t end = std::min(vertex_count, (task + 1) * kVerticesPerTask);
        VertexBatch batch{input.attributes, {}, 0, 0, input.base_instance, 0};
        for (size_t i = task * kVerticesPerTask; i < end; ++i) {
          batch.vertex_ids[batch.count++] = draw.vertex_ids[i];
          if (batch.count == kVertexBatchSize || i + 1 == end) {
            shade_vertex_batch(kernel, uniforms, batch, out);
            batch.count = 0;
          }
        }
      });
  for (uint32_t v : draw.vertex_ids) draw.clip[v] = glm::dvec4(position[v]);
}

void RayCaster::trace_and_shade(const PreparedDraw& draw, const ShaderKernel& kernel,
                                const void* uniforms, RayCastTarget& target,
                                const RayCastDrawSettings& settings, RayCastStatistics& stats) {
  const auto trace_start = Clock::now();
  const PixelRect& rect = draw.rect;
  std::vector<RayCastStatistics> block_stats;
  std::vector<std::vector<RayHit>> block_hits;
  int32_t bx0 = 0, by0 = 0, blocks_x = 0, blocks_y = 0;
  auto block_origin = [&](size_t block) {
    return std::pair{(bx0 + int32_t(block % size_t(blocks_x))) * int32_t(kRayBlockSize),
                     (by0 + int32_t(block / size_t(blocks_x))) * int32_t(kRayBlockSize)};
  };
  auto trace_end = trace_start;
  if (!rect.empty() && stats.primitives > stats.nonfinite_primitives) {
    bx0 = rect.min_x / int32_t(kRayBlockSize);
    by0 = rect.min_y / int32_t(kRayBlockSize);
    blocks_x = rect.max_x / int32_t(kRayBlockSize) - bx0 + 1;
    blocks_y = rect.max_y / int32_t(kRayBlockSize) - by0 + 1;
    block_stats.resize(size_t(blocks_x) * blocks_y);
    block_hits.resize(block_stats.size());
    try {
      renderer_.for_each_index(block_stats.size(), [&](size_t block) {
        const auto [x0, y0] = block_origin(block);
        std::array<uint8_t, kRayBlockSize * kRayBlockSize> layer_edge{};
        trace_block(draw, x0, y0, block_hits[block], layer_edge, block_stats[block].culled_hits);
        block_stats[block].hits = block_hits[block].size();
        if (!draw.probe_layers) return;
        for (uint32_t ray = 0; ray < layer_edge.size(); ++ray) {
          if (!layer_edge[ray]) continue;
          const auto [x, y] = block_ray_pixel(x0, y0, ray);
          target.layer_edge[target.framebuffer.index(uint32_t(x), uint32_t(y))] = 1;
        }
      });
    } catch (...) {
      release_scene();
      throw;
    }
    trace_end = Clock::now();
    if (settings.hits && settings.record_hits_at) {
      for (size_t block = 0; block < block_hits.size(); ++block) {
        const auto [x0, y0] = block_origin(block);
        for (const RayHit& hit : block_hits[block]) {
          const auto [x, y] = block_ray_pixel(x0, y0, hit.ray);
          if (settings.record_hits_at->contains(x, y))
            settings.hits->push_back({x, y, hit.primitive, hit.u, hit.v, hit.t, hit.front_facing,
                                      hit_barycentrics(draw, hit)});
        }
      }
    }
    release_scene();
    renderer_.for_each_index(block_stats.size(), [&](size_t block) {
      const auto [x0, y0] = block_origin(block);
      shade_block(draw, x0, y0, block_hits[block], kernel, uniforms, target, block_stats[block]);
    });
    stats.rays = uint64_t(rect.max_x - rect.min_x + 1) * uint64_t(rect.max_y - rect.min_y + 1);
  } else {
    release_scene();
  }
  for (const RayCastStatistics& local : block_stats) stats += local;
  stats.trace_ns = uint64_t((trace_end - trace_start).count());
  stats.shade_ns = uint64_t((Clock::now() - trace_end).count());
}

// The batch the kernel shades for one primitive on one quad: lane l of quad 0 is the quad's
// lane l, quads 1 to 3 its samples displaced by the sample shift diagonally (for
// snap_sensitivity, never written).
struct CastLanes {
  // Perspective-correct barycentrics at the ray's point, and, casting a multisample draw,
  // at the pixel's centre and at the primitive's centroid in the pixel (both the ray's
  // point otherwise).
  std::array<glm::dvec3, kBatchLanes> lambda, centre, centroid;
  std::array<uint32_t, kBatchLanes> coverage{};       // the primitive's samples in the pixel
  std::array<int8_t, kBatchLanes> centroid_choice{};  // the centroid's sample, -1 the centre
  uint16_t live = 0;                                  // quad 0's lanes the primitive's rays hit
  bool front_facing = false;
  alignas(64) LaneArray frag_z, frag_w;
  alignas(64) LaneArray ray_z;  // window depth at the ray's point: what the lane stores
  alignas(64) std::array<LaneArray, kMaxVaryingComponents> varyings;
};

namespace {

// One lane's fragment of a primitive hit by some of a quad's rays, kept until the whole
// block is shaded, then put through the per-fragment operations in primitive order.
struct ShadedFragment {
  uint32_t pixel;
  uint32_t primitive;
  float depth;
  glm::vec4 color;
  float sensitivity;
  bool discarded;
};

// Component c of a primitive with corners `corner` at perspective-correct barycentrics l,
// in double, as qualifier q interpolates it; flat ones from the provoking vertex.
float interpolate_component(const PreparedDraw& draw, uint32_t primitive, uint32_t c,
                            const glm::dvec3& l) {
  const uint32_t n = draw.components;
  const std::array<uint32_t, 3>& corner = draw.triangles[primitive];
  const float v0 = draw.varyings[size_t(corner[0]) * n + c];
  const float v1 = draw.varyings[size_t(corner[1]) * n + c];
  const float v2 = draw.varyings[size_t(corner[2]) * n + c];
  switch (interpolation_of(draw.qualifier[c])) {
    case Qualifier::Smooth:
      return float(l[0] * v0 + l[1] * v1 + l[2] * v2);
    case Qualifier::NoPerspective: {
      // Screen-space barycentrics: lambda_i w_i / w.
      const double w0 = draw.clip[corner[0]].w, w1 = draw.clip[corner[1]].w,
                   w2 = draw.clip[corner[2]].w;
      const double w = l[0] * w0 + l[1] * w1 + l[2] * w2;
      return float((l[0] * w0 * v0 + l[1] * w1 * v1 + l[2] * w2 * v2) / w);
    }
    default:
      return draw.varyings[size_t(corner[draw.provoking[primitive]]) * n + c];
  }
}

// The window depth (clamped to the depth range) and the clip w at barycentrics l.
std::pair<float, double> depth_at(const PreparedDraw& draw, uint32_t primitive,
                                  const glm::dvec3& l) {
  const std::array<uint32_t, 3>& corner = draw.triangles[primitive];
  const glm::dvec4& c0 = draw.clip[corner[0]];
  const glm::dvec4& c1 = draw.clip[corner[1]];
  const glm::dvec4& c2 = draw.clip[corner[2]];
  const double w = l[0] * c0.w + l[1] * c1.w + l[2] * c2.w;
  const double z_ndc = (l[0] * c0.z + l[1] * c1.z + l[2] * c2.z) / w;
  const double z_window =
      (draw.depth_far - draw.depth_near) / 2 * z_ndc + (draw.depth_near + draw.depth_far) / 2;
  return {std::min(std::max(float(z_window), draw.depth_min), draw.depth_max), w};
}

// gl_FragCoord's depth and 1 / w, the depth stored, and every varying at each lane, each
// where the draw interpolates it (the ray's point, the centre or the centroid).
void interpolate_lanes(const PreparedDraw& draw, uint32_t primitive, CastLanes& lanes) {
  const bool multisample = draw.sample >= 0;
  for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
    const glm::dvec3& at_coord =
        multisample && !draw.per_sample ? lanes.centre[lane] : lanes.lambda[lane];
    const auto [z, w] = depth_at(draw, primitive, at_coord);
    lanes.frag_z[lane] = z;
    lanes.frag_w[lane] = float(1.0 / w);
    lanes.ray_z[lane] = multisample ? depth_at(draw, primitive, lanes.lambda[lane]).first : z;
    for (uint32_t c = 0; c < draw.components; ++c) {
      const InterpolationSite site = multisample ? draw.site[c] : InterpolationSite::Sample;
      const glm::dvec3& l = site == InterpolationSite::Centre     ? lanes.centre[lane]
                            : site == InterpolationSite::Centroid ? lanes.centroid[lane]
                                                                  : lanes.lambda[lane];
      lanes.varyings[c][lane] = interpolate_component(draw, primitive, c, l);
    }
  }
}

// gl_SampleMaskIn of a fragment shaded for sample s alone: that sample's bit, in every lane.
constexpr std::array<std::array<uint32_t, kBatchLanes>, kMaxSamples> kSampleMasks = [] {
  std::array<std::array<uint32_t, kBatchLanes>, kMaxSamples> masks{};
  for (uint32_t s = 0; s < kMaxSamples; ++s) masks[s].fill(1u << s);
  return masks;
}();

// The kernel's input for `lanes`: the varyings as given per lane (the ray cast interpolates
// its own); gl_FragCoord.xy stays the pixel centre, or the sample cast through, from the
// quad's place: snapping moves the barycentrics only.
FragmentKernelInput kernel_input(const PreparedDraw& draw, int32_t qx, int32_t qy,
                                 uint32_t primitive, const CastLanes& lanes) {
  FragmentKernelInput in;
  in.quad_count = kBatchQuads;
  in.quad_x.fill(qx);
  in.quad_y.fill(qy);
  in.primitive_id.fill(primitive);
  in.front_facing_mask = lanes.front_facing ? 0xFFFFu : 0u;
  // The displaced quads' lanes are helpers: shaded for their values, never counted.
  in.helper_mask = uint16_t(~lanes.live);
  in.frag_z = &lanes.frag_z;
  in.frag_w = &lanes.frag_w;
  in.varyings = lanes.varyings.data();
  in.sample_positions = sample_positions(1).data();
  if (draw.sample >= 0) {
    in.sample_count = draw.samples;
    in.sample_positions = sample_positions(draw.samples).data();
    in.sample_mask_in = &lanes.coverage;
    if (draw.per_sample) {
      in.sample_id = draw.sample;
      in.sample_mask_in = &kSampleMasks[size_t(draw.sample)];
    }
  }
  return in;
}

// The live lanes' fragments, each with how fast its colour changes over the displaced
// samples (snap_sensitivity).
void keep_fragments(const PreparedDraw& draw, const ShaderKernel& kernel, const Framebuffer& target,
                    int32_t qx, int32_t qy, uint32_t primitive, const CastLanes& lanes,
                    const BatchOutput& out, std::vector<ShadedFragment>& fragments) {
  for (uint32_t lane = 0; lane < 4; ++lane) {
    if (!(lanes.live & (1u << lane))) continue;
    const int32_t x = qx + int32_t(lane & 1), y = qy + int32_t(lane >> 1);
    float sensitivity = 0;
    for (int channel = 0; channel < 4; ++channel) {
      const LaneArray& values = out.color[0][channel];
      for (uint32_t shift = 1; shift < kBatchQuads; ++shift)
        sensitivity = std::max(sensitivity, std::abs(values[4 * shift + lane] - values[lane]));
    }
    const float depth = kernel.writes_depth
                            ? std::min(std::max(out.depth[lane], draw.depth_min), draw.depth_max)
                            : lanes.ray_z[lane];
    fragments.push_back({uint32_t(target.index(uint32_t(x), uint32_t(y))), primitive, depth,
                         glm::vec4(out.color[0][0][lane], out.color[0][1][lane],
                                   out.color[0][2][lane], out.color[0][3][lane]),
                         sensitivity, kernel.discards && (out.discard_mask & (1u << lane))});
  }
}

// The per-fragment operations, per pixel in primitive order (fragments of different pixels
// never interact, so sorting by primitive alone keeps each pixel's order).
void apply_fragment_operations(const PreparedDraw& draw, std::vector<ShadedFragment>& fragments,
                               RayCastTarget& target, RayCastStatistics& stats) {
  std::stable_sort(
      fragments.begin(), fragments.end(),
      [](const ShadedFragment& a, const ShadedFragment& b) { return a.primitive < b.primitive; });
  Framebuffer& framebuffer = target.framebuffer;
  glm::vec4* color = framebuffer.color_data();
  float* depth_buffer = framebuffer.depth_data();
  for (const ShadedFragment& fragment : fragments) {
    if (fragment.discarded) continue;
    if (draw.depth_test) {
      if (!depth_test_passes(draw.depth_func, fragment.depth, depth_buffer[fragment.pixel]))
        continue;
      if (draw.depth_write) depth_buffer[fragment.pixel] = fragment.depth;
    }
    ++stats.samples_passed;
    if (draw.write_color) {
      glm::vec4 value = fragment.color;
      glm::vec4& destination = color[fragment.pixel];
      if (draw.blend.enabled) value = blend_colors(draw.blend, value, destination);
      write_color_masked(draw.color_mask, value, destination);
      target.snap_sensitivity[fragment.pixel] = fragment.sensitivity;
    }
    framebuffer.primitive_id_data()[fragment.pixel] = fragment.primitive;
    framebuffer.draw_id_data()[fragment.pixel] = draw.draw_id;
  }
}

}  // namespace

namespace {

// How many times sample_shift_pixels() snapping can move the point a multisample draw's
// pixel centre interpolates `primitive` at: snapping moves each vertex by up to that, which
// moves the point with screen-space barycentrics b by up to that times sum |b_i|, 1 inside
// the triangle and more the farther outside it the centre lies (a partly covered pixel's).
// 1 where nothing is interpolated at the centre.
double snap_reach(const PreparedDraw& draw, uint32_t primitive, const WindowTriangle& plane,
                  int32_t x, int32_t y) {
  if (draw.sample < 0 || draw.per_sample) return 1.0;
  const glm::dvec3 l = plane.barycentrics(x + 0.5, y + 0.5);
  const std::array<uint32_t, 3>& corner = draw.triangles[primitive];
  double weighted[3], sum = 0;
  for (int i = 0; i < 3; ++i) {
    weighted[i] = l[i] * draw.clip[corner[i]].w;
    sum += weighted[i];
  }
  if (sum == 0 || !std::isfinite(sum)) return 1.0;
  double reach = 0;
  for (const double w : weighted) reach += std::abs(w / sum);
  return std::max(1.0, reach);
}

// A multisample draw's lane `lane` of pixel (px, py), displaced by (dx, dy): its centre, and
// its centroid, the centre where the primitive's plane covers every sample of the pixel (or
// none: a helper), else its lowest-numbered covered sample, as the rasterizer chooses
// (docs/gl-rules.md). The coverage is displaced with the lane, so that a sample as close
// to an edge as snapping reaches changes sides in some displaced lane; there the centroid
// is the other choice's sample itself, so that the sensitivity counts the whole jump.
void centre_and_centroid(const PreparedDraw& draw, const WindowTriangle& plane, int32_t px,
                         int32_t py, double dx, double dy, uint32_t lane, CastLanes& lanes) {
  const double x = px + dx, y = py + dy;
  lanes.centre[lane] = plane.barycentrics(x + 0.5, y + 0.5);
  const std::span<const SamplePosition> positions = sample_positions(draw.samples);
  uint32_t covered = 0;
  for (uint32_t s = 0; s < draw.samples; ++s) {
    const glm::dvec3 at = plane.barycentrics(x + positions[s].x, y + positions[s].y);
    covered |= at[0] >= 0 && at[1] >= 0 && at[2] >= 0 ? 1u << s : 0u;
  }
  lanes.coverage[lane] = covered;
  const uint32_t all = (1u << draw.samples) - 1u;
  const int choice = covered == 0 || covered == all ? -1 : std::countr_zero(covered);
  lanes.centroid_choice[lane] = int8_t(choice);
  const bool jumped = lane >= 4 && choice != lanes.centroid_choice[lane % 4];
  const double cx = jumped ? px : x, cy = jumped ? py : y;
  lanes.centroid[lane] = choice < 0 ? plane.barycentrics(cx + 0.5, cy + 0.5)
                                    : plane.barycentrics(cx + positions[size_t(choice)].x,
                                                         cy + positions[size_t(choice)].y);
}

}  // namespace

// Barycentrics per lane: the hit's where the ray hit `primitive`, the primitive's plane's
// elsewhere (helper lanes, lanes past the triangle, and the displaced samples): the
// perspective-correct ones of the ray through that point.
void RayCaster::lane_barycentrics(const PreparedDraw& draw, uint32_t primitive, int32_t qx,
                                  int32_t qy, std::span<const RayHit> quad_hits, uint32_t first_ray,
                                  CastLanes& lanes) const {
  constexpr std::array<std::array<double, 2>, 4> kShift{{{0, 0}, {1, 1}, {1, -1}, {-1, -1}}};
  const double h = draw.sample_shift;
  const WindowTriangle plane = window_triangle(draw, primitive);
  for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
    const uint32_t sample = lane % 4, shift = lane / 4;
    const RayHit* hit = nullptr;
    if (shift == 0)
      for (const RayHit& candidate : quad_hits)
        if (candidate.ray == first_ray + sample && candidate.primitive == primitive)
          hit = &candidate;
    const int32_t px = qx + int32_t(sample & 1), py = qy + int32_t(sample >> 1);
    const double reach = h * snap_reach(draw, primitive, plane, px, py);
    const double x = px + kShift[shift][0] * reach, y = py + kShift[shift][1] * reach;
    if (hit) {
      lanes.lambda[lane] = hit_barycentrics(draw, *hit);
      lanes.front_facing = hit->front_facing;
      lanes.live |= uint16_t(1u << lane);
    } else {
      lanes.lambda[lane] = plane.barycentrics(x + draw.ray_x, y + draw.ray_y);
    }
    lanes.centre[lane] = lanes.centroid[lane] = lanes.lambda[lane];
    if (draw.sample >= 0) centre_and_centroid(draw, plane, px, py, x - px, y - py, lane, lanes);
  }
}

// Each quad of the block that a ray hit is shaded once per primitive its rays hit, in
// primitive order; then the block's fragments go through the per-fragment operations.
void RayCaster::shade_block(const PreparedDraw& draw, int32_t x0, int32_t y0,
                            const std::vector<RayHit>& hits, const ShaderKernel& kernel,
                            const void* uniforms, RayCastTarget& target,
                            RayCastStatistics& stats) const {
  constexpr uint32_t kQuadsPerRow = kRayBlockSize / 2;
  std::vector<ShadedFragment> fragments;
  std::vector<uint32_t> primitives;  // of the quad at hand
  size_t next = 0;
  for (uint32_t quad = 0; quad < kQuadsPerRow * kQuadsPerRow; ++quad) {
    const int32_t qx = x0 + int32_t(2 * (quad % kQuadsPerRow));
    const int32_t qy = y0 + int32_t(2 * (quad / kQuadsPerRow));
    const uint32_t first_ray = 4 * quad;
    // The hits of this quad's four rays are hits[next, end), sorted by ray.
    size_t end = next;
    while (end < hits.size() && hits[end].ray < first_ray + 4) ++end;
    if (end == next) continue;
    const std::span<const RayHit> quad_hits(hits.data() + next, end - next);
    primitives.clear();
    for (const RayHit& hit : quad_hits) primitives.push_back(hit.primitive);
    std::sort(primitives.begin(), primitives.end());
    primitives.erase(std::unique(primitives.begin(), primitives.end()), primitives.end());
    for (const uint32_t primitive : primitives) {
      CastLanes lanes;
      lane_barycentrics(draw, primitive, qx, qy, quad_hits, first_ray, lanes);
      interpolate_lanes(draw, primitive, lanes);
      BatchOutput out;
      kernel.shade_fragments(uniforms, kernel_input(draw, qx, qy, primitive, lanes), out);
      stats.fragment_shader_invocations += uint64_t(std::popcount(unsigned(lanes.live)));
      stats.helper_invocations += 4 - uint64_t(std::popcount(unsigned(lanes.live)));
      keep_fragments(draw, kernel, target.framebuffer, qx, qy, primitive, lanes, out, fragments);
    }
    next = end;
  }
  apply_fragment_operations(draw, fragments, target, stats);
}

}  // namespace shadelab::crosscheck
