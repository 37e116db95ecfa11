// The Stanford bunny with a shader written here: hemisphere lighting, the sky's colour
// from above and the ground's from below, mixed by how far the normal points up. It shows
// what a shader needs: uniforms, varyings with their qualifiers, a vertex and a fragment
// function. The pipeline is instantiated for it at compile time: no virtual call per
// fragment.
//
//   example_bunny [OUT.png] [MESH]   (MESH: the project's assets/bunny.obj)
#include <array>
#include <cstdio>
#include <exception>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/shadelab.h"

namespace {

struct HemisphereShader {
  struct Uniforms {
    glm::mat4 model_view_projection{1.0f};
    glm::mat3 normal_matrix{1.0f};  // object to world: the sky is world-space up
    glm::vec3 sky{0.55f, 0.7f, 1.0f}, ground{0.3f, 0.2f, 0.1f};
  };
  // One smooth varying: the world-space normal, renormalized per fragment.
  static constexpr std::array varyings{shadelab::Varying{"normal", 3, shadelab::Qualifier::Smooth}};
  static constexpr uint32_t kNormal = shadelab::component_offset(varyings, 0);

  // Attribute 0 is the position, attribute 1 the normal (shadelab::Mesh::attributes()).
  static void vertex(const shadelab::VertexAttributes& in, const Uniforms& u,
                     shadelab::VertexOutput<3>& out) {
    out.position = u.model_view_projection * glm::vec4(glm::vec3(in[0]), 1.0f);
    out.write(kNormal, u.normal_matrix * glm::vec3(in[1]));
  }
  static void fragment(const shadelab::Fragment<3>& in, const Uniforms& u,
                       shadelab::FragmentOutput& out) {
    const float up = glm::normalize(in.read<3>(kNormal)).y * 0.5f + 0.5f;
    out.color[0] = glm::vec4(glm::mix(u.ground, u.sky, up), 1.0f);
  }
};

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string output = argc > 1 ? argv[1] : "bunny.png";
    const shadelab::Mesh bunny =
        shadelab::load_mesh(argc > 2 ? argv[2] : shadelab::asset_path("bunny.obj"));

    constexpr uint32_t kWidth = 400, kHeight = 400;
    // The bunny is about 10 units across, from y = 0 to 9.7: look at its middle.
    const glm::mat4 view =
        glm::lookAt(glm::vec3(0.0f, 5.5f, 22.0f), glm::vec3(0.0f, 4.8f, 0.0f), glm::vec3(0, 1, 0));
    const glm::mat4 projection = glm::perspective(glm::radians(40.0f), 1.0f, 0.5f, 100.0f);
    HemisphereShader::Uniforms uniforms;
    uniforms.model_view_projection = projection * view;

    const std::vector<shadelab::VertexAttribute> attributes = bunny.attributes();
    shadelab::PipelineState state;
    state.depth.test = true;
    state.rasterizer.cull = shadelab::CullMode::Back;
    shadelab::Framebuffer framebuffer(kWidth, kHeight);
    shadelab::Renderer renderer;
    renderer.clear(framebuffer, {.color = glm::vec4(0, 0, 0, 1), .depth = 1.0f});
    const shadelab::DrawStatistics stats = renderer.draw<HemisphereShader>(
        framebuffer, state, shadelab::indexed_draw(attributes, bunny.indices), uniforms);
    shadelab::scene::write_color_image(framebuffer, output);
    std::printf("%s: %llu triangles, %llu vertex invocations, %llu fragments\n", output.c_str(),
                (unsigned long long)stats.primitives_submitted,
                (unsigned long long)stats.vertex_shader_invocations,
                (unsigned long long)stats.fragment_shader_invocations);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "example_bunny: %s\n", error.what());
    return 1;
  }
}
