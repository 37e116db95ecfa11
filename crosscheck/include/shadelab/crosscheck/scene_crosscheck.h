// Cross-checking a scene: every object rasterized (scene::render_scene) and ray cast with the
// same shader, state and uniforms into a second framebuffer, then the two compared.
// Takes: a Scene, a Renderer (whose threads the ray cast shares), the tolerances.
// Produces: both frames, the cast draws' geometry and statistics, the comparison, and the
// report as JSON.
// Guarantees: works on every scene the renderer accepts, with any shader of the registry
// (built-in, a plugin's, a program's own): both paths draw the shader's kernel; the rays are
// cast through the scene camera's inverse projection, computed in double precision.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "shadelab/api.h"
#include "shadelab/crosscheck/compare.h"
#include "shadelab/crosscheck/ray_cast.h"
#include "shadelab/scene/render.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

struct ObjectCast {
  std::string object;  // the object's name
  std::string shader;  // its registry name
  uint32_t draw_id = 0;
  RayCastStatistics statistics;
  std::vector<PixelHit> hits;  // at the traced pixels, when the cross-check traced
};

struct SceneCrosscheck {
  scene::RenderResult raster;
  RayCastTarget ray;
  std::vector<DrawGeometry> geometry;  // one per object
  std::vector<ObjectCast> objects;
  RayCastStatistics ray_statistics;  // summed over the objects
  Comparison comparison;
  // A multisample scene's: each sample's comparison (`comparison` holds them together,
  // each pixel's class its worst sample's; `ray` and `geometry` are sample 0's).
  std::vector<ComparisonReport> per_sample;
  double raster_ms = 0, ray_ms = 0, compare_ms = 0;
};

// `trace`: also trace these pixels: the rasterizer's fragments (raster.traces) and the
// surfaces the rays found there (ObjectCast::hits). `registry`: where the scene's shader
// names are looked up. A multisample scene is cast once per sample, through it, and each
// sample's plane compared: the primitive each ray finds is shaded where the rasterizer
// interpolates (the centre, the centroid or the sample).
SceneCrosscheck crosscheck_scene(
    const scene::Scene& scene, Renderer& renderer, scene::SceneMeshes& meshes,
    const Tolerance& tolerance, const scene::Progress& progress = {},
    const TraceRequest* trace = nullptr,
    const scene::ShaderRegistry& registry = scene::ShaderRegistry::built_in());

// The report (docs/crosscheck.md describes its fields).
nlohmann::json report_json(const scene::Scene& scene, const SceneCrosscheck& result,
                           const Tolerance& tolerance);

// One paragraph for a terminal: the counts, the error figures, the verdict.
std::string report_text(const scene::Scene& scene, const SceneCrosscheck& result);

}  // namespace shadelab::crosscheck

SHADELAB_API_END
