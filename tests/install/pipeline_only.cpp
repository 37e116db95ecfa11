// Links shadelab::pipeline alone: one triangle, counted. tools/check_install.sh then checks
// the program needs none of the other libraries' dependencies at run time.
#include <array>
#include <cstdio>
#include <span>
#include <vector>

#include <shadelab/shadelab.h>
#include <shadelab/version.h>

namespace {

struct White {
  struct Uniforms {};
  static constexpr std::array<shadelab::Varying, 0> varyings{};
  static void vertex(const shadelab::VertexAttributes& in, const Uniforms&,
                     shadelab::VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const shadelab::Fragment<0>&, const Uniforms&,
                       shadelab::FragmentOutput& out) {
    out.color[0] = glm::vec4(1.0f);
  }
};

}  // namespace

int main() {
  // A right triangle over the lower-left half of an 8x8 target, its hypotenuse on the
  // diagonal through pixel corners: 28 pixel centres lie strictly below it.
  const std::vector<float> positions{-1, -1, 0, 1, 1, -1, 0, 1, -1, 1, 0, 1};
  const shadelab::VertexAttribute attribute{positions, 4};
  shadelab::DrawInput input;
  input.attributes = std::span(&attribute, 1);
  input.count = 3;
  shadelab::Framebuffer framebuffer(8, 8);
  shadelab::Renderer renderer({.threads = 1});
  const shadelab::DrawStatistics stats =
      renderer.draw<White>(framebuffer, shadelab::PipelineState{}, input, {});
  std::printf("shadelab %s: %llu fragments\n", SHADELAB_VERSION_STRING,
              (unsigned long long)stats.fragment_shader_invocations);
  return stats.fragment_shader_invocations == 28 ? 0 : 1;
}
