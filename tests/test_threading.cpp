// The thread pool and concurrent use of the library: every index runs exactly once, any
// thread count; renderers drawing at the same time on different threads produce the
// same images as one renderer alone. These tests also run under ThreadSanitizer.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <glm/gtc/matrix_transform.hpp>

#include "float_mode.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/shaders/phong.h"
#include "test_support.h"
#include "thread_pool.h"

namespace shadelab {
namespace {

TEST(ThreadPool, EveryIndexRunsExactlyOnce) {
  for (uint32_t threads : {1u, 2u, 3u, 8u}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (size_t count : {size_t(0), size_t(1), size_t(7), size_t(1000)}) {
      std::vector<std::atomic<int>> runs(count);
      pool.for_each_index(count,
                          [&](size_t i) { runs[i].fetch_add(1, std::memory_order_relaxed); });
      for (size_t i = 0; i < count; ++i)
        EXPECT_EQ(runs[i].load(), 1) << "index " << i << " of " << count;
    }
  }
}

TEST(ThreadPool, OneThreadRunsOnTheCallingThreadInOrder) {
  ThreadPool pool(1);
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<size_t> order;
  pool.for_each_index(5, [&](size_t i) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
}

TEST(ThreadPool, ThreadNumbersNameOneThreadEach) {
  // A body that takes (i, thread) gets a number in [0, threads); one number always means
  // one std::thread, and the calling thread is 0, so per-thread storage indexed by it is
  // never shared.
  for (uint32_t threads : {1u, 2u, 4u}) {
    ThreadPool pool(threads);
    const std::thread::id caller = std::this_thread::get_id();
    std::vector<std::thread::id> owner(threads);
    std::vector<std::mutex> owner_mutex(threads);
    std::atomic<size_t> calls{0};
    pool.for_each_index(2000, [&](size_t, uint32_t thread) {
      ASSERT_LT(thread, threads);
      if (thread == 0) {
        EXPECT_EQ(std::this_thread::get_id(), caller);
      }
      std::lock_guard lock(owner_mutex[thread]);
      if (owner[thread] == std::thread::id()) owner[thread] = std::this_thread::get_id();
      EXPECT_EQ(owner[thread], std::this_thread::get_id()) << "thread number " << thread;
      calls.fetch_add(1, std::memory_order_relaxed);
    });
    EXPECT_EQ(calls.load(), 2000u);
  }
}

TEST(ThreadPool, ExceptionsPropagateAndThePoolStaysUsable) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.for_each_index(100,
                                   [](size_t i) {
                                     if (i == 57) throw std::runtime_error("index 57");
                                   }),
               std::runtime_error);
  std::atomic<size_t> sum = 0;
  pool.for_each_index(100, [&](size_t i) { sum += i; });
  EXPECT_EQ(sum.load(), 4950u);
}

std::vector<glm::vec4> render_sphere(Renderer& renderer, float offset) {
  const Mesh sphere = make_uv_sphere(1.0f, 30, 30);
  const std::vector<VertexAttribute> attributes = sphere.attributes();
  Framebuffer framebuffer(160, 120);
  shaders::ShadingUniforms uniforms;
  uniforms.model_view = glm::translate(glm::mat4(1.0f), glm::vec3(offset, 0.0f, -3.0f));
  uniforms.normal_matrix = glm::mat3(glm::transpose(glm::inverse(uniforms.model_view)));
  uniforms.model_view_projection =
      glm::perspective(glm::radians(50.0f), 160.0f / 120.0f, 0.1f, 10.0f) * uniforms.model_view;
  PipelineState state;
  state.depth.test = true;
  const DrawInput input = indexed_draw(attributes, sphere.indices);
  renderer.draw<shaders::PhongPerFragmentShader<>>(framebuffer, state, input, uniforms);
  return {framebuffer.color_data(), framebuffer.color_data() + framebuffer.pixel_count()};
}

TEST(ThreadPool, EveryThreadRunsBodiesInThePipelinesModeAndTheCallerGetsItsOwnBack) {
#if defined(__SSE_MATH__)
  using Mode = PipelineFloatMode;
  // The control bits (rounding, masks, flush); the low six are sticky exception flags.
  constexpr unsigned kControl = ~Mode::kExceptionFlags & 0xFFFFu;
  constexpr unsigned kRoundTowardZero = _MM_ROUND_TOWARD_ZERO;
  const unsigned test_mode = _mm_getcsr();
  const volatile float small = 1e-20f;  // small * small = 1e-40, below FLT_MIN
  ASSERT_EQ(std::fpclassify(small * small), FP_SUBNORMAL);
  for (uint32_t threads : {1u, 2u, 3u}) {
    ThreadPool pool(threads);
    for (int loop = 0; loop < 2; ++loop) {
      // The caller's mode is not the pipeline's: rounding toward zero, IEEE denormals.
      _mm_setcsr((test_mode & ~Mode::kExceptionFlags) | kRoundTowardZero);
      const unsigned caller_control = _mm_getcsr() & kControl;
      // Each thread's first body waits until every thread has one (or 10 s have passed),
      // so that every thread, the workers too, runs some of the 64.
      std::atomic<uint32_t> arrived{0};
      std::vector<std::atomic<int>> started(threads);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      std::vector<unsigned> control(64), first_control(threads);
      std::vector<uint32_t> thread_of(64);
      std::vector<float> first_product(threads, -1.0f);
      pool.for_each_index(64, [&](size_t i, uint32_t thread) {
        control[i] = _mm_getcsr() & kControl;
        thread_of[i] = thread;
        if (started[thread].exchange(1) == 0) {
          // The thread's first body: its mode is all the pipeline's, and it flushes.
          first_control[thread] = control[i];
          first_product[thread] = small * small;
          arrived.fetch_add(1);
          while (arrived.load() < threads && std::chrono::steady_clock::now() < deadline)
            std::this_thread::yield();
        }
        // A body that leaves its thread in another mode: the next loop must not see it.
        _mm_setcsr(_mm_getcsr() & ~Mode::kFlushToZero);
      });
      ASSERT_EQ(arrived.load(), threads) << "every thread took an index";
      for (uint32_t t = 0; t < threads; ++t) {
        EXPECT_EQ(first_control[t], Mode::kMode) << "thread " << t << ", " << threads << " threads";
        EXPECT_EQ(first_product[t], 0.0f) << "thread " << t << ", " << threads << " threads";
      }
      // The later bodies on a thread ran after one cleared flush-to-zero there; every other
      // bit is the pipeline's on all of them.
      for (size_t i = 0; i < 64; ++i)
        EXPECT_EQ(control[i] & ~Mode::kFlushToZero, Mode::kMode & ~Mode::kFlushToZero)
            << "index " << i << " on thread " << thread_of[i] << ", " << threads << " threads";
      EXPECT_EQ(_mm_getcsr() & kControl, caller_control) << threads << " threads, loop " << loop;
    }
    // A loop that throws gives the caller its mode back too.
    _mm_setcsr(test_mode & ~Mode::kExceptionFlags);
    EXPECT_THROW(pool.for_each_index(8,
                                     [](size_t i) {
                                       if (i == 0) throw std::runtime_error("index 0");
                                     }),
                 std::runtime_error);
    EXPECT_EQ(_mm_getcsr() & kControl, test_mode & kControl) << threads << " threads, a throw";
  }
  // The exception flags a loop raises on the calling thread stay raised: one thread, so
  // the flushed product (underflow, inexact) is computed here.
  _mm_setcsr(test_mode & ~Mode::kExceptionFlags);
  ThreadPool one(1);
  volatile float product = 1.0f;
  one.for_each_index(1, [&](size_t) { product = small * small; });
  EXPECT_EQ(product, 0.0f);
  EXPECT_NE(_mm_getcsr() & _MM_EXCEPT_UNDERFLOW, 0u) << "the underflow flag is kept";
  _mm_setcsr(test_mode);
#else
  GTEST_SKIP() << "the pipeline's floating-point mode is SSE's";
#endif
}

TEST(Concurrency, RenderersOnSeveralThreadsMatchOneRendererAlone) {
  Renderer alone({.threads = 1});
  const std::vector<glm::vec4> left = render_sphere(alone, -0.5f);
  const std::vector<glm::vec4> right = render_sphere(alone, 0.5f);
  ASSERT_FALSE(std::memcmp(left.data(), right.data(), left.size() * sizeof(glm::vec4)) == 0)
      << "the two scenes must differ for the comparison to mean anything";

  constexpr int kThreads = 4;
  std::vector<std::vector<glm::vec4>> results(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Renderer renderer({.threads = 2});
      for (int repeat = 0; repeat < 3; ++repeat)
        results[t] = render_sphere(renderer, t % 2 ? 0.5f : -0.5f);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t) {
    const std::vector<glm::vec4>& expected = t % 2 ? right : left;
    EXPECT_EQ(std::memcmp(results[t].data(), expected.data(), expected.size() * sizeof(glm::vec4)),
              0)
        << "thread " << t;
  }
}

TEST(Concurrency, OneRendererSharedByThreadsSerializesDraws) {
  Renderer shared({.threads = 2});
  Renderer alone({.threads = 1});
  const std::vector<glm::vec4> expected = render_sphere(alone, 0.25f);
  std::vector<std::vector<glm::vec4>> results(3);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t)
    threads.emplace_back([&, t] { results[t] = render_sphere(shared, 0.25f); });
  for (std::thread& thread : threads) thread.join();
  for (const auto& result : results)
    EXPECT_EQ(std::memcmp(result.data(), expected.data(), expected.size() * sizeof(glm::vec4)), 0);
}

// Renderer::clear splits the framebuffer into bands of rows over the threads: every pixel
// of every named attachment must get the value, and attachments not named keep theirs.
TEST(Concurrency, ClearOnThePoolCoversEveryPixelOfNamedAttachmentsOnly) {
  for (uint32_t threads : {1u, 3u}) {
    for (auto [width, height] : {std::pair{1u, 1u}, std::pair{7u, 5u}, std::pair{203u, 157u}}) {
      Renderer renderer({.threads = threads});
      Framebuffer framebuffer(width, height,
                              {.color_attachments = 2, .depth = true, .primitive_id = true});
      framebuffer.clear_depth(0.25f);
      renderer.clear(framebuffer, {.color = glm::vec4(0.5f, 1.0f, 2.0f, 4.0f), .primitive_id = 7u});
      for (uint32_t y = 0; y < height; ++y) {
        for (uint32_t x = 0; x < width; ++x) {
          ASSERT_EQ(framebuffer.color(x, y, 0), glm::vec4(0.5f, 1.0f, 2.0f, 4.0f)) << x << "," << y;
          ASSERT_EQ(framebuffer.color(x, y, 1), glm::vec4(0.5f, 1.0f, 2.0f, 4.0f)) << x << "," << y;
          ASSERT_EQ(framebuffer.primitive_id(x, y), 7u);
          ASSERT_EQ(framebuffer.depth(x, y), 0.25f) << "depth was not named and must be kept";
        }
      }
    }
  }
}

}  // namespace
}  // namespace shadelab
