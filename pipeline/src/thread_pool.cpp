#include "shadelab/pipeline/thread_pool.h"

#include <thread>

namespace shadelab {

ThreadPool::ThreadPool(uint32_t threads) {
  threads_ = threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  if (threads_ > 1) arena_ = std::make_unique<tbb::task_arena>(int(threads_));
}

}  // namespace shadelab
