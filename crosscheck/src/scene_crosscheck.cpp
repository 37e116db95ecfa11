#include "shadelab/crosscheck/scene_crosscheck.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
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

namespace {

// Sample `sample` of a multisample framebuffer's colour 0, depth and ids, as a
// single-sample framebuffer.
Framebuffer sample_plane(const Framebuffer& framebuffer, uint32_t sample) {
  Framebuffer plane(framebuffer.width(), framebuffer.height(),
                    {.color_attachments = 1, .depth = true, .primitive_id = true, .draw_id = true});
  for (uint32_t y = 0; y < framebuffer.height(); ++y)
    for (uint32_t x = 0; x < framebuffer.width(); ++x) {
      const size_t i = plane.index(x, y), from = framebuffer.sample_index(x, y, sample);
      plane.color_data()[i] = framebuffer.color_data()[from];
      plane.depth_data()[i] = framebuffer.depth_data()[from];
      plane.primitive_id_data()[i] = framebuffer.primitive_id_data()[from];
      plane.draw_id_data()[i] = framebuffer.draw_id_data()[from];
    }
  return plane;
}

// The samples' comparisons as one: their pixels counted together, the worst and the first
// failure of them all, each pixel's class and difference its worst sample's.
Comparison merge_samples(std::vector<Comparison>& samples) {
  Comparison merged = samples.at(0);
  ComparisonReport& report = merged.report;
  double sum_difference = report.mean_difference * double(report.compared_pixels);
  double sum_squares = std::isfinite(report.psnr_db)
                           ? std::pow(10.0, -report.psnr_db / 10.0) * double(report.compared_pixels)
                           : 0.0;
  for (size_t s = 1; s < samples.size(); ++s) {
    const ComparisonReport& other = samples[s].report;
    for (size_t c = 0; c < kPixelClassCount; ++c) report.counts[c] += other.counts[c];
    report.compared_pixels += other.compared_pixels;
    sum_difference += other.mean_difference * double(other.compared_pixels);
    if (std::isfinite(other.psnr_db))
      sum_squares += std::pow(10.0, -other.psnr_db / 10.0) * double(other.compared_pixels);
    report.max_difference = std::max(report.max_difference, other.max_difference);
    report.identical = report.identical && other.identical;
    if (other.worst_ratio > report.worst_ratio) {
      report.worst_ratio = other.worst_ratio;
      report.worst = other.worst;
    }
    if (!report.has_failure_example && other.has_failure_example) {
      report.has_failure_example = true;
      report.failure_x = other.failure_x;
      report.failure_y = other.failure_y;
      report.failure_class = other.failure_class;
    }
    for (size_t i = 0; i < merged.difference.size(); ++i)
      if (samples[s].difference[i] > merged.difference[i] ||
          merged.classes[i] == PixelClass::Background) {
        merged.difference[i] = samples[s].difference[i];
        merged.classes[i] = samples[s].classes[i];
      }
  }
  if (report.compared_pixels > 0) {
    report.mean_difference = sum_difference / double(report.compared_pixels);
    const double mse = sum_squares / double(report.compared_pixels);
    report.psnr_db =
        mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  }
  return merged;
}

}  // namespace

SceneCrosscheck crosscheck_scene(const scene::Scene& scene, Renderer& renderer,
                                 scene::SceneMeshes& meshes, const Tolerance& tolerance,
                                 const scene::Progress& progress, const TraceRequest* trace,
                                 const scene::ShaderRegistry& registry) {
  const std::vector<const scene::ShaderProgram*> programs = scene::object_programs(scene, registry);

  auto start = std::chrono::steady_clock::now();
  SceneCrosscheck result{
      scene::render_scene(scene, renderer, meshes, registry, progress, {}, trace, false),
      RayCastTarget(scene.width, scene.height),
      {},
      {},
      {},
      {},
      {},
      0,
      0,
      0};
  result.raster_ms = elapsed_ms(start);

  start = std::chrono::steady_clock::now();
  RayCaster caster(renderer);
  const glm::dmat4 inverse_projection = glm::inverse(glm::dmat4(scene.camera.projection));
  // One cast per sample, through that sample (one through the centre without samples).
  const uint32_t casts = scene.samples;
  std::vector<Comparison> comparisons;
  for (uint32_t sample = 0; sample < casts; ++sample) {
    RayCastTarget target(scene.width, scene.height);
    Framebuffer& framebuffer = target.framebuffer;
    framebuffer.clear_color(scene.background);
    framebuffer.clear_depth(1.0f);
    framebuffer.clear_primitive_id(kNoPrimitive);
    framebuffer.clear_draw_id(kNoDraw);
    std::vector<DrawGeometry> geometry(scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const scene::SceneObject& object = scene.objects[i];
      if (progress) progress(object.name + ": ray cast, " + programs[i]->name());
      const Mesh& mesh = scene::object_mesh(meshes, i, *programs[i]);
      const std::vector<VertexAttribute> attributes = mesh.attributes();
      const uint32_t draw_id = uint32_t(result.raster.per_object[i].draw_id);
      std::vector<PixelHit> hits;
      const shaders::ShadingUniforms uniforms = scene::object_uniforms(scene, object);
      RayCastDrawSettings settings{inverse_projection, draw_id, trace, &hits};
      if (casts > 1) {
        settings.sample = int32_t(sample);
        settings.samples = casts;
      }
      const RayCastStatistics statistics =
          caster.draw(target, scene::object_state(scene, object, *programs[i]),
                      indexed_draw(attributes, mesh.indices), programs[i]->kernel(),
                      UniformBlock::of(uniforms), settings, &geometry[i]);
      if (sample == 0)
        result.objects.push_back(
            {object.name, programs[i]->name(), draw_id, statistics, std::move(hits)});
      else
        result.objects[i].statistics += statistics;
      result.ray_statistics += statistics;
    }
    const Framebuffer& raster = result.raster.framebuffer;
    const auto compare_start = std::chrono::steady_clock::now();
    comparisons.push_back(
        casts > 1 ? compare_frames(sample_plane(raster, sample), target, geometry, tolerance)
                  : compare_frames(raster, target, geometry, tolerance));
    result.compare_ms += elapsed_ms(compare_start);
    if (sample == 0) {
      result.ray = std::move(target);
      result.geometry = std::move(geometry);
    }
  }
  result.ray_ms = elapsed_ms(start) - result.compare_ms;
  for (const Comparison& comparison : comparisons)
    if (casts > 1) result.per_sample.push_back(comparison.report);
  result.comparison = merge_samples(comparisons);
  if (result.raster.framebuffer.samples() > 1)
    result.raster.framebuffer = result.raster.framebuffer.resolved();
  return result;
}

namespace {

// Each sample's pass or failure and pixel counts; empty for a single-sample scene.
nlohmann::json per_sample_json(const SceneCrosscheck& result) {
  nlohmann::json samples = nlohmann::json::array();
  for (size_t s = 0; s < result.per_sample.size(); ++s) {
    const ComparisonReport& report = result.per_sample[s];
    nlohmann::json pixels = nlohmann::json::object();
    for (size_t c = 0; c < kPixelClassCount; ++c)
      pixels[to_string(PixelClass(c))] = report.counts[c];
    samples.push_back({{"sample", s},
                       {"passed", report.passed()},
                       {"pixels", pixels},
                       {"max_abs_difference", report.max_difference}});
  }
  return samples;
}

}  // namespace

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
      {"per_sample", per_sample_json(result)},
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
  if (!result.per_sample.empty()) {
    text << "  " << result.per_sample.size() << " samples, each cast through and compared:";
    for (size_t s = 0; s < result.per_sample.size(); ++s)
      text << " " << s << (result.per_sample[s].passed() ? " passed" : " FAILED");
    text << "\n";
  }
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
