// The vocabulary of the pipeline: enums and small value types shared by every stage.
// Each enum mirrors the GL state it emulates; the GL name is given beside each value.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Every error the library reports: bad input, bad state, resource limits. The message
// names the draw, the field, the index and the value involved.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `text` as an error message can show it, for echoing what a file holds: bytes that are
// neither printable ASCII nor part of valid UTF-8 become \xNN, and text longer than
// `max_bytes` is cut there and ends "...", so binary garbage cannot flood a terminal or
// make a message that is not text.
std::string printable(std::string_view text, size_t max_bytes = 64);

// A rectangle of window pixels (x right, y up).
struct PixelRect {
  int32_t min_x, min_y, max_x, max_y;  // inclusive; empty when min > max
  bool empty() const { return min_x > max_x || min_y > max_y; }
};

// The adjacency topologies are drawn as GL draws them without a geometry shader: their
// adjacent vertices are shaded, and only the triangles are rasterized.
enum class Topology : uint8_t {
  TriangleList,            // GL_TRIANGLES
  TriangleStrip,           // GL_TRIANGLE_STRIP
  TriangleFan,             // GL_TRIANGLE_FAN
  TrianglesAdjacency,      // GL_TRIANGLES_ADJACENCY
  TriangleStripAdjacency,  // GL_TRIANGLE_STRIP_ADJACENCY
};

enum class ProvokingVertex : uint8_t {
  First,  // GL_FIRST_VERTEX_CONVENTION
  Last,   // GL_LAST_VERTEX_CONVENTION (GL's default)
};

// Interpolation qualifier of a varying, as GLSL declares it, with its auxiliary storage
// qualifier: `centroid` interpolates at a covered sample where the pixel is not wholly
// covered, `sample` at each sample, with the shader run once per covered sample
// (docs/gl-rules.md, "Multisampling"); in a single-sample framebuffer either is the
// qualifier without it.
enum class Qualifier : uint8_t {
  Smooth,                 // perspective-correct (GLSL's default)
  NoPerspective,          // linear in window space
  Flat,                   // the provoking vertex's value, bit for bit
  Centroid,               // smooth centroid
  NoPerspectiveCentroid,  // noperspective centroid
  Sample,                 // smooth sample
  NoPerspectiveSample,    // noperspective sample
};

constexpr bool is_noperspective(Qualifier q) {
  return q == Qualifier::NoPerspective || q == Qualifier::NoPerspectiveCentroid ||
         q == Qualifier::NoPerspectiveSample;
}
constexpr bool is_centroid(Qualifier q) {
  return q == Qualifier::Centroid || q == Qualifier::NoPerspectiveCentroid;
}
constexpr bool is_sample(Qualifier q) {
  return q == Qualifier::Sample || q == Qualifier::NoPerspectiveSample;
}
// The interpolation without its auxiliary qualifier: Smooth, NoPerspective or Flat.
constexpr Qualifier interpolation_of(Qualifier q) {
  return q == Qualifier::Flat  ? q
         : is_noperspective(q) ? Qualifier::NoPerspective
                               : Qualifier::Smooth;
}

enum class FrontFace : uint8_t {
  CounterClockwise,  // GL_CCW (default)
  Clockwise,         // GL_CW
};

enum class CullMode : uint8_t {
  None,          // GL_CULL_FACE disabled
  Front,         // GL_FRONT
  Back,          // GL_BACK
  FrontAndBack,  // GL_FRONT_AND_BACK
};

enum class CompareFunc : uint8_t {
  Never,         // GL_NEVER
  Less,          // GL_LESS (default)
  Equal,         // GL_EQUAL
  LessEqual,     // GL_LEQUAL
  Greater,       // GL_GREATER
  NotEqual,      // GL_NOTEQUAL
  GreaterEqual,  // GL_GEQUAL
  Always,        // GL_ALWAYS
};

enum class BlendFactor : uint8_t {
  Zero,              // GL_ZERO
  One,               // GL_ONE
  SrcColor,          // GL_SRC_COLOR
  OneMinusSrcColor,  // GL_ONE_MINUS_SRC_COLOR
  DstColor,          // GL_DST_COLOR
  OneMinusDstColor,  // GL_ONE_MINUS_DST_COLOR
  SrcAlpha,          // GL_SRC_ALPHA
  OneMinusSrcAlpha,  // GL_ONE_MINUS_SRC_ALPHA
  DstAlpha,          // GL_DST_ALPHA
  OneMinusDstAlpha,  // GL_ONE_MINUS_DST_ALPHA
};

enum class BlendEquation : uint8_t {
  Add,              // GL_FUNC_ADD
  Subtract,         // GL_FUNC_SUBTRACT
  ReverseSubtract,  // GL_FUNC_REVERSE_SUBTRACT
  Min,              // GL_MIN
  Max,              // GL_MAX
};

std::string to_string(Topology topology);
std::string to_string(ProvokingVertex provoking);
std::string to_string(Qualifier qualifier);
std::string to_string(CompareFunc func);

}  // namespace shadelab

SHADELAB_API_END
