// The threads a Renderer runs on: threads - 1 workers plus the calling thread, which takes
// part in every parallel loop. With one thread everything runs on the calling thread, in
// order, which is what a debugger wants.
//
// Built on std::thread, std::mutex and std::condition_variable rather than oneTBB: Debian's
// libtbb is not built with ThreadSanitizer, so TSan cannot see the synchronization inside
// it and reports TBB's own task hand-offs as races, which would make the TSan stage
// meaningless. Every synchronization here goes through pthreads, which TSan intercepts.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#include "float_mode.h"

namespace shadelab {

class ThreadPool {
 public:
  // threads == 0: one per hardware thread.
  explicit ThreadPool(uint32_t threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  uint32_t threads() const { return threads_; }

  // Calls body(i) for every i in [0, count), each exactly once, in any order and on any
  // thread of the pool. Each thread takes the indices of its own contiguous share first,
  // one at a time, then helps with what is left of the others' shares, so uneven work
  // balances. The shares are the same in every loop of the same count: in a frame loop a
  // thread keeps touching the same vertices, primitives and tiles, which then stay in its
  // own caches. Handing out indices from one shared counter moved them between caches
  // every frame, which made a 2-thread vertex stage slower where two CPUs share no
  // last-level cache (docs/performance.md, "Thread shares").
  // A body that takes (i, thread) is also told which thread runs it, 0 to threads() - 1
  // (0 is the calling thread), so it can write to that thread's own storage.
  // Every call runs in the pipeline's floating-point mode (PipelineFloatMode,
  // float_mode.h: denormals flushed, as llvmpipe's threads compute), on every
  // thread; the calling thread's own mode is back on return.
  // Returns when all calls have returned. If a call throws, the remaining indices are
  // skipped and the first exception is rethrown here; the pool stays usable.
  template <class Body>
  void for_each_index(size_t count, Body&& body) {
    using BodyType = std::remove_reference_t<Body>;
    constexpr bool kWantsThread = std::is_invocable_v<BodyType&, size_t, uint32_t>;
    if (threads_ == 1 || count <= 1) {
      const PipelineFloatMode mode;
      for (size_t i = 0; i < count; ++i) {
        if constexpr (kWantsThread)
          body(i, 0u);
        else
          body(i);
      }
      return;
    }
    run(
        count,
        [](void* context, size_t i, uint32_t thread) {
          if constexpr (kWantsThread)
            (*static_cast<BodyType*>(context))(i, thread);
          else
            (*static_cast<BodyType*>(context))(i);
        },
        const_cast<void*>(static_cast<const void*>(&body)));
  }

 private:
  using Invoke = void (*)(void* context, size_t index, uint32_t thread);

  void run(size_t count, Invoke invoke, void* context);
  void work(uint32_t thread);  // takes indices of the current loop until none is left
  void worker_main(uint32_t thread);

  // One thread's share of the current loop: the indices [next, end) not yet taken. Every
  // thread takes indices through `next`, so each is taken once; a line of its own, so that
  // a thread taking from its share does not slow down the others'.
  struct alignas(64) Share {
    std::atomic<size_t> next{0};
    size_t end = 0;
  };

  uint32_t threads_;
  std::vector<std::thread> workers_;

  std::mutex mutex_;
  std::condition_variable loop_started_;
  std::condition_variable loop_finished_;
  uint64_t generation_ = 0;  // which loop the workers should join; guarded by mutex_
  uint32_t busy_workers_ = 0;
  bool stopping_ = false;
  std::exception_ptr error_;

  // The current loop. Written under mutex_ before the loop starts, read by its threads.
  Invoke invoke_ = nullptr;
  void* context_ = nullptr;
  std::unique_ptr<Share[]> shares_;  // threads_ of them
  std::atomic<bool> failed_{false};
  // Serializes for_each_index calls from different threads on one pool.
  std::mutex loop_mutex_;
};

}  // namespace shadelab
