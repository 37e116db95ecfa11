// The ray-cast mode: the same draw rendered a second, independent way, with Embree 3.
// Takes: a draw exactly as the rasterizer takes it (state, vertex input, shader, uniforms),
// plus the inverse of the projection its vertex shader applies.
// Produces: the same buffers as the rasterizer (colour, depth, primitive id, draw id) and,
// per pixel, how fast the written colour changes across its quad (what the comparison's
// tolerance needs), with the statistics of the cast.
// Guarantees: visibility and barycentrics come from Embree's watertight ray-triangle test
// (RTC_SCENE_FLAG_ROBUST), one ray per pixel centre from the near plane to the far plane,
// which is GL's clipping against -w <= z <= w; nothing of the rasterizer's setup, edge
// functions, clipper or interpolation is used. Smooth varyings take the ray's barycentrics
// (perspective-correct by construction), noperspective ones the screen-space barycentrics
// derived from them and the vertices' w, flat ones the provoking vertex's value (decided by
// primitive_assembly.h, the one rule the two paths share); facing comes from the geometric
// normal; culling and depth testing are emulated; fragments are shaded in 2x2 quads with
// helper lanes, so derivatives work.
//
// What GL computes per fragment depends on which fragments came before it, so a draw is cast
// in one of two ways:
//   - nearest hit, when the draw writes depth with GL_LESS or GL_LEQUAL, does not blend and
//     its shader neither discards nor writes depth: only the nearest surface along the ray
//     can reach the framebuffer, which is what Embree finds;
//   - every hit otherwise (depth test off, blending, another compare function): a filter
//     function collects every surface along the ray, and each pixel's fragments go through
//     the depth test and blending in primitive order, as the rasterizer's would.
// Either way the fragments are tested against the depth already in the framebuffer, so the
// draws of a frame are cast one after the other into one framebuffer, as they are drawn.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/crosscheck/window_geometry.h"
#include "shadelab/pipeline/float_mode.h"
#include "shadelab/pipeline/fragment_stage.h"
#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/pipeline/thread_pool.h"
#include "shadelab/pipeline/trace.h"
#include "shadelab/pipeline/vertex_input.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

// Pixels traced as one coherent stream: a 16x16 block is 256 rays, the stream length
// ../shared/design/LIBRARIES.md measured Embree's coherent rate with; blocks start at
// multiples of 16, so they hold whole 2x2 quads aligned as the rasterizer's are.
inline constexpr uint32_t kRayBlockSize = 16;

// The pixel of ray `ray` (4 * quad + lane, quads row by row, lanes as in a FragmentBatch)
// of the block whose lower-left pixel is (x0, y0).
constexpr std::pair<int32_t, int32_t> block_ray_pixel(int32_t x0, int32_t y0, uint32_t ray) {
  const uint32_t quad = ray / 4, lane = ray % 4;
  return {x0 + int32_t(2 * (quad % (kRayBlockSize / 2)) + (lane & 1)),
          y0 + int32_t(2 * (quad / (kRayBlockSize / 2)) + (lane >> 1))};
}

// A surface a ray found at a recorded pixel (RayCastDrawSettings::hits).
struct PixelHit {
  int32_t x = 0, y = 0;  // window pixel
  uint32_t primitive = 0;
  float u = 0, v = 0, t = 0;  // Embree's: hit = (1 - u - v) p0 + u p1 + v p2 at ray parameter t
  bool front_facing = false;
  glm::dvec3 barycentric{0.0};  // perspective-correct, of the assembled vertices
};

struct RayCastDrawSettings {
  // Maps the vertex shader's clip space back to the space rays are cast in: the inverse
  // of the projection it applies gives eye space, where every vertex maps to w = 1 and
  // Embree's barycentrics are the perspective-correct weights. Any invertible matrix works
  // for any vertex shader as long as every vertex of a triangle that reaches the screen
  // maps to w > 0; the barycentrics are corrected for that w.
  glm::dmat4 inverse_projection{1.0};
  // Written to the draw-id attachment: the raster draw's DrawStatistics::draw_id, so the
  // two framebuffers name the same draws.
  uint32_t draw_id = 0;
  // When set, every surface the rays through these pixels found goes to `hits`.
  const TraceRequest* record_hits_at = nullptr;
  std::vector<PixelHit>* hits = nullptr;
};

// The per-pixel data the ray cast writes besides a framebuffer.
struct RayCastTarget {
  explicit RayCastTarget(uint32_t width, uint32_t height)
      : framebuffer(width, height,
                    {.color_attachments = 1, .depth = true, .primitive_id = true, .draw_id = true}),
        snap_sensitivity(framebuffer.pixel_count(), 0.0f),
        layer_edge(framebuffer.pixel_count(), 0) {}

  Framebuffer framebuffer;
  // For the fragment that last wrote colour 0: the largest change of any channel of its
  // colour when its sample moves by sample_shift_pixels() in x and in y, which is how far
  // the rasterizer's snapping (and its float window coordinates) can move the point its
  // barycentrics describe. Measured by shading the displaced samples, so it holds on
  // slivers, where a quad's derivatives say nothing about a tenth of a pixel.
  std::vector<float> snap_sensitivity;
  // 1 where a draw that blends has a different set of surfaces a sub-pixel unit away from
  // the pixel centre (diagonally): a layer's edge passes there, and the two methods may
  // blend different layers.
  std::vector<uint8_t> layer_edge;
};

// How far the rasterizer's sample can sit from the true one in x and in y, in pixels, at a
// framebuffer whose larger side is `size`: half a sub-pixel unit of snapping plus the
// rounding of a float window coordinate of that size.
double sample_shift_pixels(uint32_t size);

// A cast draw's geometry, kept for the comparison's edge distances.
struct DrawGeometry {
  uint32_t draw_id = 0;
  std::vector<glm::dvec4> clip;                    // clip position by vertex id
  std::vector<std::array<uint32_t, 3>> triangles;  // vertex ids by primitive id, winding order
  WindowTransform window;
  double depth_near = 0, depth_far = 1;
  double sample_shift = 0;  // sample_shift_pixels() of the framebuffer
};

struct RayCastStatistics {
  uint64_t primitives = 0;            // assembled
  uint64_t nonfinite_primitives = 0;  // not cast: a vertex with a NaN or infinite coordinate
  uint64_t culled_hits = 0;           // hits the culling emulation rejected
  uint64_t rays = 0;
  uint64_t hits = 0;  // surfaces found (every layer in every-hit mode)
  uint64_t fragment_shader_invocations = 0;
  uint64_t helper_invocations = 0;
  uint64_t samples_passed = 0;
  bool every_hit = false;  // which of the two ways the draw was cast
  uint64_t vertex_ns = 0, build_ns = 0, trace_ns = 0, shade_ns = 0;

  RayCastStatistics& operator+=(const RayCastStatistics& other);
};

// One surface a ray found: which triangle, and where on it.
struct RayHit {
  uint32_t ray = 0;        // index within the block, 4 * quad + lane
  uint32_t primitive = 0;  // gl_PrimitiveID
  float u = 0, v = 0;      // Embree's barycentrics: hit = (1 - u - v) p0 + u p1 + v p2
  float t = 0;
  bool front_facing = false;
};

// The draw as the ray cast sees it once its vertices are shaded: everything the tracing and
// shading need, independent of the shader type.
struct PreparedDraw {
  uint64_t draw_number = 0;  // for messages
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
};

// The Embree device and the scene of the draw being cast (defined in ray_cast.cpp, so this
// header does not need Embree's).
class EmbreeScene;

struct RayCasterOptions {
  // Appended to the Embree device's configuration (rtcNewDevice's string, after
  // "threads=N"), e.g. "verbose=1" to see what Embree does.
  std::string embree_config;
};

class RayCaster {
 public:
  // Creates the Embree device (its BVH builds use `pool`'s thread count) and routes its
  // errors to shadelab::Error. Throws shadelab::Error when Embree cannot start.
  explicit RayCaster(ThreadPool& pool, const RayCasterOptions& options = {});
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Casts one draw into `target`, after whatever was drawn there before. Throws
  // shadelab::Error, naming the draw, for input the rasterizer would refuse too, for a
  // triangle the inverse projection cannot map, and for any Embree error.
  template <Shader S>
  RayCastStatistics draw(RayCastTarget& target, const PipelineState& state, const DrawInput& input,
                         const typename S::Uniforms& uniforms, const RayCastDrawSettings& settings,
                         DrawGeometry* geometry = nullptr);

 private:
  using Clock = std::chrono::steady_clock;

  // Assembles the draw and resolves its state; sizes the vertex storage.
  PreparedDraw prepare(const Framebuffer& framebuffer, const PipelineState& state,
                       const DrawInput& input, std::span<const Varying> varyings,
                       uint32_t components, bool discards, bool writes_depth,
                       const RayCastDrawSettings& settings);
  // Maps the shaded vertices to ray space and builds the Embree scene.
  void build(const PreparedDraw& draw, RayCastStatistics& stats);
  // Traces the block whose lower-left pixel is (x0, y0): the hits of each ray, sorted by
  // ray and then primitive (one per ray, the nearest, unless every_hit).
  // With probe_layers, also marks in `layer_edge` (by ray) the rays whose diagonal
  // neighbours a sub-pixel unit away see a different set of surfaces.
  void trace_block(const PreparedDraw& draw, int32_t x0, int32_t y0, std::vector<RayHit>& hits,
                   std::array<uint8_t, kRayBlockSize * kRayBlockSize>& layer_edge,
                   uint64_t& culled) const;
  void release_scene();

  // Embree's (u, v) on triangle t -> perspective-correct barycentrics.
  glm::dvec3 hit_barycentrics(const PreparedDraw& draw, const RayHit& hit) const;

  template <class S>
  void shade_block(const PreparedDraw& draw, int32_t x0, int32_t y0,
                   const std::vector<RayHit>& hits, const typename S::Uniforms& uniforms,
                   RayCastTarget& target, RayCastStatistics& stats) const;

  ThreadPool& pool_;
  std::unique_ptr<EmbreeScene> embree_;
  uint64_t draws_ = 0;
  std::vector<double> ray_space_w_;  // by vertex id: w of the vertex after the inverse projection
};

bool depth_test_passes(CompareFunc func, float incoming, float stored);

template <Shader S>
RayCastStatistics RayCaster::draw(RayCastTarget& target, const PipelineState& state,
                                  const DrawInput& input, const typename S::Uniforms& uniforms,
                                  const RayCastDrawSettings& settings, DrawGeometry* geometry) {
  constexpr uint32_t N = varying_components_v<S>;
  // Building the scene and recording hits run on this thread: in the rasterizer's mode, as
  // the pool's loops.
  const PipelineFloatMode mode;
  RayCastStatistics stats;
  const auto vertex_start = Clock::now();
  PreparedDraw draw = prepare(target.framebuffer, state, input, S::varyings, N,
                              shader_discards<S>(), shader_writes_depth<S>(), settings);
  stats.every_hit = draw.every_hit;
  stats.primitives = draw.triangles.size();

  // The vertex stage, run again here: the vertices are the shader's, the rest is ours.
  const size_t vertex_count = draw.vertex_ids.size();
  pool_.for_each_index((vertex_count + 1023) / 1024, [&](size_t task) {
    const size_t end = std::min(vertex_count, (task + 1) * 1024);
    auto vertex_shader = vertex_shader_runner<S>(
        input.attributes, uniforms, [&](uint32_t v, const VertexOutput<N>& out) {
          draw.clip[v] = glm::dvec4(out.position);
          if constexpr (N > 0)
            std::copy(out.varyings.begin(), out.varyings.end(),
                      draw.varyings.begin() + size_t(v) * N);
        });
    for (size_t i = task * 1024; i < end; ++i) vertex_shader.add(draw.vertex_ids[i]);
    vertex_shader.flush();
  });
  const auto build_start = Clock::now();
  stats.vertex_ns = uint64_t((build_start - vertex_start).count());
  build(draw, stats);
  const auto trace_start = Clock::now();
  stats.build_ns = uint64_t((trace_start - build_start).count());

  // Two passes over the blocks: every ray is traced first, then every block is shaded, so
  // the traversal keeps the BVH in cache and its time is its own.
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
      pool_.for_each_index(block_stats.size(), [&](size_t block) {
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
    pool_.for_each_index(block_stats.size(), [&](size_t block) {
      const auto [x0, y0] = block_origin(block);
      shade_block<S>(draw, x0, y0, block_hits[block], uniforms, target, block_stats[block]);
    });
    stats.rays = uint64_t(rect.max_x - rect.min_x + 1) * uint64_t(rect.max_y - rect.min_y + 1);
  } else {
    release_scene();
  }
  for (const RayCastStatistics& local : block_stats) stats += local;
  stats.trace_ns = uint64_t((trace_end - trace_start).count());
  stats.shade_ns = uint64_t((Clock::now() - trace_end).count());

  if (geometry) {
    geometry->draw_id = settings.draw_id;
    geometry->clip = std::move(draw.clip);
    geometry->triangles = std::move(draw.triangles);
    geometry->window = draw.window;
    geometry->depth_near = draw.depth_near;
    geometry->depth_far = draw.depth_far;
    geometry->sample_shift = draw.sample_shift;
  }
  return stats;
}

template <class S>
void RayCaster::shade_block(const PreparedDraw& draw, int32_t x0, int32_t y0,
                            const std::vector<RayHit>& hits, const typename S::Uniforms& uniforms,
                            RayCastTarget& target, RayCastStatistics& stats) const {
  constexpr uint32_t N = varying_components_v<S>;
  constexpr uint32_t kQuadsPerRow = kRayBlockSize / 2;
  Framebuffer& framebuffer = target.framebuffer;

  // One fragment quad: a primitive hit by some of a quad's rays. Its lanes' fragments are
  // kept until the whole block is shaded, then go through the per-fragment operations in
  // primitive order.
  struct Shaded {
    uint32_t pixel;
    uint32_t primitive;
    float depth;
    glm::vec4 color;
    float sensitivity;
    bool discarded;
  };
  std::vector<Shaded> fragments;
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
    // Each distinct primitive among them, in primitive order, shades the quad once.
    primitives.clear();
    for (size_t h = next; h < end; ++h) primitives.push_back(hits[h].primitive);
    std::sort(primitives.begin(), primitives.end());
    primitives.erase(std::unique(primitives.begin(), primitives.end()), primitives.end());

    for (const uint32_t primitive : primitives) {
      const std::array<uint32_t, 3>& corner = draw.triangles[primitive];
      // Barycentrics per lane: the hit's where the ray hit this primitive, the plane's
      // elsewhere (helper lanes). Quads 1 to 3 of the batch are quad 0's samples displaced by
      // the sample shift diagonally, for snap_sensitivity: their outputs are never written.
      const double h = draw.sample_shift;
      constexpr std::array<std::array<double, 2>, 4> kShift{{{0, 0}, {1, 1}, {1, -1}, {-1, -1}}};
      // The primitive's plane: its barycentrics at (x, y) are the perspective-correct ones of
      // the ray through (x, y), for helper lanes, lanes past the triangle and displaced
      // samples. Built once for the quad's lanes (the displaced quads' twelve always use it).
      const WindowTriangle plane = window_triangle(draw, primitive);
      std::array<glm::dvec3, kBatchLanes> lambda;
      uint16_t live = 0;
      bool front_facing = false;
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
        const uint32_t sample = lane % 4, shift = lane / 4;
        const double x = qx + int32_t(sample & 1) + 0.5 + kShift[shift][0] * h;
        const double y = qy + int32_t(sample >> 1) + 0.5 + kShift[shift][1] * h;
        const RayHit* hit = nullptr;
        if (shift == 0)
          for (size_t k = next; k < end; ++k)
            if (hits[k].ray == first_ray + sample && hits[k].primitive == primitive) hit = &hits[k];
        if (hit) {
          lambda[lane] = hit_barycentrics(draw, *hit);
          front_facing = hit->front_facing;
          live |= uint16_t(1u << lane);
        } else {
          lambda[lane] = plane.barycentrics(x, y);
        }
      }

      FragmentBatch<N> in;
      in.quad_count = kBatchQuads;
      in.primitive_id.fill(primitive);
      in.front_facing_mask = front_facing ? 0xFFFFu : 0u;
      // The displaced quads' lanes are helpers: shaded for their values, never counted.
      in.helper_mask = uint16_t(~live);
      std::array<float, 4> depth{};
      for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
        const uint32_t sample = lane % 4;
        const glm::dvec3& l = lambda[lane];
        const glm::dvec4& c0 = draw.clip[corner[0]];
        const glm::dvec4& c1 = draw.clip[corner[1]];
        const glm::dvec4& c2 = draw.clip[corner[2]];
        const double w = l[0] * c0.w + l[1] * c1.w + l[2] * c2.w;
        const double z_ndc = (l[0] * c0.z + l[1] * c1.z + l[2] * c2.z) / w;
        const double z_window =
            (draw.depth_far - draw.depth_near) / 2 * z_ndc + (draw.depth_near + draw.depth_far) / 2;
        const float z = std::min(std::max(float(z_window), draw.depth_min), draw.depth_max);
        if (lane < 4) depth[lane] = z;
        // gl_FragCoord.xy stays the pixel centre: snapping moves the barycentrics only.
        in.frag_x[lane] = float(qx + int32_t(sample & 1)) + 0.5f;
        in.frag_y[lane] = float(qy + int32_t(sample >> 1)) + 0.5f;
        in.frag_z[lane] = z;
        in.frag_w[lane] = float(1.0 / w);
        // Screen-space barycentrics: lambda_i w_i / w.
        const glm::dvec3 screen(l[0] * c0.w / w, l[1] * c1.w / w, l[2] * c2.w / w);
        for (uint32_t c = 0; c < N; ++c) {
          const float v0 = draw.varyings[size_t(corner[0]) * N + c];
          const float v1 = draw.varyings[size_t(corner[1]) * N + c];
          const float v2 = draw.varyings[size_t(corner[2]) * N + c];
          float value = 0;
          switch (draw.qualifier[c]) {
            case Qualifier::Smooth:
              value = float(l[0] * v0 + l[1] * v1 + l[2] * v2);
              break;
            case Qualifier::NoPerspective:
              value = float(screen[0] * v0 + screen[1] * v1 + screen[2] * v2);
              break;
            case Qualifier::Flat:
              value = draw.varyings[size_t(corner[draw.provoking[primitive]]) * N + c];
              break;
          }
          in.varyings[c][lane] = value;
        }
      }

      BatchOutput out;
      if constexpr (PerBatchShader<S>) {
        S::fragment_batch(in, uniforms, out);
      } else {
        for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
          FragmentOutput lane_out;
          S::fragment(shadelab::Fragment<N>(in, lane), uniforms, lane_out);
          for (int channel = 0; channel < 4; ++channel)
            out.color[0][channel][lane] = lane_out.color[0][channel];
          out.depth[lane] = lane_out.depth;
          if (lane_out.discarded) out.discard_mask |= uint16_t(1u << lane);
        }
      }
      stats.fragment_shader_invocations += uint64_t(std::popcount(unsigned(live)));
      stats.helper_invocations += 4 - uint64_t(std::popcount(unsigned(live)));

      for (uint32_t lane = 0; lane < 4; ++lane) {
        if (!(live & (1u << lane))) continue;
        const int32_t x = qx + int32_t(lane & 1), y = qy + int32_t(lane >> 1);
        float sensitivity = 0;
        for (int channel = 0; channel < 4; ++channel) {
          const LaneArray& values = out.color[0][channel];
          for (uint32_t shift = 1; shift < kBatchQuads; ++shift)
            sensitivity = std::max(sensitivity, std::abs(values[4 * shift + lane] - values[lane]));
        }
        float fragment_depth = depth[lane];
        if constexpr (shader_writes_depth<S>())
          fragment_depth = std::min(std::max(out.depth[lane], draw.depth_min), draw.depth_max);
        fragments.push_back({uint32_t(framebuffer.index(uint32_t(x), uint32_t(y))), primitive,
                             fragment_depth,
                             glm::vec4(out.color[0][0][lane], out.color[0][1][lane],
                                       out.color[0][2][lane], out.color[0][3][lane]),
                             sensitivity, bool(out.discard_mask & (1u << lane))});
      }
    }
    next = end;
  }

  // The per-fragment operations, per pixel in primitive order (fragments of different
  // pixels never interact, so sorting by primitive alone keeps each pixel's order).
  std::stable_sort(fragments.begin(), fragments.end(),
                   [](const Shaded& a, const Shaded& b) { return a.primitive < b.primitive; });
  glm::vec4* color = framebuffer.color_data();
  float* depth_buffer = framebuffer.depth_data();
  for (const Shaded& fragment : fragments) {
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
      if (draw.color_mask.r) destination.r = value.r;
      if (draw.color_mask.g) destination.g = value.g;
      if (draw.color_mask.b) destination.b = value.b;
      if (draw.color_mask.a) destination.a = value.a;
      target.snap_sensitivity[fragment.pixel] = fragment.sensitivity;
    }
    framebuffer.primitive_id_data()[fragment.pixel] = fragment.primitive;
    framebuffer.draw_id_data()[fragment.pixel] = draw.draw_id;
  }
}

}  // namespace shadelab::crosscheck

SHADELAB_API_END
