#pragma once
// RtThread: a thread set up for real-time work (process-wide memory locking: process_memory.hpp).
//
// The stack size is set when the thread is created (pthread_attr_setstacksize); every other
// real-time request (name, CPU affinity, SCHED_FIFO priority, pre-faulted stack) is applied by the
// new thread to itself before the body runs, and each one's outcome, success or a precise
// reason for refusal, is recorded in an RtThreadReport. A refused request never stops the thread: it
// runs degraded (e.g. SCHED_OTHER, unpinned), and the caller decides whether to log, warn or abort.
// The constructor returns once the setup is done, so report() is complete when it returns.
//
//   vio::rt::RtThread imu({.name = "imu", .fifo_priority = 80, .cpu = 1, .prefault_stack_kib = 64,
//                          .stack_kib = 256},
//                         [&](vio::rt::StopToken stop) { while (!stop.stop_requested()) { ... } });
//   log(imu.report().to_string());
//
// Construction allocates (std::function, the shared state); the body itself need not.
#include <pthread.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

// lock_process_memory() lived here first; kept visible for the callers that include this header.
#include "vio/rt/process_memory.hpp"

namespace vio::rt {

struct RtThreadConfig {
  std::string name;                    // pthread_setname_np; Linux keeps at most 15 characters
  int fifo_priority = 0;               // 1..99: SCHED_FIFO at that priority; 0: leave SCHED_OTHER
  int cpu = -1;                        // pin to this CPU index; -1: any CPU
  std::size_t prefault_stack_kib = 0;  // touch this much stack before the body runs; 0: none
  // Size of the thread's stack. Under mlockall(MCL_FUTURE) the whole stack is resident and locked
  // from the start, so a real-time thread asks for what it uses (plus headroom), not glibc's
  // default of RLIMIT_STACK (8 MiB). 0: the process default (ulimit -s, or what
  // set_default_thread_stack_kib() set). Rounded up to whole pages; at least PTHREAD_STACK_MIN.
  std::size_t stack_kib = 0;
};

// Outcome of one request.
struct RequestOutcome {
  enum class Status { kNotRequested, kOk, kFailed };
  Status status = Status::kNotRequested;
  std::string detail;  // what was done, or why it was refused

  bool requested() const noexcept { return status != Status::kNotRequested; }
  bool ok() const noexcept { return status == Status::kOk; }
  bool failed() const noexcept { return status == Status::kFailed; }
};

struct RtThreadReport {
  std::string name;  // as set on the thread (possibly truncated)
  long tid = 0;      // kernel thread id (gettid), for ps/chrt/taskset
  RequestOutcome name_request;
  RequestOutcome affinity;
  RequestOutcome priority;
  RequestOutcome stack_prefault;
  RequestOutcome stack_size;

  // True when no request failed (requests not made count as fine).
  bool all_ok() const noexcept {
    return !name_request.failed() && !affinity.failed() && !priority.failed() && !stack_prefault.failed() &&
           !stack_size.failed();
  }
  // One line, e.g. "rt thread 'imu' (tid 4242): name ok; affinity cpu 1 ok; SCHED_FIFO 80 refused:
  // EPERM (...); stack pre-fault of 64 KiB done; stack 256 KiB ok".
  std::string to_string() const;
};

// What the body polls to learn that request_stop() was called.
class StopToken {
 public:
  StopToken() noexcept = default;
  explicit StopToken(const std::atomic<bool>* flag) noexcept : flag_(flag) {}
  bool stop_requested() const noexcept { return flag_ != nullptr && flag_->load(std::memory_order_acquire); }

 private:
  const std::atomic<bool>* flag_ = nullptr;
};

class RtThread {
 public:
  RtThread() noexcept;  // no thread
  // `body` is callable as body(StopToken) or body(). Throws std::system_error when no thread can
  // be created (as std::thread does).
  template <class F>
  RtThread(RtThreadConfig config, F&& body) : RtThread() {
    if constexpr (std::is_invocable_v<F&, StopToken>) {
      start(std::move(config), std::function<void(StopToken)>(std::forward<F>(body)));
    } else {
      static_assert(std::is_invocable_v<F&>, "RtThread body must be callable as f(StopToken) or f()");
      start(std::move(config), [b = std::forward<F>(body)](StopToken) mutable { b(); });
    }
  }
  RtThread(RtThread&&) noexcept;
  RtThread& operator=(RtThread&&) noexcept;  // stops and joins the thread it replaces
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;
  ~RtThread();  // request_stop() + join()

  const RtThreadReport& report() const noexcept;
  void request_stop() noexcept;
  bool stop_requested() const noexcept;
  StopToken stop_token() const noexcept;
  bool joinable() const noexcept { return joinable_; }
  void join();
  pthread_t native_handle() const noexcept { return thread_; }

 private:
  struct State;
  struct Launch;
  void start(RtThreadConfig config, std::function<void(StopToken)> body);
  static void* thread_main(void* launch) noexcept;

  std::unique_ptr<State> state_;
  // A pthread rather than a std::thread: std::thread cannot be given a stack size.
  pthread_t thread_{};
  bool joinable_ = false;
};

}  // namespace vio::rt
