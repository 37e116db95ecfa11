#include "shadelab/pipeline/thread_pool.h"

#include <algorithm>
#include <thread>

#include <tbb/info.h>

namespace shadelab {

ThreadPool::ThreadPool(uint32_t threads) {
  threads_ = threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  if (threads_ > 1) {
    if (int(threads_) > tbb::info::default_concurrency())
      worker_cap_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                        threads_);
    arena_ = std::make_unique<tbb::task_arena>(int(threads_));
  }
}

}  // namespace shadelab
