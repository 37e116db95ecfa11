// The pixel history of one pixel: every fragment each draw generated there (core/trace.h),
// with its exact reference, next to what the Embree ray cast found along the same pixel's
// ray, and the difference between the two sets of barycentrics.
// Takes: a Scene and a pixel in image coordinates (x right, y down, origin top-left).
// Produces: the traced cross-check of the scene and the pixel's window coordinates; as
// text for a terminal and as JSON (docs/probe.md has the schema).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "shadelab/api.h"
#include "shadelab/crosscheck/scene_crosscheck.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

struct ProbeResult {
  uint32_t image_x = 0, image_y = 0;   // as asked
  int32_t window_x = 0, window_y = 0;  // GL window coordinates (y up)
  SceneCrosscheck check;               // raster.traces and objects[i].hits hold the pixel's
  std::vector<std::vector<std::string>> component_names;  // per object: "eye_normal.x", ...
};

// Throws shadelab::Error naming the pixel and the image size when the pixel lies outside.
// `registry`: where the scene's shader names are looked up. A multisample scene is traced
// without the ray cast (crosscheck_scene casts it sample by sample): no hits, no
// comparison classes.
ProbeResult probe_scene(const scene::Scene& scene, Renderer& renderer, scene::SceneMeshes& meshes,
                        uint32_t image_x, uint32_t image_y,
                        const scene::ShaderRegistry& registry = scene::ShaderRegistry::built_in());

nlohmann::json probe_json(const scene::Scene& scene, const ProbeResult& probe);
// The same as readable text, from `json` (probe_json's, possibly filtered).
std::string probe_text(const scene::Scene& scene, const ProbeResult& probe,
                       const nlohmann::json& json);

}  // namespace shadelab::crosscheck

SHADELAB_API_END
