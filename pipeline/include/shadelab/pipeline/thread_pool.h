// The threads a Renderer runs on: a oneTBB task arena of a fixed size. With one thread
// everything runs on the calling thread, in order, which is what a debugger wants.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace shadelab {

class ThreadPool {
 public:
  // threads == 0: one per hardware thread.
  explicit ThreadPool(uint32_t threads);

  uint32_t threads() const { return threads_; }

  // Calls body(i) for every i in [0, count), each exactly once, in any order and on any
  // thread of the pool. Exceptions propagate to the caller.
  template <class Body>
  void for_each_index(size_t count, Body&& body) {
    if (threads_ == 1 || count <= 1) {
      for (size_t i = 0; i < count; ++i) body(i);
      return;
    }
    arena_->execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, count, 1),
          [&](const tbb::blocked_range<size_t>& range) {
            for (size_t i = range.begin(); i != range.end(); ++i) body(i);
          },
          tbb::simple_partitioner());
    });
  }

 private:
  uint32_t threads_;
  // oneTBB caps its workers at the hardware threads; a pool asked for more (to test
  // determinism under oversubscription, say) raises the cap while it lives. TBB applies
  // the smallest cap among live controls, so two such pools share the smaller one.
  std::unique_ptr<tbb::global_control> worker_cap_;
  std::unique_ptr<tbb::task_arena> arena_;
};

}  // namespace shadelab
