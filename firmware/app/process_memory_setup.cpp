#include "process_memory_setup.hpp"

#include <opencv2/core/utility.hpp>

namespace vio::firmware {

std::vector<std::string> prepare_process_memory() {
  std::vector<std::string> warnings;
  if (std::string err = rt::set_default_thread_stack_kib(kDefaultThreadStackKib); !err.empty()) {
    warnings.push_back(std::move(err));
  }
  if (std::string err = rt::set_malloc_arena_max(1); !err.empty()) warnings.push_back(std::move(err));
  // 1, not 0: both make parallel_for_ run the body on the calling thread and start no worker (checked
  // on OpenCV 4.6 with TBB: the process keeps one thread), but with 0 getNumThreads() still reports
  // TBB's default concurrency.
  cv::setNumThreads(1);
  return warnings;
}

rt::MemoryLockReport lock_firmware_memory() {
  // Image file coding: cv::imread in the replay loader, cv::imencode in the recorder's writer; both
  // run on non-real-time threads.
  return rt::lock_process_memory({.on_fault_objects = {"libopencv_imgcodecs"}});
}

}  // namespace vio::firmware
