// A shader plugin: a toon shader (diffuse light in four bands) defined here and registered
// as "example.toon", so that a scene file names it like a built-in shader:
//
//   shadelab render scene.json --plugin ./libexample_toon_plugin.so
//   with  "shader": {"name": "example.toon"}  in the scene, or  "plugins": [...]  in it.
//
// shader_kernel<ToonShader>() instantiates the shader's own loops here, in the plugin, so it
// runs as fast as a built-in one; the library draws the kernel, cross-checks it and probes
// it like any other. It takes the scene's ShadingUniforms (camera, light, material), as
// every shader a scene can name does.
#include <array>
#include <cmath>
#include <memory>

#include <glm/geometric.hpp>

#include "shadelab/scene/plugin.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/lighting_shaders.h"
#include "shadelab/shaders/phong.h"

namespace {

using shadelab::shaders::ShadingUniforms;

struct ToonShader {
  using Uniforms = ShadingUniforms;
  static constexpr std::array varyings{
      shadelab::Varying{"eye_position", 3, shadelab::Qualifier::Smooth},
      shadelab::Varying{"eye_normal", 3, shadelab::Qualifier::Smooth}};
  static constexpr uint32_t kPosition = shadelab::component_offset(varyings, 0);
  static constexpr uint32_t kNormal = shadelab::component_offset(varyings, 1);
  static constexpr float kBands = 4.0f;

  static void vertex(const shadelab::VertexAttributes& in, const Uniforms& u,
                     shadelab::VertexOutput<6>& out) {
    const shadelab::shaders::EyeSpaceVertex eye = shadelab::shaders::transform_vertex(in, u, out);
    out.write(kPosition, eye.position);
    out.write(kNormal, eye.normal);
  }
  // Kd times the diffuse term rounded up to a quarter: 1 where the surface faces the light.
  static void fragment(const shadelab::Fragment<6>& in, const Uniforms& u,
                       shadelab::FragmentOutput& out) {
    const glm::vec3 n = glm::normalize(in.read<3>(kNormal));
    const glm::vec3 to_light = glm::normalize(glm::vec3(u.light.position) - in.read<3>(kPosition));
    const float diffuse = std::max(glm::dot(n, to_light), 0.0f);
    const float band = std::ceil(diffuse * kBands) / kBands;
    out.color[0] = glm::vec4(u.material.Kd * u.light.Ld * band, 1.0f);
  }
};

// A built-in shader type under a name of the plugin's too: its kernel compiled here, so
// comparing it with the built-in "phong.per-fragment" on the same scene measures what a
// plugin's draw costs against a built-in's.
const shadelab::scene::PluginShader kShaders[] = {
    {"example.toon", &shadelab::shader_kernel<ToonShader>(), {}},
    {"example.phong-per-fragment",
     &shadelab::shader_kernel<shadelab::shaders::PhongPerFragmentShader<>>(),
     {}},
};

}  // namespace

SHADELAB_PLUGIN("shadelab example: toon", kShaders)
