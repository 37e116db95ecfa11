// A batch's lanes as SIMD registers (xsimd), for shaders that evaluate a batch in lockstep
// through `fragment_batch` or `vertex_batch`: one instruction shades several fragments or
// vertices. Only what the shaders here need: a float per lane, a 3-vector of them, loads
// from lane arrays and a fragment batch's varyings, stores to lane arrays and to a
// fragment batch's colour outputs.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>
// GCC 12 warns that the "undefined" source operand of AVX-512 intrinsics (_mm512_sqrt_ps,
// and the many that xsimd::pow inlines) is, or may be, used uninitialized (GCC bug 105593,
// fixed in GCC 13); the warning is located in the intrinsics header, so it is silenced
// where that header is first included.
#pragma GCC diagnostic push
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <xsimd/xsimd.hpp>
#pragma GCC diagnostic pop

#include "shadelab/api.h"
#include "shadelab/core/shader.h"

SHADELAB_API_BEGIN

namespace shadelab::shaders {

// The widest register the build targets (16 floats with AVX-512, 8 with AVX2, 4 with
// SSE); a batch is kBatchLanes / kLaneWidth registers.
using Lanes = xsimd::batch<float>;
inline constexpr uint32_t kLaneWidth = uint32_t(Lanes::size);
static_assert(kBatchLanes % kLaneWidth == 0, "a batch must be a whole number of registers");
static_assert(kVertexBatchSize % kLaneWidth == 0,
              "a vertex batch must be a whole number of registers");

struct Vec3Lanes {
  Lanes x, y, z;

  static Vec3Lanes broadcast(const glm::vec3& v) { return {Lanes(v.x), Lanes(v.y), Lanes(v.z)}; }
};

inline Vec3Lanes operator+(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3Lanes operator-(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3Lanes operator-(const Vec3Lanes& a) {
  return {-a.x, -a.y, -a.z};
}
inline Vec3Lanes operator*(const Vec3Lanes& a, const Lanes& s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline Vec3Lanes operator*(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
inline Lanes dot(const Vec3Lanes& a, const Vec3Lanes& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
// As glm::normalize: v * inversesqrt(dot(v, v)), with inversesqrt = 1 / sqrt computed
// exactly (a true division, no reciprocal-square-root estimate).
inline Vec3Lanes normalize(const Vec3Lanes& v) {
  const Lanes inverse_length = Lanes(1.0f) / xsimd::sqrt(dot(v, v));
  return v * inverse_length;
}
// As GLSL reflect(i, n) = i - 2 dot(n, i) n.
inline Vec3Lanes reflect(const Vec3Lanes& i, const Vec3Lanes& n) {
  return i - n * (Lanes(2.0f) * dot(n, i));
}

// Register `r` (lanes r * kLaneWidth onwards) of a lane array.
inline Lanes load_lanes(const LaneArray& values, uint32_t r) {
  return Lanes::load_aligned(values.data() + r * kLaneWidth);
}

// Register `r` of three consecutive lane arrays, x, y and z.
inline Vec3Lanes load_vec3_lanes(const LaneArray* xyz, uint32_t r) {
  return {load_lanes(xyz[0], r), load_lanes(xyz[1], r), load_lanes(xyz[2], r)};
}

template <uint32_t N>
Vec3Lanes load_vec3_lanes(const FragmentBatch<N>& batch, uint32_t offset, uint32_t r) {
  return load_vec3_lanes(&batch.varyings[offset], r);
}

// Stores a 3-vector register to lanes r * kLaneWidth onwards of three lane arrays.
inline void store_vec3_lanes(std::array<LaneArray, 3>& values, uint32_t r, const Vec3Lanes& v) {
  v.x.store_aligned(values[0].data() + r * kLaneWidth);
  v.y.store_aligned(values[1].data() + r * kLaneWidth);
  v.z.store_aligned(values[2].data() + r * kLaneWidth);
}

// Writes (rgb, alpha) of register `r`'s lanes to colour output `attachment`.
inline void store_color(BatchOutput& out, uint32_t attachment, uint32_t r, const Vec3Lanes& rgb,
                        float alpha) {
  auto& color = out.color[attachment];
  rgb.x.store_aligned(color[0].data() + r * kLaneWidth);
  rgb.y.store_aligned(color[1].data() + r * kLaneWidth);
  rgb.z.store_aligned(color[2].data() + r * kLaneWidth);
  Lanes(alpha).store_aligned(color[3].data() + r * kLaneWidth);
}

}  // namespace shadelab::shaders

SHADELAB_API_END
