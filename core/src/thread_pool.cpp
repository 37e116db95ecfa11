#include "thread_pool.h"

#include <algorithm>

namespace shadelab {

ThreadPool::ThreadPool(uint32_t threads)
    : threads_(threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency())),
      shares_(std::make_unique<Share[]>(threads_)) {
  workers_.reserve(threads_ - 1);
  for (uint32_t i = 1; i < threads_; ++i) workers_.emplace_back([this, i] { worker_main(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  loop_started_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

void ThreadPool::run(size_t count, Invoke invoke, void* context) {
  std::lock_guard serialize(loop_mutex_);
  {
    std::lock_guard lock(mutex_);
    invoke_ = invoke;
    context_ = context;
    // Thread t's share starts at t * (count / threads) + min(t, count % threads): the first
    // count % threads shares hold one index more (and nothing can overflow).
    const size_t size = count / threads_, larger = count % threads_;
    size_t begin = 0;
    for (uint32_t thread = 0; thread < threads_; ++thread) {
      shares_[thread].next.store(begin, std::memory_order_relaxed);
      begin += size + (thread < larger ? 1 : 0);
      shares_[thread].end = begin;
    }
    failed_.store(false, std::memory_order_relaxed);
    error_ = nullptr;
    busy_workers_ = uint32_t(workers_.size());
    ++generation_;
  }
  loop_started_.notify_all();
  {
    const PipelineFloatMode mode;
    work(0);
  }
  std::unique_lock lock(mutex_);
  // Every worker joins every loop before it is over, so none can still be reading this
  // loop's state when the next one is set up.
  loop_finished_.wait(lock, [this] { return busy_workers_ == 0; });
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::work(uint32_t thread) {
  // Its own share first, then the others' in turn.
  for (uint32_t k = 0; k < threads_; ++k) {
    Share& share = shares_[(thread + k) % threads_];
    for (;;) {
      if (failed_.load(std::memory_order_relaxed)) return;
      const size_t i = share.next.fetch_add(1, std::memory_order_relaxed);
      if (i >= share.end) break;
      try {
        invoke_(context_, i, thread);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::current_exception();
        failed_.store(true, std::memory_order_relaxed);
      }
    }
  }
}

void ThreadPool::worker_main(uint32_t thread) {
  uint64_t joined = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      loop_started_.wait(lock, [&] { return stopping_ || generation_ != joined; });
      if (stopping_) return;
      joined = generation_;
    }
    {
      // Set for every loop, as on the calling thread: a body may have changed it.
      const PipelineFloatMode mode;
      work(thread);
    }
    {
      std::lock_guard lock(mutex_);
      --busy_workers_;
    }
    loop_finished_.notify_one();
  }
}

}  // namespace shadelab
