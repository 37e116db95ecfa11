// The dragon frame both benchmark programs draw: the Stanford dragon (tools/fetch_dragon.sh)
// with a camera that frames it (eye 0.25 in front of its middle, 45 degrees), Phong's light
// and material, depth test on with GL_LESS. One definition, so bench_crosscheck's ray cast
// and bench_pipeline's raster frames are the same frame.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/shaders/lighting.h"

namespace shadelab::bench {

// The dragon at `level` (find_dragon's levels), loaded once; nothing when it is not fetched.
inline const Mesh* dragon_mesh(const std::string& level) {
  static std::map<std::string, std::optional<Mesh>> loaded;
  const auto [entry, first_time] = loaded.try_emplace(level);
  if (first_time)
    if (const std::optional<std::filesystem::path> path = find_dragon(level))
      entry->second = load_mesh(*path);
  return entry->second ? &*entry->second : nullptr;
}

struct DragonCamera {
  glm::mat4 projection;
  shaders::ShadingUniforms uniforms;
};

inline DragonCamera dragon_camera(float aspect) {
  const glm::mat4 view =
      glm::lookAt(glm::vec3(0, 0.12f, 0.25f), glm::vec3(0, 0.12f, 0), glm::vec3(0, 1, 0));
  DragonCamera camera{glm::perspective(glm::radians(45.0f), aspect, 0.01f, 10.0f), {}};
  camera.uniforms = shaders::make_shading_uniforms(view, camera.projection);
  camera.uniforms.light.position = view * glm::vec4(0.3f, 0.4f, 0.5f, 1.0f);
  camera.uniforms.material.shininess = 40.0f;
  return camera;
}

}  // namespace shadelab::bench
