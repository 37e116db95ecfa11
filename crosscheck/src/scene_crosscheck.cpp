#include "shadelab/crosscheck/scene_crosscheck.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include <glm/gtc/matrix_inverse.hpp>
#include <nlohmann/json.hpp>

namespace shadelab::crosscheck {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point from) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - from).count();
}

double ms(uint64_t ns) {
  return double(ns) * 1e-6;
}

}  // namespace

SceneCrosscheck crosscheck_scene(const scene::Scene& scene, Renderer& renderer,
                                 scene::SceneMeshes& meshes, const Tolerance& tolerance,
                                 const scene::Progress& progress, const TraceRequest* trace,
                                 const scene::ShaderRegistry& registry) {
  if (scene.samples > 1)
    throw Error(scene.source + ": samples: the ray cast draws one sample per pixel, so the " +
                "cross-check and the probe take single-sample scenes for now (\"samples\": 1)");
  const std::vector<const scene::ShaderProgram*> programs = scene::object_programs(scene, registry);

  auto start = std::chrono::steady_clock::now();
  SceneCrosscheck result{
      scene::render_scene(scene, renderer, meshes, registry, progress, {}, trace),
      RayCastTarget(scene.width, scene.height),
      {},
      {},
      {},
      {},
      0,
      0,
      0};
  result.raster_ms = elapsed_ms(start);

  start = std::chrono::steady_clock::now();
  Framebuffer& framebuffer = result.ray.framebuffer;
  framebuffer.clear_color(scene.background);
  framebuffer.clear_depth(1.0f);
  framebuffer.clear_primitive_id(kNoPrimitive);
  framebuffer.clear_draw_id(kNoDraw);
  RayCaster caster(renderer);
  const glm::dmat4 inverse_projection = glm::inverse(glm::dmat4(scene.camera.projection));
  result.geometry.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const scene::SceneObject& object = scene.objects[i];
    if (progress) progress(object.name + ": ray cast, " + programs[i]->name());
    const Mesh& mesh = scene::object_mesh(meshes, i, *programs[i]);
    const std::vector<VertexAttribute> attributes = mesh.attributes();
    const uint32_t draw_id = uint32_t(result.raster.per_object[i].draw_id);
    std::vector<PixelHit> hits;
    const shaders::ShadingUniforms uniforms = scene::object_uniforms(scene, object);
    const RayCastStatistics statistics = caster.draw(
        result.ray, scene::object_state(scene, object, *programs[i]),
        indexed_draw(attributes, mesh.indices), programs[i]->kernel(), UniformBlock::of(uniforms),
        {inverse_projection, draw_id, trace, &hits}, &result.geometry[i]);
    result.objects.push_back(
        {object.name, programs[i]->name(), draw_id, statistics, std::move(hits)});
    result.ray_statistics += statistics;
  }
  result.ray_ms = elapsed_ms(start);

  start = std::chrono::steady_clock::now();
  result.comparison =
      compare_frames(result.raster.framebuffer, result.ray, result.geometry, tolerance);
  result.compare_ms = elapsed_ms(start);
  return result;
}

nlohmann::json report_json(const scene::Scene& scene, const SceneCrosscheck& result,
                           const Tolerance& tolerance) {
  const ComparisonReport& report = result.comparison.report;
  using nlohmann::json;
  auto color = [](const std::array<float, 4>& c) { return json::array({c[0], c[1], c[2], c[3]}); };
  auto where = [&](uint32_t x, uint32_t y) {
    return json{{"window", {x, y}}, {"image", {x, report.height - 1 - y}}};
  };
  json pixels = json::object();
  for (size_t c = 0; c < kPixelClassCount; ++c) pixels[to_string(PixelClass(c))] = report.counts[c];
  json draws = json::array();
  for (const ObjectCast& cast : result.objects) {
    const RayCastStatistics& s = cast.statistics;
    draws.push_back({{"object", cast.object},
                     {"shader", cast.shader},
                     {"draw_id", cast.draw_id},
                     {"mode", s.every_hit ? "every-hit" : "nearest-hit"},
                     {"primitives", s.primitives},
                     {"nonfinite_primitives", s.nonfinite_primitives},
                     {"rays", s.rays},
                     {"hits", s.hits},
                     {"culled_hits", s.culled_hits},
                     {"fragment_shader_invocations", s.fragment_shader_invocations},
                     {"helper_invocations", s.helper_invocations},
                     {"samples_passed", s.samples_passed},
                     {"vertex_ms", ms(s.vertex_ns)},
                     {"bvh_build_ms", ms(s.build_ns)},
                     {"trace_ms", ms(s.trace_ns)},
                     {"shade_ms", ms(s.shade_ns)}});
  }
  json out = {
      {"scene", scene.source},
      {"width", report.width},
      {"height", report.height},
      {"passed", report.passed()},
      {"tolerance",
       {{"relative", tolerance.relative},
        {"absolute", tolerance.absolute},
        {"sample_shift_pixels", sample_shift_pixels(std::max(report.width, report.height))},
        {"edge_pixels", kEdgeTolerancePixels}}},
      {"pixels", pixels},
      {"compared_pixels", report.compared_pixels},
      {"identical", report.identical},
      {"max_abs_difference", report.max_difference},
      {"mean_abs_difference", report.mean_difference},
      // JSON has no infinity: identical images have no PSNR.
      {"psnr_db", std::isfinite(report.psnr_db) ? json(report.psnr_db) : json(nullptr)},
      {"draws", draws},
      {"timing_ms",
       {{"raster", result.raster_ms}, {"ray_cast", result.ray_ms}, {"compare", result.compare_ms}}},
  };
  if (report.compared_pixels > 0) {
    json worst = where(report.worst.x, report.worst.y);
    worst["difference"] = report.worst.difference;
    worst["allowed"] = report.worst.allowed;
    worst["ratio"] = report.worst_ratio;
    worst["raster"] = color(report.worst.raster);
    worst["ray"] = color(report.worst.ray);
    worst["draw_id"] = report.worst.draw_id;
    worst["primitive"] = report.worst.primitive;
    worst["raster_depth"] = report.worst.raster_depth;
    worst["ray_depth"] = report.worst.ray_depth;
    worst["snap_sensitivity"] = report.worst.snap_sensitivity;
    out["worst_pixel"] = worst;
  } else {
    out["worst_pixel"] = nullptr;
  }
  if (report.has_failure_example) {
    json failure = where(report.failure_x, report.failure_y);
    failure["class"] = to_string(report.failure_class);
    out["first_failure"] = failure;
  } else {
    out["first_failure"] = nullptr;
  }
  return out;
}

std::string report_text(const scene::Scene& scene, const SceneCrosscheck& result) {
  const ComparisonReport& report = result.comparison.report;
  std::ostringstream text;
  text << scene.source << ": " << report.width << "x" << report.height << ", "
       << (report.passed() ? "PASSED" : "FAILED") << "\n";
  for (size_t c = 0; c < kPixelClassCount; ++c)
    text << "  " << to_string(PixelClass(c)) << ": " << report.counts[c] << "\n";
  char line[256];
  if (report.compared_pixels > 0) {
    std::snprintf(line, sizeof line,
                  "  same primitive: %llu pixels, max |diff| %.3g, mean %.3g, PSNR %s dB%s\n",
                  (unsigned long long)report.compared_pixels, report.max_difference,
                  report.mean_difference,
                  std::isfinite(report.psnr_db) ? std::to_string(report.psnr_db).c_str() : "inf",
                  report.identical ? " (bit-identical)" : "");
    text << line;
    std::snprintf(line, sizeof line,
                  "  worst pixel: image (%u, %u) = window (%u, %u): |diff| %.3g, allowed %.3g\n",
                  report.worst.x, report.height - 1 - report.worst.y, report.worst.x,
                  report.worst.y, report.worst.difference, report.worst.allowed);
    text << line;
  }
  if (report.has_failure_example) {
    std::snprintf(line, sizeof line,
                  "  first failing pixel: image (%u, %u) = window (%u, %u): %s\n", report.failure_x,
                  report.height - 1 - report.failure_y, report.failure_x, report.failure_y,
                  to_string(report.failure_class));
    text << line;
  }
  const RayCastStatistics& s = result.ray_statistics;
  std::snprintf(line, sizeof line,
                "  raster %.1f ms; ray cast %.1f ms (BVH %.1f, trace %.1f = %.1f Mrays/s, shade "
                "%.1f); compare %.1f ms\n",
                result.raster_ms, result.ray_ms, ms(s.build_ns), ms(s.trace_ns),
                s.trace_ns ? double(s.rays) / ms(s.trace_ns) * 1e-3 : 0.0, ms(s.shade_ns),
                result.compare_ms);
  text << line;
  return text.str();
}

}  // namespace shadelab::crosscheck
