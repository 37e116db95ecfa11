// Case 8: shading per sample and the multisample operations at 4x, against llvmpipe. Read
// back sample by sample (multisample_gl.h), shadelab must interpolate `sample` varyings and
// every varying under minimum sample shading at the same sample llvmpipe does, report the
// same gl_SampleID, gl_SamplePosition and gl_SampleMaskIn, evaluate interpolateAtSample,
// -Centroid and -Offset at the same places, and keep the same samples under
// glSampleCoverage, alpha to coverage and gl_SampleMask.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "multisample_gl.h"

namespace shadelab::conformance {
namespace {

namespace gen = shadelab::testing;

// The window position, as attribute 1 holds it, at `qualifier`'s place, and a flat id.
std::string position_vertex_shader(const char* qualifier) {
  return std::string(R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_window;
layout(location = 2) in vec4 a_flat;
)") + qualifier +
         R"( out vec2 v_window;
flat out vec4 v_flat;
void main() {
  gl_Position = a_position;
  v_window = a_window.xy;
  v_flat = a_flat;
}
)";
}
std::string fragment_shader(const char* qualifier, const char* body) {
  return std::string("#version 450 core\n") + qualifier + R"( in vec2 v_window;
flat in vec4 v_flat;
layout(location = 0) out vec4 o;
void main() { )" +
         body + " }\n";
}

// The families without slivers: on those llvmpipe's float plane equations put a value up
// to 0.65 pixel from its position (multisample.cpp), so where it was taken cannot be read.
std::vector<Family> placeable_families() {
  std::vector<Family> out;
  for (Family& family : families())
    if (std::string(family.name) != "slivers") out.push_back(std::move(family));
  return out;
}

// Both sides wrote the same samples, and each written sample's colour .xy is the same
// window position within 1/64 pixel (the candidates, centre and samples, are 1/8 or more
// apart). Returns the written samples.
uint64_t expect_same_positions(const char* what, const SampleImage& gl, const sl::Framebuffer& sl) {
  int differences = 0;
  uint64_t written = 0;
  for (size_t i = 0; i < gl.size(); ++i) {
    const vec4 a = gl[i], b = sl.color_data()[i];
    written += a.w > 0 ? 1 : 0;
    const bool same =
        a.w == b.w &&
        (a.w <= 0 || (std::abs(a.x - b.x) < 1.0f / 64 && std::abs(a.y - b.y) < 1.0f / 64));
    if (!same && ++differences <= 5)
      ADD_FAILURE() << what << ": " << sample_name(i) << ": llvmpipe " << str(a) << ", shadelab "
                    << str(b);
  }
  EXPECT_EQ(differences, 0) << what;
  EXPECT_GT(written, 2000u) << what;
  return written;
}

class SampleShading : public MultisampleTest {};

TEST_F(SampleShading, SampleVaryingsAreInterpolatedAtLlvmpipesSamples) {
  const GLuint program = this->program(
      position_vertex_shader("noperspective sample").c_str(),
      fragment_shader("noperspective sample", "o = vec4(v_window, 0.0, 1.0);").c_str());
  for (const Family& family : placeable_families()) {
    const std::vector<Vertex> vertices = window_vertices(family.triangles);
    draw(program, vertices, false);
    expect_same_positions(
        family.name, read_samples(),
        render_shadelab_samples<PositionShader<sl::Qualifier::NoPerspectiveSample>>(vertices,
                                                                                    false));
  }
}

// Colour = (the window position at the centre, a sample varying's x, 1), or with
// kFragCoord gl_FragCoord.xy in place of the first: a `sample` varying runs the shader per
// sample, and moves gl_FragCoord to the sample but not the other varyings.
template <bool kFragCoord>
struct OneSampleVaryingShader {
  struct Uniforms {};
  static constexpr std::array varyings{
      sl::Varying{"window", 2, sl::Qualifier::NoPerspective},
      sl::Varying{"at_sample", 1, sl::Qualifier::NoPerspectiveSample}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<3>& out) {
    out.position = in[0];
    out.varyings = {in[1].x, in[1].y, in[1].x};
  }
  static void fragment(const sl::Fragment<3>& in, const Uniforms&, sl::FragmentOutput& out) {
    const vec4 at = kFragCoord ? in.frag_coord() : vec4(in.varying(0), in.varying(1), 0, 0);
    out.color[0] = vec4(at.x, at.y, in.varying(2), 1.0f);
  }
};

TEST_F(SampleShading, ASampleVaryingLeavesTheOthersAtTheCentre) {
  const std::string vertex = R"(#version 450 core
layout(location = 0) in vec4 a_position;
layout(location = 1) in vec4 a_window;
noperspective out vec2 v_window;
noperspective sample out float v_sample;
void main() {
  gl_Position = a_position;
  v_window = a_window.xy;
  v_sample = a_window.x;
}
)";
  const auto fragment = [](const char* position) {
    return std::string(R"(#version 450 core
noperspective in vec2 v_window;
noperspective sample in float v_sample;
layout(location = 0) out vec4 o;
void main() { o = vec4()") +
           position + ", v_sample, 1.0); }\n";
  };
  const GLuint centre = program(vertex.c_str(), fragment("v_window").c_str());
  const GLuint frag_coord = program(vertex.c_str(), fragment("gl_FragCoord.xy").c_str());
  const std::vector<Vertex> vertices = window_vertices(placeable_families()[0].triangles);
  draw(centre, vertices, false);
  expect_same_positions("the other varyings", read_samples(),
                        render_shadelab_samples<OneSampleVaryingShader<false>>(vertices, false));
  draw(frag_coord, vertices, false);
  expect_same_positions("gl_FragCoord", read_samples(),
                        render_shadelab_samples<OneSampleVaryingShader<true>>(vertices, false));
}

TEST_F(SampleShading, MinSampleShadingMovesEveryVaryingToTheSample) {
  const GLuint program =
      this->program(position_vertex_shader("noperspective").c_str(),
                    fragment_shader("noperspective", "o = vec4(v_window, 0.0, 1.0);").c_str());
  const std::vector<Vertex> vertices = window_vertices(placeable_families()[0].triangles);
  for (const float value : {0.25f, 0.5f, 1.0f}) {
    draw(program, vertices, false, [&] {
      glEnable(GL_SAMPLE_SHADING);
      glMinSampleShading(value);
    });
    sl::PipelineState state;
    state.multisample.min_sample_shading = value;
    expect_same_positions(("min sample shading " + std::to_string(value)).c_str(), read_samples(),
                          render_shadelab_samples<PositionShader<sl::Qualifier::NoPerspective>>(
                              vertices, false, state));
  }
}

// Colour = (gl_SampleID, gl_SamplePosition, gl_SampleMaskIn[0]).
struct SampleBuiltInShader {
  struct Uniforms {};
  static constexpr bool sample_shading = true;
  static constexpr std::array<sl::Varying, 0> varyings{};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const sl::Fragment<0>& in, const Uniforms&, sl::FragmentOutput& out) {
    const sl::SamplePosition p = in.sample_position();
    out.color[0] = vec4(float(in.sample_id()), p.x, p.y, float(in.sample_mask_in()));
  }
};

// Colour = (gl_SampleMaskIn[0], 0, 0, 1), per pixel.
struct MaskInShader {
  struct Uniforms {};
  static constexpr std::array<sl::Varying, 0> varyings{};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<0>& out) {
    out.position = in[0];
  }
  static void fragment(const sl::Fragment<0>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = vec4(float(in.sample_mask_in()), 0.0f, 0.0f, 1.0f);
  }
};

void expect_identical(const std::string& what, const SampleImage& gl, const sl::Framebuffer& sl) {
  int differences = 0;
  uint64_t written = 0;
  for (size_t i = 0; i < gl.size(); ++i) {
    written += gl[i] != vec4(0.0f) ? 1 : 0;
    if (gl[i] != sl.color_data()[i] && ++differences <= 5)
      ADD_FAILURE() << what << ": " << sample_name(i) << ": llvmpipe " << str(gl[i])
                    << ", shadelab " << str(sl.color_data()[i]);
  }
  EXPECT_EQ(differences, 0) << what;
  EXPECT_GT(written, 2000u) << what;
}

TEST_F(SampleShading, SampleIdPositionAndMaskInAreLlvmpipes) {
  const GLuint per_sample =
      program(position_vertex_shader("noperspective").c_str(),
              fragment_shader("noperspective",
                              "o = vec4(gl_SampleID, gl_SamplePosition, gl_SampleMaskIn[0]);")
                  .c_str());
  const GLuint per_pixel = program(
      position_vertex_shader("noperspective").c_str(),
      fragment_shader("noperspective", "o = vec4(gl_SampleMaskIn[0], 0.0, 0.0, 1.0);").c_str());
  for (const Family& family : families()) {
    const std::vector<Vertex> vertices = window_vertices(family.triangles);
    draw(per_sample, vertices, false);
    expect_identical(std::string(family.name) + ", per sample", read_samples(),
                     render_shadelab_samples<SampleBuiltInShader>(vertices, false));
    draw(per_pixel, vertices, false, [] {
      glEnable(GL_SAMPLE_MASK);
      glSampleMaski(0, 0b1011u);
    });
    sl::PipelineState state;
    state.multisample.sample_mask = 0b1011u;
    expect_identical(std::string(family.name) + ", per pixel under a sample mask", read_samples(),
                     render_shadelab_samples<MaskInShader>(vertices, false, state));
  }
}

// Colour = (interpolateAtSample(window, 2), interpolateAtOffset(window, (0.25, -0.125))),
// or interpolateAtCentroid's .xy and a second offset's.
template <bool kCentroid>
struct InterpolateAtShader {
  struct Uniforms {};
  static constexpr bool interpolates_at = true;
  static constexpr std::array varyings{sl::Varying{"window", 2, sl::Qualifier::NoPerspective}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<2>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
    out.write(1, in[1].y);
  }
  static void fragment(const sl::Fragment<2>& in, const Uniforms&, sl::FragmentOutput& out) {
    if (kCentroid)
      out.color[0] = vec4(in.interpolate_at_centroid(0), in.interpolate_at_centroid(1),
                          in.interpolate_at_offset(0, -0.5f, 0.4375f),
                          in.interpolate_at_offset(1, -0.5f, 0.4375f));
    else
      out.color[0] = vec4(in.interpolate_at_sample(0, 2), in.interpolate_at_sample(1, 2),
                          in.interpolate_at_offset(0, 0.25f, -0.125f),
                          in.interpolate_at_offset(1, 0.25f, -0.125f));
  }
};

// Both sides wrote the same samples, every value the same window position within 1/64.
void expect_same_values(const char* what, const SampleImage& gl, const sl::Framebuffer& sl) {
  int differences = 0;
  for (size_t i = 0; i < gl.size(); ++i) {
    const vec4 a = gl[i], b = sl.color_data()[i];
    bool same = true;
    for (int c = 0; c < 4; ++c) same = same && std::abs(a[c] - b[c]) < 1.0f / 64;
    if (!same && ++differences <= 5)
      ADD_FAILURE() << what << ": " << sample_name(i) << ": llvmpipe " << str(a) << ", shadelab "
                    << str(b);
  }
  EXPECT_EQ(differences, 0) << what;
}

TEST_F(SampleShading, InterpolateAtIsLlvmpipes) {
  const GLuint at_sample =
      program(position_vertex_shader("noperspective").c_str(),
              fragment_shader("noperspective",
                              "o = vec4(interpolateAtSample(v_window, 2), "
                              "interpolateAtOffset(v_window, vec2(0.25, -0.125)));")
                  .c_str());
  const GLuint at_centroid =
      program(position_vertex_shader("noperspective").c_str(),
              fragment_shader("noperspective",
                              "o = vec4(interpolateAtCentroid(v_window), "
                              "interpolateAtOffset(v_window, vec2(-0.5, 0.4375)));")
                  .c_str());
  const vec4 clear(-1.0f);
  for (const Family& family : placeable_families()) {
    const std::vector<Vertex> vertices = window_vertices(family.triangles);
    draw(at_sample, vertices, false, {}, clear);
    expect_same_values(
        family.name, read_samples(),
        render_shadelab_samples<InterpolateAtShader<false>>(vertices, false, {}, clear));
    draw(at_centroid, vertices, false, {}, clear);
    expect_same_values(
        family.name, read_samples(),
        render_shadelab_samples<InterpolateAtShader<true>>(vertices, false, {}, clear));
  }
}

// Colour = (1, flat id, 0, alpha) additively, alpha = fract(id x 0.618) (the same float on
// both sides), and gl_SampleMask[0] = id & 15 when kMask.
template <bool kMask>
struct CoverageShader {
  struct Uniforms {};
  static constexpr bool writes_sample_mask = kMask;
  static constexpr std::array varyings{sl::Varying{"id", 1, sl::Qualifier::Flat}};
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[2].x);
  }
  static void fragment(const sl::Fragment<1>& in, const Uniforms&, sl::FragmentOutput& out) {
    const float id = in.varying(0), scaled = id * 0.618f;
    out.color[0] = vec4(1.0f, id, 0.0f, scaled - std::floor(scaled));
    out.sample_mask = uint32_t(id) & 15u;
  }
};

TEST_F(SampleShading, CoverageOperationsAreLlvmpipes) {
  const auto coverage_program = [&](const char* extra) {
    return program(position_vertex_shader("noperspective").c_str(),
                   fragment_shader("noperspective",
                                   (std::string("float scaled = v_flat.x * 0.618; o = vec4(1.0, "
                                                "v_flat.x, 0.0, scaled - floor(scaled)); ") +
                                    extra)
                                       .c_str())
                       .c_str());
  };
  const GLuint plain = coverage_program(""),
               masked = coverage_program("gl_SampleMask[0] = int(v_flat.x) & 15;");
  const std::vector<Vertex> vertices = counting_vertices(families()[0].triangles);
  // glSampleCoverage.
  for (const auto& [value, invert] : {std::pair{0.5f, false}, std::pair{0.3f, true},
                                      std::pair{0.8f, false}, std::pair{0.74f, true}}) {
    draw(plain, vertices, true, [&] {
      glEnable(GL_SAMPLE_COVERAGE);
      glSampleCoverage(value, invert);
    });
    sl::PipelineState state;
    state.multisample.sample_coverage = sl::SampleCoverage{value, invert};
    SampleImage gl = read_samples();
    sl::Framebuffer ours = render_shadelab_samples<CoverageShader<false>>(vertices, true, state);
    for (size_t i = 0; i < gl.size(); ++i) gl[i].w = ours.color_data()[i].w;  // sums of alphas
    expect_identical("sample coverage " + std::to_string(value) + (invert ? " inverted" : ""), gl,
                     ours);
  }
  // Alpha to coverage, and gl_SampleMask.
  for (const bool mask : {false, true}) {
    draw(mask ? masked : plain, vertices, true, [&] {
      if (!mask) glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    });
    sl::PipelineState state;
    state.multisample.alpha_to_coverage = !mask;
    const SampleImage gl = read_samples();
    const sl::Framebuffer ours =
        mask ? render_shadelab_samples<CoverageShader<true>>(vertices, true, state)
             : render_shadelab_samples<CoverageShader<false>>(vertices, true, state);
    int differences = 0;
    for (size_t i = 0; i < gl.size(); ++i) {
      const vec4 a = gl[i], b = ours.color_data()[i];
      if ((a.x != b.x || a.y != b.y) && ++differences <= 5)
        ADD_FAILURE() << (mask ? "gl_SampleMask" : "alpha to coverage") << ": " << sample_name(i)
                      << ": llvmpipe " << str(a) << ", shadelab " << str(b);
    }
    EXPECT_EQ(differences, 0) << (mask ? "gl_SampleMask" : "alpha to coverage");
  }
}

}  // namespace
}  // namespace shadelab::conformance
