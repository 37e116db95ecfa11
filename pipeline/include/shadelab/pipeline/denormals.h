// Denormal floats, flushed to zero while the pipeline computes, as llvmpipe computes: its
// rasterizer threads and its draw module set flush-to-zero and denormals-are-zero (GL
// leaves denormals to the implementation; D3D10 requires the flush). Results below
// FLT_MIN become 0, and denormal inputs read as 0. The pool (thread_pool.h) runs every
// loop body under it, which is every stage of a draw and the ray caster's tracing and
// shading (Embree asks the same of the threads that trace).
#pragma once

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Sets flush-to-zero and denormals-are-zero for this thread for its scope, and puts the
// thread's previous mode back after it. On targets other than x86 it does nothing, and
// denormals stay IEEE there (README, "GL rules").
class FlushDenormals {
 public:
#if defined(__SSE__) || defined(__x86_64__)
  FlushDenormals() : saved_(_mm_getcsr()) {
    _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero);
  }
  ~FlushDenormals() {
    _mm_setcsr(saved_);
  }

  // The MXCSR bits.
  static constexpr unsigned kFlushToZero = 0x8000u;
  static constexpr unsigned kDenormalsAreZero = 0x0040u;
#else
  FlushDenormals() = default;
#endif
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
#if defined(__SSE__) || defined(__x86_64__)
  unsigned saved_;
#endif
};

}  // namespace shadelab

SHADELAB_API_END
