// Embree asks for flush-to-zero and denormals-are-zero in every thread that traces. This
// sets both for a scope and restores the thread's previous mode after it: the threads that
// trace also shade, and the shading must compute with IEEE denormals, as the rasterizer's.
#pragma once

#include <xmmintrin.h>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

class FlushDenormals {
 public:
  FlushDenormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero); }
  ~FlushDenormals() { _mm_setcsr(saved_); }
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
  // MXCSR bits.
  static constexpr unsigned kFlushToZero = 0x8000u;
  static constexpr unsigned kDenormalsAreZero = 0x0040u;
  unsigned saved_;
};

}  // namespace shadelab::crosscheck

SHADELAB_API_END
