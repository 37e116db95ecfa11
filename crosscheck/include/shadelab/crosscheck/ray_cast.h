// The ray-cast mode: the same draw rendered a second, independent way, with Embree 3.
// Takes: a draw exactly as the rasterizer takes it (state, vertex input, the shader's kernel
// and uniforms), plus the inverse of the projection its vertex shader applies. Any kernel
// is cast: a built-in shader's, a plugin's, a program's own.
// Produces: the same buffers as the rasterizer (colour, depth, primitive id, draw id) and,
// per pixel, how fast the written colour changes across its quad (what the comparison's
// tolerance needs), with the statistics of the cast.
// Guarantees: visibility and barycentrics come from Embree's watertight ray-triangle test
// (RTC_SCENE_FLAG_ROBUST), one ray per pixel centre (or per pixel through one of its
// samples, RayCastDrawSettings::sample) from the near plane to the far plane,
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

#include <array>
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
#include "shadelab/core/framebuffer.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/shader.h"
#include "shadelab/core/state.h"
#include "shadelab/core/trace.h"
#include "shadelab/core/vertex_input.h"
#include "shadelab/crosscheck/window_geometry.h"
#include "shadelab/pipeline/renderer.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

// Pixels traced as one coherent stream: a 16x16 block is 256 rays, the stream length at
// which Embree's coherent rate was measured (docs/crosscheck.md); blocks start at multiples
// of 16, so they hold whole 2x2 quads aligned as the rasterizer's are.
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
  // Cast through sample `sample` of `samples` (sample_positions()) instead of the pixel
  // centre: the sample's plane of a multisample frame. The primitive a ray finds is shaded
  // where the rasterizer interpolates each component (the sample, the centre or the
  // centroid; gl_FragCoord at the sample where shading is per sample). -1: the centre, one
  // sample.
  int32_t sample = -1;
  uint32_t samples = 1;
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
  // Where in its pixel each ray went (RayCastDrawSettings::sample): the centre, or a sample.
  double ray_x = 0.5, ray_y = 0.5;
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

// The ray cast's view of one draw, of one surface a ray found, and of the lanes it shades for
// a primitive on a quad (ray_cast.cpp).
struct PreparedDraw;
struct RayHit;
struct CastLanes;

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
  // Creates the Embree device (its BVH builds use `renderer`'s thread count), casts on the
  // renderer's threads, and routes Embree's errors to shadelab::Error. Throws
  // shadelab::Error when Embree cannot start.
  explicit RayCaster(Renderer& renderer, const RayCasterOptions& options = {});
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Casts one draw into `target`, after whatever was drawn there before. Throws
  // shadelab::Error, naming the draw, for input the rasterizer would refuse too, for a
  // triangle the inverse projection cannot map, and for any Embree error.
  RayCastStatistics draw(RayCastTarget& target, const PipelineState& state, const DrawInput& input,
                         const ShaderKernel& kernel, UniformBlock uniforms,
                         const RayCastDrawSettings& settings, DrawGeometry* geometry = nullptr);

  // Casts with the C++ shader struct S (shader.h): its kernel.
  template <Shader S>
  RayCastStatistics draw(RayCastTarget& target, const PipelineState& state, const DrawInput& input,
                         const typename S::Uniforms& uniforms, const RayCastDrawSettings& settings,
                         DrawGeometry* geometry = nullptr) {
    return draw(target, state, input, shader_kernel<S>(), UniformBlock::of(uniforms), settings,
                geometry);
  }

 private:
  // Assembles the draw and resolves its state; sizes the vertex storage.
  PreparedDraw prepare(const Framebuffer& framebuffer, const PipelineState& state,
                       const DrawInput& input, const ShaderKernel& kernel,
                       const RayCastDrawSettings& settings);
  // Runs the kernel's vertex shader on the draw's vertices.
  void shade_vertices(PreparedDraw& draw, const DrawInput& input, const ShaderKernel& kernel,
                      const void* uniforms);
  // Maps the shaded vertices to ray space and builds the Embree scene.
  void build(const PreparedDraw& draw, RayCastStatistics& stats);
  // Traces every block of the draw's pixels, then shades them (two passes, so the traversal
  // keeps the BVH in cache and its time is its own).
  void trace_and_shade(const PreparedDraw& draw, const ShaderKernel& kernel, const void* uniforms,
                       RayCastTarget& target, const RayCastDrawSettings& settings,
                       RayCastStatistics& stats);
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

  void lane_barycentrics(const PreparedDraw& draw, uint32_t primitive, int32_t qx, int32_t qy,
                         std::span<const RayHit> quad_hits, uint32_t first_ray,
                         CastLanes& lanes) const;
  void shade_block(const PreparedDraw& draw, int32_t x0, int32_t y0,
                   const std::vector<RayHit>& hits, const ShaderKernel& kernel,
                   const void* uniforms, RayCastTarget& target, RayCastStatistics& stats) const;

  Renderer& renderer_;
  std::unique_ptr<EmbreeScene> embree_;
  uint64_t draws_ = 0;
  std::vector<double> ray_space_w_;  // by vertex id: w of the vertex after the inverse projection
};

}  // namespace shadelab::crosscheck

SHADELAB_API_END
