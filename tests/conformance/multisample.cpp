// Case 7: 4x multisampling (llvmpipe's only count). Additive counting scenes of the coverage
// case's triangle families drawn into a 4-sample framebuffer, read back sample by sample
// (texelFetch of the multisample texture), must match shadelab's per-sample coverage exactly:
// each sample's hit count and the sum of the flat ids of the triangles that hit it. The
// sample positions must equal glGetMultisamplefv's, and the resolve (glBlitFramebuffer) must
// equal Framebuffer::resolved().
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "multisample_gl.h"

namespace shadelab::conformance {
namespace {

namespace gen = shadelab::testing;

constexpr const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 2) in vec4 a_flat;
flat out vec4 v_flat;
void main() {
  gl_Position = a_position;
  v_flat = a_flat;
}
)";

constexpr const char* kFragmentShader = R"(#version 450 core
flat in vec4 v_flat;
layout(location = 0) out vec4 o_count;
void main() { o_count = vec4(1.0, v_flat.x, 0.0, 1.0); }
)";

// The window position where a fragment's centroid varyings are interpolated: attribute 1
// holds each vertex's window position.
constexpr const char* kCentroidVertexShader = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_window;
noperspective centroid out vec2 v_window;
void main() {
  gl_Position = a_position;
  v_window = a_window.xy;
}
)";
constexpr const char* kCentroidFragmentShader = R"(#version 450 core
noperspective centroid in vec2 v_window;
layout(location = 0) out vec4 o_position;
void main() { o_position = vec4(v_window, 0.0, 1.0); }
)";

// Colour = (1, flat id, 0, 1): additively, a sample's hits and the sum of its triangles' ids.
struct CountShader {
  struct Uniforms {};
  static constexpr std::array varyings{sl::Varying{"flat", 1, sl::Qualifier::Flat}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[2].x);
  }
  static void fragment(const sl::Fragment<1>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = vec4(1.0f, in.varying(0), 0.0f, 1.0f);
  }
};

// Colour = the window position of attribute 1, noperspective centroid: the centroid.
using CentroidShader = PositionShader<sl::Qualifier::NoPerspectiveCentroid>;

class Multisample : public MultisampleTest {
 protected:
  void SetUp() override {
    MultisampleTest::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    count_program_ = program(kVertexShader, kFragmentShader);
    centroid_program_ = program(kCentroidVertexShader, kCentroidFragmentShader);
  }

  // The triangles drawn additively with the counting program, or overwriting with the
  // centroid one.
  void draw(const std::vector<Vertex>& vertices, bool centroid = false,
            std::optional<uint32_t> sample_mask = std::nullopt) {
    MultisampleTest::draw(centroid ? centroid_program_ : count_program_, vertices, !centroid, [&] {
      if (!sample_mask) return;
      glEnable(GL_SAMPLE_MASK);
      glSampleMaski(0, *sample_mask);
    });
  }

  GLuint count_program_ = 0, centroid_program_ = 0;
};

template <class Shader = CountShader>
sl::Framebuffer render_shadelab_samples(const std::vector<Vertex>& vertices,
                                        std::optional<uint32_t> sample_mask = std::nullopt) {
  sl::PipelineState state;
  state.multisample.sample_mask = sample_mask;
  return conformance::render_shadelab_samples<Shader>(vertices, std::is_same_v<Shader, CountShader>,
                                                      state);
}

TEST_F(Multisample, SamplePositionsAreLlvmpipes) {
  const auto positions = sl::sample_positions(kSamples);
  for (uint32_t s = 0; s < kSamples; ++s) {
    float position[2] = {-1, -1};
    glGetMultisamplefv(GL_SAMPLE_POSITION, s, position);
    EXPECT_EQ(positions[s].x, position[0]) << "sample " << s;
    EXPECT_EQ(positions[s].y, position[1]) << "sample " << s;
  }
}

// Sample positions in GL's y-up convention, checked by coverage rather than by the query: a
// rectangle over the bottom 0.3 of row 0 covers only 4x sample 0 (y = 0.125) on both sides.
TEST_F(Multisample, SampleOrientationByCoverage) {
  std::vector<Vertex> vertices;
  const double top = 0.3;
  for (const auto& [x, y] : {std::pair{0.0, 0.0},
                             {double(kW), 0.0},
                             {double(kW), top},
                             {0.0, 0.0},
                             {double(kW), top},
                             {0.0, top}})
    vertices.push_back({clip_from_window(x, y, 0.5, 1.0), vec4(0.0f), vec4(1.0f)});
  draw(vertices);
  const SampleImage gl = read_samples();
  const sl::Framebuffer ours = render_shadelab_samples(vertices);
  for (uint32_t s = 0; s < kSamples; ++s) {
    EXPECT_EQ(gl[7 * kSamples + s].x, s == 0 ? 1.0f : 0.0f) << "llvmpipe, sample " << s;
    EXPECT_EQ(ours.sample_color(7, 0, s).x, s == 0 ? 1.0f : 0.0f) << "shadelab, sample " << s;
  }
}

TEST_F(Multisample, PerSampleCoverageIsLlvmpipes) {
  for (const Family& family : families()) {
    const std::vector<Vertex> vertices = counting_vertices(family.triangles);
    draw(vertices);
    const SampleImage gl = read_samples();
    const std::vector<vec4> gl_resolved = read_resolved();
    const sl::Framebuffer ours = render_shadelab_samples(vertices);
    int differences = 0;
    uint64_t covered = 0;
    for (size_t i = 0; i < gl.size(); ++i) {
      const vec4 a = gl[i], b = ours.color_data()[i];
      covered += a.x > 0 ? 1 : 0;
      if ((a.x != b.x || a.y != b.y) && ++differences <= 5)
        ADD_FAILURE() << family.name << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe " << str(a)
                      << ", shadelab " << str(b);
    }
    EXPECT_EQ(differences, 0) << family.name;
    EXPECT_GT(covered, 2000u) << family.name;  // the scene covers samples at all
    const sl::Framebuffer resolved = ours.resolved();
    int resolve_differences = 0;
    for (size_t p = 0; p < gl_resolved.size(); ++p)
      if (gl_resolved[p] != resolved.color_data()[p] && ++resolve_differences <= 5)
        ADD_FAILURE() << family.name << ": resolved pixel " << p << ": llvmpipe "
                      << str(gl_resolved[p]) << ", shadelab " << str(resolved.color_data()[p]);
    EXPECT_EQ(resolve_differences, 0) << family.name;
  }
}

// Each sample holds the centroid of the last fragment written there: llvmpipe's and
// shadelab's must be the same choice of position. llvmpipe's is the candidate (the centre
// or one of the 4 samples, 1/4 pixel apart or more each way) nearest its interpolated value
// (vertices on the 1/256 grid, so both start from the same window positions). Not on
// slivers: there llvmpipe's float plane equations put the value up to 0.65 pixel off, so
// its choice cannot be read back.
int nearest_candidate(const vec4& value, int x, int y) {
  const auto positions = sl::sample_positions(kSamples);
  int best = -1;
  double best_distance = std::hypot(value.x - (x + 0.5), value.y - (y + 0.5));
  for (int s = 0; s < int(kSamples); ++s) {
    const double d = std::hypot(value.x - (x + double(positions[size_t(s)].x)),
                                value.y - (y + double(positions[size_t(s)].y)));
    if (d < best_distance) {
      best = s;
      best_distance = d;
    }
  }
  return best;
}

TEST_F(Multisample, CentroidPositionsAreLlvmpipes) {
  for (const Family& family : families()) {
    if (std::string(family.name) == "slivers") continue;
    const std::vector<Vertex> vertices = window_vertices(family.triangles);
    draw(vertices, true);
    const SampleImage gl = read_samples();
    const sl::Framebuffer ours = render_shadelab_samples<CentroidShader>(vertices);
    int differences = 0;
    for (size_t i = 0; i < gl.size(); ++i) {
      const vec4 a = gl[i], b = ours.color_data()[i];
      const int x = int(i / kSamples) % kW, y = int(i / kSamples / kW);
      const bool same =
          a.w == b.w && (a.w == 0 || nearest_candidate(a, x, y) == nearest_candidate(b, x, y));
      if (!same && ++differences <= 5)
        ADD_FAILURE() << family.name << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe " << str(a)
                      << ", shadelab " << str(b);
    }
    EXPECT_EQ(differences, 0) << family.name;
  }
}

// glSampleMaski: the same samples left, on the random triangles, for a few masks.
TEST_F(Multisample, SampleMaskIsLlvmpipes) {
  const std::vector<Vertex> vertices = counting_vertices(families()[0].triangles);
  for (const uint32_t mask : {0b0110u, 0b1001u, 0b0001u}) {
    draw(vertices, false, mask);
    const SampleImage gl = read_samples();
    const sl::Framebuffer ours = render_shadelab_samples(vertices, mask);
    int differences = 0;
    for (size_t i = 0; i < gl.size(); ++i)
      if ((gl[i].x != ours.color_data()[i].x || gl[i].y != ours.color_data()[i].y) &&
          ++differences <= 5)
        ADD_FAILURE() << "mask " << mask << ": pixel (" << (i / kSamples) % kW << ", "
                      << i / kSamples / kW << ") sample " << i % kSamples << ": llvmpipe "
                      << str(gl[i]) << ", shadelab " << str(ours.color_data()[i]);
    EXPECT_EQ(differences, 0) << mask;
  }
}

}  // namespace
}  // namespace shadelab::conformance
