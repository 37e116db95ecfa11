// The floating-point mode the pipeline computes in: round to nearest, every exception
// masked, and denormal floats flushed to zero, as llvmpipe computes (its rasterizer threads
// and its draw module set flush-to-zero and denormals-are-zero; GL leaves denormals to the
// implementation, D3D10 requires the flush). Results below FLT_MIN become 0 and denormal
// inputs read as 0. One fixed mode, not the caller's with bits added: the pool's workers
// and the calling thread share a draw's work, and must compute alike for the images to be
// the same on every thread count. The pool (thread_pool.h) runs every loop body in it, and
// Renderer::draw and RayCaster::draw their own work on the calling thread.
#pragma once

#if defined(__SSE_MATH__)
#include <pmmintrin.h>  // _MM_DENORMALS_ZERO_ON
#include <xmmintrin.h>
#endif

namespace shadelab {

// Puts this thread in the pipeline's mode for its scope, then back in its own mode, keeping
// the exception flags raised meanwhile (they are sticky: a caller testing them after a draw
// sees the draw's too). Where float arithmetic is not SSE (targets other than x86, or x87
// math) it does nothing, and denormals stay IEEE (docs/gl-rules.md).
class PipelineFloatMode {
 public:
#if defined(__SSE_MATH__)
  // MXCSR bits: the six sticky exception flags, the six exception masks, and the two that
  // flush. Rounding bits 0 are round to nearest.
  static constexpr unsigned kExceptionFlags = _MM_EXCEPT_MASK;
  static constexpr unsigned kExceptionMasks = _MM_MASK_MASK;
  static constexpr unsigned kFlushToZero = _MM_FLUSH_ZERO_ON;
  static constexpr unsigned kDenormalsAreZero = _MM_DENORMALS_ZERO_ON;
  static constexpr unsigned kMode = kExceptionMasks | kFlushToZero | kDenormalsAreZero;

  PipelineFloatMode() : saved_(_mm_getcsr()) {
    _mm_setcsr(kMode | (saved_ & kExceptionFlags));
  }
  ~PipelineFloatMode() {
    _mm_setcsr(saved_ | (_mm_getcsr() & kExceptionFlags));
  }
#else
  PipelineFloatMode() = default;
#endif
  PipelineFloatMode(const PipelineFloatMode&) = delete;
  PipelineFloatMode& operator=(const PipelineFloatMode&) = delete;

 private:
#if defined(__SSE_MATH__)
  unsigned saved_;
#endif
};

}  // namespace shadelab
