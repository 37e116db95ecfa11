// The smallest shadelab program: one triangle with a colour per vertex, drawn by the
// pipeline into a 256x256 framebuffer and written as a PNG.
//
//   example_triangle [OUT.png]
#include <cstdio>
#include <exception>
#include <vector>

#include "shadelab/scene/image_io.h"
#include "shadelab/shadelab.h"
#include "shadelab/shaders/unlit.h"

int main(int argc, char** argv) {
  const char* output = argc > 1 ? argv[1] : "triangle.png";
  try {
    // Clip-space positions (x, y, z, w) and colours, one per vertex. With w = 1 and the
    // identity matrix, clip space is normalized device coordinates: the window vertices are
    // (32.5, 32.5), (224.5, 32.5) and (128.5, 224.5), so the centroid (128.5, 96.5) is a
    // pixel centre, where the smooth colour is a third of each vertex colour.
    const std::vector<float> positions{-0.74609375f, -0.74609375f, 0.0f, 1.0f,  //
                                       0.75390625f,  -0.74609375f, 0.0f, 1.0f,  //
                                       0.00390625f,  0.75390625f,  0.0f, 1.0f};
    const std::vector<float> colors{1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1};
    const std::vector<shadelab::VertexAttribute> attributes{{positions, 4}, {colors, 4}};
    shadelab::DrawInput input;
    input.attributes = attributes;
    input.count = 3;

    shadelab::Framebuffer framebuffer(256, 256);
    // Threads: one per hardware thread; the image is the same bit for bit with any count.
    shadelab::Renderer renderer;
    renderer.clear(framebuffer, {.color = glm::vec4(0.1f, 0.1f, 0.1f, 1.0f), .depth = 1.0f});
    // VertexColorShader (shaders_cpp/unlit.h) passes attribute 1 on as a smooth varying.
    const shadelab::DrawStatistics stats = renderer.draw<shadelab::shaders::VertexColorShader>(
        framebuffer, shadelab::PipelineState{}, input, {});
    shadelab::scene::write_color_image(framebuffer, output);
    std::printf("%s: %llu fragments, %llu helper invocations\n", output,
                (unsigned long long)stats.fragment_shader_invocations,
                (unsigned long long)stats.helper_invocations);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "example_triangle: %s\n", error.what());
    return 1;
  }
}
