// shadelab-demo: renders the demo image with no input and says where it wrote it.
// Three copies of a sphere lit by the per-fragment Phong shader, one draw each, with the
// normal varying's qualifier overridden at run time: smooth (perspective-correct, the
// shader's declaration), noperspective, and flat (each triangle takes its provoking
// vertex's normal: faceted).
#include <cstdio>
#include <exception>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "image_output.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/phong.h"

int main(int argc, char** argv) {
  using namespace shadelab;
  const std::string path = argc > 1 ? argv[1] : "shadelab-demo.png";
  try {
    constexpr uint32_t kWidth = 1200, kHeight = 440;
    Renderer renderer;
    Framebuffer framebuffer(kWidth, kHeight);
    framebuffer.clear_color(glm::vec4(0.08f, 0.09f, 0.11f, 1.0f));

    const Mesh sphere = make_uv_sphere(1.0f, 24, 32);
    const std::vector<VertexAttribute> attributes = sphere.attributes();
    const DrawInput input = indexed_draw(attributes, sphere.indices);

    const glm::mat4 projection =
        glm::perspective(glm::radians(24.0f), float(kWidth) / kHeight, 0.1f, 100.0f);
    const glm::mat4 view = glm::lookAt(glm::vec3(0, 0.6f, 9.5f), glm::vec3(0), glm::vec3(0, 1, 0));
    const Qualifier normal_qualifier[3] = {Qualifier::Smooth, Qualifier::NoPerspective,
                                           Qualifier::Flat};
    DrawStatistics total;
    for (int i = 0; i < 3; ++i) {
      shaders::PhongPerFragmentShader::Uniforms uniforms;
      uniforms.model_view =
          view * glm::translate(glm::mat4(1.0f), glm::vec3(2.6f * float(i - 1), 0, 0));
      uniforms.normal_matrix = glm::mat3(glm::transpose(glm::inverse(uniforms.model_view)));
      uniforms.model_view_projection = projection * uniforms.model_view;
      uniforms.light.position = view * glm::vec4(4, 6, 8, 1);
      uniforms.material.Kd = glm::vec3(0.9f, 0.5f, 0.3f);
      uniforms.material.Ka = uniforms.material.Kd;
      uniforms.material.Ks = glm::vec3(0.6f);
      uniforms.material.shininess = 40.0f;
      PipelineState state;
      state.depth.test = true;
      state.rasterizer.cull = CullMode::Back;
      state.qualifier_overrides = {{1, normal_qualifier[i]}};  // varying 1: eye_normal
      total += renderer.draw<shaders::PhongPerFragmentShader>(framebuffer, state, input, uniforms);
    }
    tools::write_color_image(framebuffer, path);
    std::printf(
        "shadelab-demo: wrote %s (%ux%u): per-fragment Phong with the normal smooth, "
        "noperspective and flat (left to right)\n",
        path.c_str(), kWidth, kHeight);
    std::printf(
        "  %llu vertex shader invocations, %llu triangles rasterized, %llu fragments "
        "shaded (+%llu helpers), %u threads\n",
        (unsigned long long)total.vertex_shader_invocations,
        (unsigned long long)total.rasterized_primitives,
        (unsigned long long)total.fragment_shader_invocations,
        (unsigned long long)total.helper_invocations, renderer.threads());
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "shadelab-demo: %s\n", error.what());
    return 1;
  }
}
