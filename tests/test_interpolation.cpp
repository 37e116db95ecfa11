// Interpolation of varyings, gl_FragCoord, derivatives and helper invocations, checked
// against an independent double-precision evaluation of docs/gl-rules.md's formulas: the
// reference below never calls the library's interpolation code; it recomputes window
// coordinates and screen-space barycentrics from the clip-space vertices the draw submits.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/mat4x4.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "fixed_point.h"
#include "reference_raster.h"
#include "reference_window.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::cross;
using testing::WindowTriangle;
using Triangle = std::array<glm::vec4, 3>;  // one value per vertex, in submission order

// Tolerance of interpolated values, relative to the range of the vertex values. Vertices
// snap to 1/256 pixel (an error of at most 1/512 pixel per coordinate, rounding to
// nearest); for a sample inside the snapped triangle that moves a linearly interpolated
// value by at most |gradient| * sqrt(2) / 512, and |gradient| <= range / (shortest
// altitude): 81 px in the piglit triangle, 34 px in the smallest one here, so below 1e-4 of
// the range; perspective-correct division amplifies it by at most w_max / w_min (3 in the
// piglit triangle), and float arithmetic adds ~1e-6 (measured worst: 3.5e-5). 1e-3 leaves
// headroom yet is far below what a wrong formula gives (smooth and noperspective differ by
// up to 27% of the range in the piglit triangle).
constexpr double kRelativeTolerance = 1e-3;
// Only pixels whose centres lie at least this far (pixels) inside the triangle, and inside
// the near/far planes, are compared, so the snapping of edges cannot decide coverage.
constexpr double kInteriorMargin = 1.0;

const glm::vec4 kClearColor(-1000.0f);

bool same_bits(float a, float b) {
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
}
bool same_bits(const glm::vec4& a, const glm::vec4& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z) && same_bits(a.w, b.w);
}

// ---- Shaders ----

// Attribute 0: clip position; attribute 1: four values per vertex, passed on as a vec3
// varying "value" declared with qualifier Q and a scalar "other" that is always declared
// smooth, so an override of varying 0 can be seen not to leak into varying 1.
template <Qualifier Q>
struct VaryingShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"value", 3, Q},
                                       Varying{"other", 1, Qualifier::Smooth}};
  static constexpr uint32_t kValue = component_offset(varyings, 0);
  static constexpr uint32_t kOther = component_offset(varyings, 1);

  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<4>& out) {
    out.position = in[0];
    const glm::vec4 values = in[1];
    out.write(kValue, glm::vec3(values));
    out.write(kOther, values.w);
  }
  static void fragment(const Fragment<4>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.read<3>(kValue), in.varying(kOther));
  }
};

// One scalar varying g (attribute 1's x) with qualifier Q; writes (dFdx g, dFdy g,
// fwidth g, gl_HelperInvocation) through the per-fragment interface.
template <Qualifier Q>
struct DerivativeShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"g", 1, Q}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
  }
  static void fragment(const Fragment<1>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] =
        glm::vec4(in.dFdx(0), in.dFdy(0), in.fwidth(0), in.helper_invocation() ? 1.0f : 0.0f);
  }
};

// A shader written per batch: derivatives of an expression no varying holds,
// h = u^2 + 3u of a noperspective u, via lane_dfdx / lane_dfdy. Writes (dh/dx, dh/dy, the
// lane's index within its quad, its quad's helper mask), so the lane numbering and the
// mask can be read back from the lanes that are written.
struct BatchExpressionShader {
  struct Uniforms {};
  static constexpr std::array varyings{Varying{"u", 1, Qualifier::NoPerspective}};
  static void vertex(const VertexAttributes& in, const Uniforms&, VertexOutput<1>& out) {
    out.position = in[0];
    out.write(0, in[1].x);
  }
  static void fragment_batch(const FragmentBatch<1>& in, const Uniforms&, BatchOutput& out) {
    LaneArray h;
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const float u = in.varyings[0][lane];
      h[lane] = u * u + 3.0f * u;
    }
    for (uint32_t lane = 0; lane < kBatchLanes; ++lane) {
      const uint32_t quad_helpers = (uint32_t(in.helper_mask) >> (lane & ~3u)) & 0xFu;
      out.color[0][0][lane] = lane_dfdx(h, lane);
      out.color[0][1][lane] = lane_dfdy(h, lane);
      out.color[0][2][lane] = float(lane & 3u);
      out.color[0][3][lane] = float(quad_helpers);
    }
  }
};

// ---- Drawing ----

template <class S>
DrawStatistics draw_triangle(Renderer& renderer, Framebuffer& framebuffer,
                             const PipelineState& state, const Triangle& position,
                             const Triangle& value) {
  const std::vector<float> positions = testing::flatten({position.begin(), position.end()});
  const std::vector<float> values = testing::flatten({value.begin(), value.end()});
  const std::array<VertexAttribute, 2> attributes{VertexAttribute{positions, 4},
                                                  VertexAttribute{values, 4}};
  DrawInput input;
  input.attributes = attributes;
  input.count = 3;
  return renderer.draw<S>(framebuffer, state, input, typename S::Uniforms{});
}

// Calls f.template operator()<VaryingShader<declared>>().
template <class F>
void with_varying_shader(Qualifier declared, F&& f) {
  switch (declared) {
    case Qualifier::Smooth:
      f.template operator()<VaryingShader<Qualifier::Smooth>>();
      return;
    case Qualifier::NoPerspective:
      f.template operator()<VaryingShader<Qualifier::NoPerspective>>();
      return;
    case Qualifier::Flat:
      f.template operator()<VaryingShader<Qualifier::Flat>>();
      return;
    case Qualifier::Centroid:
    case Qualifier::NoPerspectiveCentroid:
    case Qualifier::Sample:
    case Qualifier::NoPerspectiveSample:
      ADD_FAILURE() << "centroid and sample are tested in test_multisample";
      return;
  }
}

// ---- The reference, in double precision ----

// The draw's viewport and depth range, as docs/gl-rules.md maps clip space to window space.
struct WindowMapping {
  double x = 0, y = 0, width = 0, height = 0;
  double near_value = 0, far_value = 1;
};

WindowMapping mapping_of(const PipelineState& state, const Framebuffer& framebuffer) {
  WindowMapping m;
  const Viewport& v = state.viewport;
  const bool whole = v.width == 0 && v.height == 0;
  m.x = v.x;
  m.y = v.y;
  m.width = whole ? framebuffer.width() : v.width;
  m.height = whole ? framebuffer.height() : v.height;
  m.near_value = state.depth_range.near_value;
  m.far_value = state.depth_range.far_value;
  return m;
}

// The UNCLIPPED triangle in window space. Every w is positive, so its projection is well
// defined even where the near plane cuts it; what clipping leaves of it is exactly the
// part with z_ndc >= -1 (z_ndc is affine in window space on a triangle).
class ReferenceTriangle {
 public:
  ReferenceTriangle(const Triangle& clip, const WindowMapping& m) {
    for (int i = 0; i < 3; ++i) {
      const double w = clip[i].w;
      w_[i] = w;
      window_[i] = {(double(clip[i].x) / w + 1.0) * m.width / 2 + m.x,
                    (double(clip[i].y) / w + 1.0) * m.height / 2 + m.y};
      z_ndc_[i] = double(clip[i].z) / w;
      z_window_[i] =
          (m.far_value - m.near_value) / 2 * z_ndc_[i] + (m.near_value + m.far_value) / 2;
    }
    twice_area_ = cross(window_[1] - window_[0], window_[2] - window_[0]);
    // z_ndc = sum b_i z_i is affine; its gradient from the barycentrics' gradients.
    glm::dvec2 gradient(0.0);
    for (int i = 0; i < 3; ++i) {
      const glm::dvec2 edge = window_[(i + 2) % 3] - window_[(i + 1) % 3];
      gradient += z_ndc_[i] * glm::dvec2(-edge.y, edge.x) / twice_area_;
    }
    z_ndc_gradient_ = std::hypot(gradient.x, gradient.y);
  }

  // Screen-space barycentrics (reference_window.h).
  std::array<double, 3> barycentrics(double px, double py) const {
    return WindowTriangle{window_}.barycentrics(px, py);
  }
  // Distance in pixels from (px, py) to the nearest edge; positive inside.
  double edge_distance(double px, double py) const {
    return WindowTriangle{window_}.edge_distance(px, py);
  }

  // Distance in pixels from (px, py) to the near (z_ndc = -1) or far (z_ndc = 1) plane's
  // trace on the triangle; positive on the kept side.
  double depth_clip_distance(double px, double py) const {
    const double z = interpolate_linear(barycentrics(px, py), z_ndc_);
    const double inside = std::min(z + 1.0, 1.0 - z);
    if (z_ndc_gradient_ == 0)
      return inside >= 0 ? std::numeric_limits<double>::infinity()
                         : -std::numeric_limits<double>::infinity();
    return inside / z_ndc_gradient_;
  }

  // Distance to the boundary of what the pipeline should draw; positive inside.
  double drawn_distance(double px, double py) const {
    return std::min(edge_distance(px, py), depth_clip_distance(px, py));
  }

  // smooth: (sum b_i f_i / w_i) / (sum b_i / w_i).
  double smooth(const std::array<double, 3>& b, const std::array<double, 3>& f) const {
    double numerator = 0, denominator = 0;
    for (int i = 0; i < 3; ++i) {
      numerator += b[i] * f[i] / w_[i];
      denominator += b[i] / w_[i];
    }
    return numerator / denominator;
  }
  // noperspective: sum b_i f_i.
  static double interpolate_linear(const std::array<double, 3>& b, const std::array<double, 3>& f) {
    return b[0] * f[0] + b[1] * f[1] + b[2] * f[2];
  }
  double interpolate(Qualifier q, const std::array<double, 3>& b,
                     const std::array<double, 3>& f) const {
    return q == Qualifier::Smooth ? smooth(b, f) : interpolate_linear(b, f);
  }
  // gl_FragCoord.z: window depth, linear in screen space.
  double window_depth(const std::array<double, 3>& b) const {
    return interpolate_linear(b, z_window_);
  }
  // gl_FragCoord.w: 1 / w_clip, linear in screen space.
  double inverse_w(const std::array<double, 3>& b) const {
    return b[0] / w_[0] + b[1] / w_[1] + b[2] / w_[2];
  }

  const std::array<double, 3>& z_window() const { return z_window_; }
  const std::array<double, 3>& w() const { return w_; }

 private:
  std::array<glm::dvec2, 3> window_;
  std::array<double, 3> w_, z_ndc_, z_window_;
  double twice_area_ = 0;
  double z_ndc_gradient_ = 0;
};

std::array<double, 3> component(const Triangle& values, int c) {
  return {double(values[0][c]), double(values[1][c]), double(values[2][c])};
}
double range_of(const std::array<double, 3>& f) {
  return *std::max_element(f.begin(), f.end()) - *std::min_element(f.begin(), f.end());
}
double range_of_inverse(const std::array<double, 3>& w) {
  return range_of({1.0 / w[0], 1.0 / w[1], 1.0 / w[2]});
}

// The worst deviation over many pixels, so that a failure prints one line naming the
// worst pixel rather than thousands. NaN counts as worse than anything.
struct WorstError {
  double error = 0;
  int x = -1, y = -1;
  double expected = 0, actual = 0;

  void add(double expected_value, double actual_value, int px, int py) {
    const double e = std::fabs(actual_value - expected_value);
    if (!(e <= error) && !std::isnan(error)) {
      error = std::isnan(e) ? std::numeric_limits<double>::quiet_NaN() : e;
      x = px;
      y = py;
      expected = expected_value;
      actual = actual_value;
    }
  }
  std::string where() const {
    std::ostringstream text;
    text.precision(9);
    text << "worst at pixel (" << x << ", " << y << "): expected " << expected << ", got "
         << actual;
    return text.str();
  }
};

std::string pixel_name(uint32_t x, uint32_t y) {
  std::ostringstream name;
  name << "(" << x << ", " << y << ")";
  return name.str();
}

struct CheckCounts {
  uint64_t interior = 0;      // pixels compared with the reference
  uint64_t clipped_away = 0;  // pixels inside the unclipped triangle but beyond a depth plane
};

// Compares every pixel at least kInteriorMargin inside what should be drawn with the
// reference: component c of the colour interpolates with modes[c], flat ones bit for bit
// equal to the provoking vertex's value. Pixels inside the triangle's edges but clearly
// beyond the near/far plane must keep the clear colour.
CheckCounts check_varyings(const Framebuffer& framebuffer, const ReferenceTriangle& reference,
                           const Triangle& values, const std::array<Qualifier, 4>& modes,
                           int provoking) {
  CheckCounts counts;
  std::array<WorstError, 4> worst;
  uint64_t flat_mismatches = 0, clipped_written = 0;
  std::string first_flat_mismatch, first_clipped_written;
  for (uint32_t y = 0; y < framebuffer.height(); ++y) {
    for (uint32_t x = 0; x < framebuffer.width(); ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const glm::vec4 color = framebuffer.color(x, y);
      if (reference.edge_distance(px, py) >= kInteriorMargin &&
          reference.depth_clip_distance(px, py) <= -kInteriorMargin) {
        ++counts.clipped_away;
        if (!same_bits(color, kClearColor) && clipped_written++ == 0)
          first_clipped_written = pixel_name(x, y);
        continue;
      }
      if (reference.drawn_distance(px, py) < kInteriorMargin) continue;
      ++counts.interior;
      const std::array<double, 3> b = reference.barycentrics(px, py);
      for (int c = 0; c < 4; ++c) {
        if (modes[c] == Qualifier::Flat) {
          if (!same_bits(color[c], values[provoking][c]) && flat_mismatches++ == 0) {
            std::ostringstream text;
            text.precision(9);
            text << pixel_name(x, y) << " component " << c << ": expected " << values[provoking][c]
                 << ", got " << color[c];
            first_flat_mismatch = text.str();
          }
        } else {
          worst[c].add(reference.interpolate(modes[c], b, component(values, c)), color[c], int(x),
                       int(y));
        }
      }
    }
  }
  for (int c = 0; c < 4; ++c) {
    if (modes[c] == Qualifier::Flat) continue;
    const double tolerance = kRelativeTolerance * range_of(component(values, c));
    EXPECT_LE(worst[c].error, tolerance)
        << "component " << c << " (" << to_string(modes[c]) << "), " << worst[c].where();
  }
  EXPECT_EQ(flat_mismatches, 0u) << "flat values differ from the provoking vertex's, first at "
                                 << first_flat_mismatch;
  EXPECT_EQ(clipped_written, 0u) << "pixels beyond the near plane were drawn, first at "
                                 << first_clipped_written;
  return counts;
}

// ---- The piglit triangle ----

// piglit's interpolation triangle: eye-space depths 1, 3 and 2, so w_clip = 1, 3, 2 under
// any perspective projection (w = -z_eye). With a 90 degree field of view its window
// vertices on a 128x128 framebuffer are (12.8, 19.2), (115.2, 32), (70.4, 115.2):
// twice the area is 9093.12 px^2, counter-clockwise.
const std::array<glm::dvec3, 3> kEyeTriangle{
    {{-0.8, -0.7, -1.0}, {2.4, -1.5, -3.0}, {0.2, 1.6, -2.0}}};
constexpr uint32_t kPiglitSize = 128;

// Distinct values per vertex: component 0 is vertex 0's barycentric (piglit's colours),
// component 2 holds values no float represents exactly, so flat is checked bit for bit.
const Triangle kPiglitValues{glm::vec4(1.0f, 0.0f, 0.1f, -5.0f),
                             glm::vec4(0.0f, 1.0f, 1.0f / 3.0f, 20.0f),
                             glm::vec4(0.0f, 0.0f, 0.7f, 7.25f)};

Triangle project(const std::array<glm::dvec3, 3>& eye, double near_distance,
                 double far_distance = 10.0) {
  const glm::dmat4 projection =
      glm::perspectiveRH_NO(glm::radians(90.0), 1.0, near_distance, far_distance);
  Triangle clip;
  for (int i = 0; i < 3; ++i) clip[i] = glm::vec4(projection * glm::dvec4(eye[i], 1.0));
  return clip;
}

struct NearClipCase {
  const char* name;
  double near_distance;          // eye-space distance of the near plane
  uint64_t clipped_primitives;   // DrawStatistics::clipped_primitives
  uint64_t output_primitives;    // DrawStatistics::clipping_output_primitives
  uint64_t min_interior_pixels;  // hand-computed lower bound of the pixels compared
};

// The near plane at eye distance d cuts where 1/w = 1/d; 1/w is linear in screen space
// (1, 1/3, 1/2 at the vertices). Lower bounds: area kept minus perimeter * margin,
// rounded down generously.
constexpr NearClipCase kNearClipCases[] = {
    // Area 4546.56 px^2, perimeter ~310 px: ~4240 pixels at least 1 px inside.
    {"no clipping (near 0.5)", 0.5, 0, 1, 4000},
    // 1/w = 2/3 cuts edge 0-1 halfway and edge 0-2 at 2/3 of the way from vertex 0:
    // a quad of 1 - 1/2 * 2/3 = 2/3 of the area (3031 px^2), perimeter ~300: > 2700.
    {"near plane cuts off vertex 0 (near 1.5)", 1.5, 1, 2, 2500},
    // 1/w = 1/2.2 cuts edge 1-0 at 0.18 from vertex 1 and edge 1-2 at 0.73: a triangle of
    // 0.18 * 0.73 = 0.13 of the area (~600 px^2), perimeter ~ 130: > 450.
    {"near plane cuts off vertices 0 and 2 (near 2.2)", 2.2, 1, 1, 400},
};

// A piglit-matrix draw: the triangle in `order`, the qualifier under test in `mode` set
// either by the shader's declaration or by an override of a shader declaring another.
void run_piglit_case(Renderer& renderer, const NearClipCase& clip_case,
                     const std::array<int, 3>& order, ProvokingVertex provoking, Qualifier mode,
                     bool by_override) {
  const Triangle unordered_clip = project(kEyeTriangle, clip_case.near_distance);
  Triangle clip, values;
  for (int i = 0; i < 3; ++i) {
    clip[i] = unordered_clip[order[i]];
    values[i] = kPiglitValues[order[i]];
  }
  PipelineState state;
  state.provoking_vertex = provoking;
  Qualifier declared = mode;
  if (by_override) {
    // Declared as the next qualifier round the cycle, so every override changes something.
    declared = mode == Qualifier::Smooth          ? Qualifier::NoPerspective
               : mode == Qualifier::NoPerspective ? Qualifier::Flat
                                                  : Qualifier::Smooth;
    state.qualifier_overrides = {QualifierOverride{0, mode}};
  }
  Framebuffer framebuffer(kPiglitSize, kPiglitSize);
  framebuffer.clear_color(kClearColor);
  DrawStatistics stats;
  with_varying_shader(declared, [&]<class S>() {
    stats = draw_triangle<S>(renderer, framebuffer, state, clip, values);
  });
  // The near plane really was crossed (or not): the case tests what its name says.
  EXPECT_EQ(stats.clipped_primitives, clip_case.clipped_primitives);
  EXPECT_EQ(stats.clipping_output_primitives, clip_case.output_primitives);

  const ReferenceTriangle reference(clip, mapping_of(state, framebuffer));
  const int provoking_index = provoking == ProvokingVertex::First ? 0 : 2;  // triangle list
  const CheckCounts counts = check_varyings(framebuffer, reference, values,
                                            {mode, mode, mode, Qualifier::Smooth}, provoking_index);
  EXPECT_GT(counts.interior, clip_case.min_interior_pixels);
  if (clip_case.clipped_primitives > 0) {
    EXPECT_GT(counts.clipped_away, 100u);
  }
}

TEST(Interpolation, PiglitMatrixQualifiersTimesNearPlaneClipping) {
  Renderer renderer({.threads = 1});
  // Counter-clockwise as given, and clockwise (vertices 1 and 2 swapped), which setup
  // reorders: values, w and the provoking vertex must follow their vertices.
  const std::array<std::array<int, 3>, 2> orders{{{0, 1, 2}, {0, 2, 1}}};
  for (const NearClipCase& clip_case : kNearClipCases)
    for (const std::array<int, 3>& order : orders)
      for (ProvokingVertex provoking : {ProvokingVertex::First, ProvokingVertex::Last})
        for (Qualifier mode : {Qualifier::Smooth, Qualifier::NoPerspective, Qualifier::Flat})
          for (bool by_override : {false, true}) {
            SCOPED_TRACE(::testing::Message()
                         << clip_case.name << ", order " << order[0] << order[1] << order[2]
                         << ", provoking " << to_string(provoking) << ", " << to_string(mode)
                         << (by_override ? " by override" : " by declaration"));
            run_piglit_case(renderer, clip_case, order, provoking, mode, by_override);
          }
}

TEST(Interpolation, OverrideChangesOnlyTheNamedVarying) {
  Renderer renderer({.threads = 1});
  for (const NearClipCase& clip_case : kNearClipCases) {
    SCOPED_TRACE(clip_case.name);
    const Triangle clip = project(kEyeTriangle, clip_case.near_distance);
    PipelineState state;
    state.provoking_vertex = ProvokingVertex::First;
    // Varying 1 ("other", component 3) becomes flat; varying 0 stays noperspective as declared.
    state.qualifier_overrides = {QualifierOverride{1, Qualifier::Flat}};
    Framebuffer framebuffer(kPiglitSize, kPiglitSize);
    framebuffer.clear_color(kClearColor);
    draw_triangle<VaryingShader<Qualifier::NoPerspective>>(renderer, framebuffer, state, clip,
                                                           kPiglitValues);
    const ReferenceTriangle reference(clip, mapping_of(state, framebuffer));
    const CheckCounts counts = check_varyings(framebuffer, reference, kPiglitValues,
                                              {Qualifier::NoPerspective, Qualifier::NoPerspective,
                                               Qualifier::NoPerspective, Qualifier::Flat},
                                              0);
    EXPECT_GT(counts.interior, clip_case.min_interior_pixels);
  }
}

// ---- A varying equal at the three vertices ----

TEST(Interpolation, EqualVertexValuesInterpolateExactly) {
  Renderer renderer({.threads = 1});
  constexpr uint32_t kSize = 64;
  // w from 0.05 to 16: the perspective weights are far from the screen-space ones.
  // Window depth -0.5 or -1 puts a vertex in front of the near plane (z_ndc -2, -3).
  // Twice the area is 56 * 52 - 4 * 16 = 2848 px^2. z_ndc (linear on screen) is -1 where
  // the near plane cuts: with z_ndc = (-0.4, 0, -2) at 3/8 of edge 0-2 and halfway along
  // 1-2, keeping 1 - 5/8 * 1/2 = 11/16 of the area (979 px^2); with (-3, 0, -2) at 1/3 of
  // edge 1-0 and halfway along 1-2, keeping 1/6 (237 px^2). The lower bounds on pixels at
  // least 1 px inside allow for the margin.
  struct Case {
    const char* name;
    std::array<double, 3> z_window;
    uint64_t clipped_primitives;
    uint64_t min_interior_pixels;
  };
  const Case cases[] = {{"no clipping", {0.3, 0.5, 0.9}, 0, 1100},
                        {"vertex 2 clipped", {0.3, 0.5, -0.5}, 1, 750},
                        {"vertices 0 and 2 clipped", {-1.0, 0.5, -0.5}, 1, 140}};
  const std::array<glm::dvec2, 3> window{{{4, 6}, {60, 10}, {20, 58}}};
  const std::array<double, 3> w{0.05, 1.0, 16.0};
  const float constants[] = {0.1f, 1.0f / 3.0f, -7.25f, 1e-30f, 12345.678f, 3.0e38f};

  for (const Case& clip_case : cases) {
    Triangle clip;
    for (int i = 0; i < 3; ++i)
      clip[i] = testing::clip_from_window(window[i].x, window[i].y, clip_case.z_window[i], w[i],
                                          kSize, kSize);
    const ReferenceTriangle reference(clip, WindowMapping{0, 0, kSize, kSize, 0, 1});
    for (float constant : constants) {
      for (Qualifier mode : {Qualifier::Smooth, Qualifier::NoPerspective, Qualifier::Flat}) {
        SCOPED_TRACE(::testing::Message()
                     << clip_case.name << ", value " << constant << ", " << to_string(mode));
        const Triangle values{glm::vec4(constant), glm::vec4(constant), glm::vec4(constant)};
        PipelineState state;
        // Both varyings switched, so every component interpolates in `mode`.
        state.qualifier_overrides = {QualifierOverride{0, mode}, QualifierOverride{1, mode}};
        Framebuffer framebuffer(kSize, kSize);
        framebuffer.clear_color(kClearColor);
        const DrawStatistics stats = draw_triangle<VaryingShader<Qualifier::Smooth>>(
            renderer, framebuffer, state, clip, values);
        EXPECT_EQ(stats.clipped_primitives, clip_case.clipped_primitives);

        // Every pixel drawn, interior or edge, holds exactly the constant.
        uint64_t written = 0, interior = 0, wrong = 0, interior_missing = 0;
        glm::vec4 first_wrong(0.0f);
        for (uint32_t y = 0; y < kSize; ++y) {
          for (uint32_t x = 0; x < kSize; ++x) {
            const glm::vec4 color = framebuffer.color(x, y);
            const bool drawn = !same_bits(color, kClearColor);
            if (reference.drawn_distance(x + 0.5, y + 0.5) >= kInteriorMargin) {
              ++interior;
              if (!drawn) ++interior_missing;
            }
            if (!drawn) continue;
            ++written;
            if (!same_bits(color, values[0]) && wrong++ == 0) first_wrong = color;
          }
        }
        EXPECT_EQ(wrong, 0u) << "first wrong pixel holds (" << first_wrong.x << ", "
                             << first_wrong.y << ", " << first_wrong.z << ", " << first_wrong.w
                             << ")";
        EXPECT_EQ(interior_missing, 0u);
        EXPECT_GE(written, interior);
        EXPECT_GT(interior, clip_case.min_interior_pixels);
      }
    }
  }
}

// ---- gl_FragCoord ----

TEST(Interpolation, FragCoordIsPixelCentreWindowDepthAndInverseW) {
  Renderer renderer({.threads = 1});
  struct Case {
    const char* name;
    double near_distance;
    Viewport viewport;
    DepthRange depth_range;
    uint64_t min_interior_pixels;
  };
  const Case cases[] = {
      {"default viewport and depth range", 0.5, {}, {}, 4000},
      // The viewport is 112x120 and offset: the triangle's area scales by 112 * 120 / 128^2 = 0.82.
      {"offset viewport, depth range [0.2, 0.6]", 0.5, {8, 4, 112, 120}, {0.2f, 0.6f}, 3000},
      {"near plane clipping, offset viewport, depth range [0.2, 0.6]",
       1.5,
       {8, 4, 112, 120},
       {0.2f, 0.6f},
       1800},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Triangle clip = project(kEyeTriangle, c.near_distance);
    PipelineState state;
    state.viewport = c.viewport;
    state.depth_range = c.depth_range;
    Framebuffer framebuffer(kPiglitSize, kPiglitSize);
    framebuffer.clear_color(kClearColor);
    draw_triangle<testing::FragCoordShader>(renderer, framebuffer, state, clip, Triangle{});
    const ReferenceTriangle reference(clip, mapping_of(state, framebuffer));

    // Depth and 1/w are linear in screen space; the tolerance argument of kRelativeTolerance
    // applies to them as to any noperspective varying.
    const double depth_tolerance = kRelativeTolerance * range_of(reference.z_window());
    const double inverse_w_tolerance = kRelativeTolerance * range_of_inverse(reference.w());
    WorstError depth, inverse_w;
    uint64_t interior = 0, centre_mismatches = 0;
    for (uint32_t y = 0; y < kPiglitSize; ++y) {
      for (uint32_t x = 0; x < kPiglitSize; ++x) {
        const glm::vec4 frag_coord = framebuffer.color(x, y);
        if (same_bits(frag_coord, kClearColor)) continue;
        // x, y: the pixel centre, exactly.
        if (frag_coord.x != float(x) + 0.5f || frag_coord.y != float(y) + 0.5f) ++centre_mismatches;
        const double px = x + 0.5, py = y + 0.5;
        if (reference.drawn_distance(px, py) < kInteriorMargin) continue;
        ++interior;
        const std::array<double, 3> b = reference.barycentrics(px, py);
        depth.add(reference.window_depth(b), frag_coord.z, int(x), int(y));
        inverse_w.add(reference.inverse_w(b), frag_coord.w, int(x), int(y));
      }
    }
    EXPECT_EQ(centre_mismatches, 0u);
    EXPECT_LE(depth.error, depth_tolerance) << "gl_FragCoord.z, " << depth.where();
    EXPECT_LE(inverse_w.error, inverse_w_tolerance) << "gl_FragCoord.w, " << inverse_w.where();
    EXPECT_GT(interior, c.min_interior_pixels);
  }
}

// ---- Derivatives ----

// A triangle whose window vertices are integers and whose w are powers of two, on a 64x64
// framebuffer: x_clip / w * 32 + 32 is exact in float, so snapping moves nothing and the
// only error left is float rounding of the interpolation. Twice the area is
// 56 * 54 - 8 * 16 = 2896 px^2.
constexpr uint32_t kDerivativeSize = 64;
const std::array<glm::dvec2, 3> kExactWindow{{{4, 4}, {60, 12}, {20, 58}}};

Triangle exact_triangle(const std::array<double, 3>& w) {
  Triangle clip;
  for (int i = 0; i < 3; ++i)
    clip[i] = testing::clip_from_window(kExactWindow[i].x, kExactWindow[i].y, 0.5, w[i],
                                        kDerivativeSize, kDerivativeSize);
  return clip;
}

// g = 3 x + 5 y at each vertex (small integers, exact in float).
Triangle linear_gradient_values() {
  Triangle values;
  for (int i = 0; i < 3; ++i)
    values[i] = glm::vec4(float(3 * kExactWindow[i].x + 5 * kExactWindow[i].y));
  return values;
}

// Per-fragment dFdx, dFdy, fwidth of a varying linear in window space: exactly the
// gradient's coefficients. Values stay below 3 * 64 + 5 * 64 = 512, where a float's ulp
// is at most 2^-15 ~ 3e-5; each lane's value is off by a few ulp, a difference of two by
// at most ~1e-4, so 1e-3 is tight against gradients of 3 and 5.
constexpr double kDerivativeTolerance = 1e-3;

template <class S>
void check_linear_derivatives(Renderer& renderer, const Triangle& clip, uint64_t min_pixels) {
  Framebuffer framebuffer(kDerivativeSize, kDerivativeSize);
  framebuffer.clear_color(kClearColor);
  draw_triangle<S>(renderer, framebuffer, PipelineState{}, clip, linear_gradient_values());
  WorstError dx, dy, width;
  uint64_t written = 0, helpers_written = 0;
  for (uint32_t y = 0; y < kDerivativeSize; ++y) {
    for (uint32_t x = 0; x < kDerivativeSize; ++x) {
      const glm::vec4 color = framebuffer.color(x, y);
      if (same_bits(color, kClearColor)) continue;
      ++written;
      // Every pixel, edges included: the helper lanes' values extend the same plane.
      dx.add(3.0, color.x, int(x), int(y));
      dy.add(5.0, color.y, int(x), int(y));
      width.add(8.0, color.z, int(x), int(y));
      if (color.w != 0.0f) ++helpers_written;
    }
  }
  EXPECT_LE(dx.error, kDerivativeTolerance) << "dFdx, " << dx.where();
  EXPECT_LE(dy.error, kDerivativeTolerance) << "dFdy, " << dy.where();
  EXPECT_LE(width.error, kDerivativeTolerance) << "fwidth, " << width.where();
  EXPECT_EQ(helpers_written, 0u) << "a written fragment saw gl_HelperInvocation true";
  // Area 1448 px^2.
  EXPECT_GT(written, min_pixels);
}

TEST(Interpolation, DerivativesOfNoPerspectiveLinearGradient) {
  Renderer renderer({.threads = 1});
  // w = 1, 2, 4: a noperspective varying ignores them.
  check_linear_derivatives<DerivativeShader<Qualifier::NoPerspective>>(
      renderer, exact_triangle({1, 2, 4}), 1300);
}

TEST(Interpolation, DerivativesOfSmoothLinearGradientAtEqualW) {
  Renderer renderer({.threads = 1});
  // w = 1 everywhere: perspective-correct is linear in window space.
  check_linear_derivatives<DerivativeShader<Qualifier::Smooth>>(renderer, exact_triangle({1, 1, 1}),
                                                                1300);
}

TEST(Interpolation, DerivativesOfSmoothVaryingAreFineQuadDifferences) {
  Renderer renderer({.threads = 1});
  // w = 1, 2, 4: a smooth varying is not linear on screen, so its fine derivative is the
  // difference of the exact perspective-correct values at the quad's two pixel centres
  // of the row (dFdx) or column (dFdy). Values 0 to 40: ulp <= 4e-6, the float weights'
  // relative error ~1e-6 gives ~1e-4 per value at most; 5e-4 against derivatives ~0.5.
  constexpr double kSmoothDerivativeTolerance = 5e-4;
  const Triangle clip = exact_triangle({1, 2, 4});
  const Triangle values{glm::vec4(0.0f), glm::vec4(10.0f), glm::vec4(40.0f)};
  Framebuffer framebuffer(kDerivativeSize, kDerivativeSize);
  framebuffer.clear_color(kClearColor);
  draw_triangle<DerivativeShader<Qualifier::Smooth>>(renderer, framebuffer, PipelineState{}, clip,
                                                     values);

  const ReferenceTriangle reference(clip,
                                    WindowMapping{0, 0, kDerivativeSize, kDerivativeSize, 0, 1});
  const std::array<double, 3> f = component(values, 0);
  const auto value_at = [&](uint32_t x, uint32_t y) {
    return reference.smooth(reference.barycentrics(x + 0.5, y + 0.5), f);
  };
  WorstError dx, dy, width;
  uint64_t written = 0;
  for (uint32_t y = 0; y < kDerivativeSize; ++y) {
    for (uint32_t x = 0; x < kDerivativeSize; ++x) {
      const glm::vec4 color = framebuffer.color(x, y);
      if (same_bits(color, kClearColor)) continue;
      ++written;
      const uint32_t quad_x = x & ~1u, quad_y = y & ~1u;
      const double expected_dx = value_at(quad_x + 1, y) - value_at(quad_x, y);
      const double expected_dy = value_at(x, quad_y + 1) - value_at(x, quad_y);
      dx.add(expected_dx, color.x, int(x), int(y));
      dy.add(expected_dy, color.y, int(x), int(y));
      width.add(std::fabs(expected_dx) + std::fabs(expected_dy), color.z, int(x), int(y));
    }
  }
  EXPECT_LE(dx.error, kSmoothDerivativeTolerance) << "dFdx, " << dx.where();
  EXPECT_LE(dy.error, kSmoothDerivativeTolerance) << "dFdy, " << dy.where();
  EXPECT_LE(width.error, 2 * kSmoothDerivativeTolerance) << "fwidth, " << width.where();
  EXPECT_GT(written, 1300u);
}

TEST(Interpolation, PerBatchShaderDerivativesOfAnExpression) {
  Renderer renderer({.threads = 1});
  // u = x / 8 + y / 16 at the (integer) vertices: exact in float, linear on screen.
  Triangle values;
  for (int i = 0; i < 3; ++i)
    values[i] = glm::vec4(float(kExactWindow[i].x / 8 + kExactWindow[i].y / 16));
  Framebuffer framebuffer(kDerivativeSize, kDerivativeSize);
  framebuffer.clear_color(kClearColor);
  draw_triangle<BatchExpressionShader>(renderer, framebuffer, PipelineState{},
                                       exact_triangle({1, 2, 4}), values);

  // h = u^2 + 3u at a pixel centre, from the exact u there.
  const auto h_at = [](uint32_t x, uint32_t y) {
    const double u = (x + 0.5) / 8 + (y + 0.5) / 16;
    return u * u + 3 * u;
  };
  // h < 12^2 + 36 = 180 (ulp ~1.5e-5); u's few-ulp error times dh/du <= 27 gives ~1e-4 per
  // lane, so 1e-3 against derivatives of ~0.4 to ~3.4.
  WorstError dx, dy;
  uint64_t written = 0, wrong_lane = 0, wrong_mask = 0;
  for (uint32_t y = 0; y < kDerivativeSize; ++y) {
    for (uint32_t x = 0; x < kDerivativeSize; ++x) {
      const glm::vec4 color = framebuffer.color(x, y);
      if (same_bits(color, kClearColor)) continue;
      ++written;
      const uint32_t quad_x = x & ~1u, quad_y = y & ~1u;
      dx.add(h_at(quad_x + 1, y) - h_at(quad_x, y), color.x, int(x), int(y));
      dy.add(h_at(x, quad_y + 1) - h_at(x, quad_y), color.y, int(x), int(y));
      // Lane i is (x + (i & 1), y + (i >> 1)) of the quad at even (x, y).
      const uint32_t lane = (x & 1u) + 2 * (y & 1u);
      if (color.z != float(lane)) ++wrong_lane;
      // A written lane is covered, so its own helper bit is clear.
      if (uint32_t(color.w) & (1u << lane)) ++wrong_mask;
    }
  }
  EXPECT_LE(dx.error, 1e-3) << "lane_dfdx, " << dx.where();
  EXPECT_LE(dy.error, 1e-3) << "lane_dfdy, " << dy.where();
  EXPECT_EQ(wrong_lane, 0u);
  EXPECT_EQ(wrong_mask, 0u);
  EXPECT_GT(written, 1300u);
}

// ---- Helper invocations ----

// Tiny triangles on an 8x8 framebuffer, vertices on the 1/256 grid (so snapping is exact)
// and chosen by hand to cover given pixel centres; w = 1.
constexpr uint32_t kHelperSize = 8;

Triangle window_triangle(const std::array<glm::dvec2, 3>& window, double z_window = 0.5) {
  Triangle clip;
  for (int i = 0; i < 3; ++i)
    clip[i] = testing::clip_from_window(window[i].x, window[i].y, z_window, 1.0, kHelperSize,
                                        kHelperSize);
  return clip;
}

struct HelperCase {
  const char* name;
  std::array<glm::dvec2, 3> window;
  std::vector<std::array<uint32_t, 2>> covered;     // pixels whose centres are inside
  std::vector<std::array<uint32_t, 3>> quad_masks;  // written pixel -> its quad's helper mask
  uint64_t helpers;                                 // 4 * quads - covered
};

const std::vector<HelperCase>& helper_cases() {
  static const std::vector<HelperCase> cases = {
      // Centre (4.5, 4.5) only: x, y >= 4.25, x + y <= 9.125. Quad (4, 4), lane 0.
      {"one pixel, lane 0",
       {{{4.25, 4.25}, {4.875, 4.25}, {4.25, 4.875}}},
       {{4, 4}},
       {{4, 4, 0b1110}},
       3},
      // Centre (5.5, 5.5) only. Quad (4, 4), lane 3.
      {"one pixel, lane 3",
       {{{5.25, 5.25}, {5.875, 5.25}, {5.25, 5.875}}},
       {{5, 5}},
       {{5, 5, 0b0111}},
       3},
      // x, y >= 4.25, x + y <= 10.625: centres (4.5, 4.5), (5.5, 4.5), (4.5, 5.5), not
      // (5.5, 5.5). Quad (4, 4), lanes 0, 1, 2.
      {"three pixels of one quad",
       {{{4.25, 4.25}, {6.375, 4.25}, {4.25, 6.375}}},
       {{4, 4}, {5, 4}, {4, 5}},
       {{4, 4, 0b1000}, {5, 4, 0b1000}, {4, 5, 0b1000}},
       1},
      // y >= 4.25 and under the edge (7.5, 4.25) -> (5.25, 4.90625), x >= 5.25: centres
      // (5.5, 4.5) and (6.5, 4.5). Quad (4, 4) lane 1 and quad (6, 4) lane 0.
      {"two pixels of two quads",
       {{{5.25, 4.25}, {7.5, 4.25}, {5.25, 4.90625}}},
       {{5, 4}, {6, 4}},
       {{5, 4, 0b1101}, {6, 4, 0b1110}},
       6},
  };
  return cases;
}

TEST(Interpolation, HelperInvocationsRunButNeverWrite) {
  Renderer renderer({.threads = 1});
  for (const HelperCase& c : helper_cases()) {
    SCOPED_TRACE(c.name);
    const Triangle clip = window_triangle(c.window);
    Triangle g;  // 3 x + 5 y at the vertices, noperspective
    for (int i = 0; i < 3; ++i) g[i] = glm::vec4(float(3 * c.window[i].x + 5 * c.window[i].y));

    // Per-fragment interface: covered lanes see helper_invocation() false, and their
    // derivatives come from the helper lanes' values.
    Framebuffer framebuffer(kHelperSize, kHelperSize);
    framebuffer.clear_color(kClearColor);
    const DrawStatistics stats = draw_triangle<DerivativeShader<Qualifier::NoPerspective>>(
        renderer, framebuffer, PipelineState{}, clip, g);
    EXPECT_EQ(stats.fragment_shader_invocations, c.covered.size());
    EXPECT_EQ(stats.helper_invocations, c.helpers);
    EXPECT_EQ(stats.samples_passed, c.covered.size());
    for (uint32_t y = 0; y < kHelperSize; ++y) {
      for (uint32_t x = 0; x < kHelperSize; ++x) {
        const bool covered = std::find(c.covered.begin(), c.covered.end(),
                                       std::array<uint32_t, 2>{x, y}) != c.covered.end();
        const glm::vec4 color = framebuffer.color(x, y);
        if (!covered) {
          EXPECT_TRUE(same_bits(color, kClearColor))
              << "pixel (" << x << ", " << y << ") was written";
          continue;
        }
        // Extrapolating from a triangle under a pixel wide amplifies float error a
        // little (values ~ 40, weights up to ~3): still well inside 1e-3.
        EXPECT_NEAR(color.x, 3.0, kDerivativeTolerance) << "dFdx at (" << x << ", " << y << ")";
        EXPECT_NEAR(color.y, 5.0, kDerivativeTolerance) << "dFdy at (" << x << ", " << y << ")";
        EXPECT_NEAR(color.z, 8.0, 2 * kDerivativeTolerance)
            << "fwidth at (" << x << ", " << y << ")";
        EXPECT_EQ(color.w, 0.0f) << "covered pixel (" << x << ", " << y
                                 << ") saw gl_HelperInvocation";
      }
    }

    // Per-batch interface: each written lane reports its quad's helper mask, which
    // must name exactly the uncovered lanes.
    Framebuffer batch_framebuffer(kHelperSize, kHelperSize);
    batch_framebuffer.clear_color(kClearColor);
    const DrawStatistics batch_stats =
        draw_triangle<BatchExpressionShader>(renderer, batch_framebuffer, PipelineState{}, clip, g);
    EXPECT_EQ(batch_stats.fragment_shader_invocations, c.covered.size());
    EXPECT_EQ(batch_stats.helper_invocations, c.helpers);
    uint64_t written = 0;
    for (uint32_t y = 0; y < kHelperSize; ++y)
      for (uint32_t x = 0; x < kHelperSize; ++x)
        if (!same_bits(batch_framebuffer.color(x, y), kClearColor)) ++written;
    EXPECT_EQ(written, c.covered.size());
    for (const std::array<uint32_t, 3>& expected : c.quad_masks)
      EXPECT_EQ(batch_framebuffer.color(expected[0], expected[1]).w, float(expected[2]))
          << "helper mask seen by pixel (" << expected[0] << ", " << expected[1] << ")";
  }
}

TEST(Interpolation, EarlyDepthRejectedLanesBecomeHelpers) {
  Renderer renderer({.threads = 1});
  // The three-pixel triangle at depth 0.5 with pixel (5, 4)'s stored depth 0: early depth
  // testing (the shader neither discards nor writes depth) rejects it, and its lane runs
  // as a helper so that the quad still has derivatives.
  const HelperCase& c = helper_cases()[2];
  const Triangle clip = window_triangle(c.window, 0.5);
  Triangle g;
  for (int i = 0; i < 3; ++i) g[i] = glm::vec4(float(3 * c.window[i].x + 5 * c.window[i].y));
  Framebuffer framebuffer(kHelperSize, kHelperSize);
  framebuffer.clear_color(kClearColor);
  framebuffer.clear_depth(1.0f);
  framebuffer.depth_data()[framebuffer.index(5, 4)] = 0.0f;
  PipelineState state;
  state.depth.test = true;
  const DrawStatistics stats =
      draw_triangle<BatchExpressionShader>(renderer, framebuffer, state, clip, g);
  EXPECT_EQ(stats.early_depth_rejects, 1u);
  EXPECT_EQ(stats.fragment_shader_invocations, 2u);
  EXPECT_EQ(stats.helper_invocations, 2u);
  EXPECT_EQ(stats.samples_passed, 2u);
  EXPECT_TRUE(same_bits(framebuffer.color(5, 4), kClearColor));
  // Lanes 1 (rejected) and 3 (uncovered) are helpers.
  EXPECT_EQ(framebuffer.color(4, 4).w, float(0b1010));
  EXPECT_EQ(framebuffer.color(4, 5).w, float(0b1010));
}

TEST(Interpolation, QuadEmptiedByEarlyDepthRunsNoHelpers) {
  Renderer renderer({.threads = 1});
  // The two-quad triangle with pixel (6, 4) rejected by early depth: its quad has no
  // fragment left, so none of its lanes count as helpers, although it may be shaded with
  // the other quad in one batch. Quad (4, 4) keeps 1 invocation and 3 helpers.
  const HelperCase& c = helper_cases()[3];
  const Triangle clip = window_triangle(c.window, 0.5);
  Framebuffer framebuffer(kHelperSize, kHelperSize);
  framebuffer.clear_color(kClearColor);
  framebuffer.clear_depth(1.0f);
  framebuffer.depth_data()[framebuffer.index(6, 4)] = 0.0f;
  PipelineState state;
  state.depth.test = true;
  const DrawStatistics stats =
      draw_triangle<BatchExpressionShader>(renderer, framebuffer, state, clip, Triangle{});
  EXPECT_EQ(stats.early_depth_rejects, 1u);
  EXPECT_EQ(stats.fragment_shader_invocations, 1u);
  EXPECT_EQ(stats.helper_invocations, 3u);
  EXPECT_TRUE(same_bits(framebuffer.color(6, 4), kClearColor));
  EXPECT_EQ(framebuffer.color(5, 4).w, float(0b1101));
}

TEST(Interpolation, HelperCountOfALargeTriangleIsFourPerQuadMinusCovered) {
  Renderer renderer({.threads = 1});
  // The exact triangle's vertices are integers, so their fixed-point values are known
  // exactly and tests/reference_raster.h decides coverage independently. Its quads span
  // many batches, the last one partly filled: padding lanes must not count.
  const std::array<double, 3> w{1, 2, 4};
  Framebuffer framebuffer(kDerivativeSize, kDerivativeSize);
  framebuffer.clear_color(kClearColor);
  const DrawStatistics stats = draw_triangle<DerivativeShader<Qualifier::NoPerspective>>(
      renderer, framebuffer, PipelineState{}, exact_triangle(w), linear_gradient_values());
  std::array<testing::FixedPoint, 3> fixed;
  for (int i = 0; i < 3; ++i)
    fixed[i] = {int64_t(kExactWindow[i].x) * kSubpixelOne,
                int64_t(kExactWindow[i].y) * kSubpixelOne};
  uint64_t covered = 0, quads = 0, wrongly_written = 0;
  for (uint32_t qy = 0; qy < kDerivativeSize; qy += 2) {
    for (uint32_t qx = 0; qx < kDerivativeSize; qx += 2) {
      uint32_t in_quad = 0;
      for (uint32_t lane = 0; lane < 4; ++lane) {
        const uint32_t x = qx + (lane & 1u), y = qy + (lane >> 1);
        const bool inside = testing::reference_covers(fixed[0], fixed[1], fixed[2], int(x), int(y));
        in_quad += inside ? 1 : 0;
        if (inside == same_bits(framebuffer.color(x, y), kClearColor)) ++wrongly_written;
      }
      covered += in_quad;
      quads += in_quad > 0 ? 1 : 0;
    }
  }
  EXPECT_EQ(wrongly_written, 0u) << "pixels written differ from the reference coverage";
  EXPECT_EQ(stats.fragment_shader_invocations, covered);
  EXPECT_EQ(stats.helper_invocations, 4 * quads - covered);
  // Area 1448 px^2; its ~400 quads need ~100 batches.
  EXPECT_GT(covered, 1300u);
}

// ---- Noperspective varyings on a clipped edge that is vertical on screen ----

// The near plane cuts edge A-B, whose window x is the same at both ends (40) while clip x
// differs (0.25 at w = 1, 1.0 at w = 4). The new vertex's noperspective value must come
// from its window-space position along A-B (t = 1/3 here: z_ndc is 0 at A and -3 at B,
// linear on screen), not from the clip-space t (1/9). Choosing the window-space axis by
// which clip coordinate differs (x here) finds an axis along which the edge does not move
// on screen; the axis must be chosen by the window-space extent.
TEST(Interpolation, NoPerspectiveAfterClippingAnEdgeVerticalOnScreen) {
  Renderer renderer({.threads = 1});
  constexpr uint32_t kSize = 64;
  const Triangle clip{testing::clip_from_window(40, 10, 0.5, 1.0, kSize, kSize),   // A
                      testing::clip_from_window(40, 54, -1.0, 4.0, kSize, kSize),  // B, clipped
                      testing::clip_from_window(10, 30, 0.5, 2.0, kSize, kSize)};  // C
  const Triangle values{glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), glm::vec4(1.0f, 1.0f, 1.0f, 2.0f),
                        glm::vec4(0.5f, 0.0f, 1.0f, 3.0f)};
  Framebuffer framebuffer(kSize, kSize);
  framebuffer.clear_color(kClearColor);
  const DrawStatistics stats = draw_triangle<VaryingShader<Qualifier::NoPerspective>>(
      renderer, framebuffer, PipelineState{}, clip, values);
  EXPECT_EQ(stats.clipped_primitives, 1u);
  const ReferenceTriangle reference(clip, WindowMapping{0, 0, kSize, kSize, 0, 1});
  const CheckCounts counts = check_varyings(framebuffer, reference, values,
                                            {Qualifier::NoPerspective, Qualifier::NoPerspective,
                                             Qualifier::NoPerspective, Qualifier::Smooth},
                                            2);
  // Twice the area is 1320 px^2; z_ndc >= -1 keeps b_B <= 1/3, 5/9 of the area (367 px^2).
  EXPECT_GT(counts.interior, 250u);
}

}  // namespace
}  // namespace shadelab
