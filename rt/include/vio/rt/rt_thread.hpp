#pragma once
// RtThread: a std::thread set up for real-time work, and process-wide memory locking.
//
// Every real-time request (name, CPU affinity, SCHED_FIFO priority, pre-faulted stack) is applied
// by the new thread to itself before the body runs, and each one's outcome, success or a precise
// reason for refusal, is recorded in an RtThreadReport. A refused request never stops the thread: it
// runs degraded (e.g. SCHED_OTHER, unpinned), and the caller decides whether to log, warn or abort.
// The constructor returns once the setup is done, so report() is complete when it returns.
//
//   vio::rt::RtThread imu({.name = "imu", .fifo_priority = 80, .cpu = 1, .prefault_stack_kib = 256},
//                         [&](vio::rt::StopToken stop) { while (!stop.stop_requested()) { ... } });
//   log(imu.report().to_string());
//
// Construction allocates (std::function, the shared state); the body itself need not.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

namespace vio::rt {

struct RtThreadConfig {
  std::string name;                    // pthread_setname_np; Linux keeps at most 15 characters
  int fifo_priority = 0;               // 1..99: SCHED_FIFO at that priority; 0: leave SCHED_OTHER
  int cpu = -1;                        // pin to this CPU index; -1: any CPU
  std::size_t prefault_stack_kib = 0;  // touch this much stack before the body runs; 0: none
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

  // True when no request failed (requests not made count as fine).
  bool all_ok() const noexcept {
    return !name_request.failed() && !affinity.failed() && !priority.failed() && !stack_prefault.failed();
  }
  // One line, e.g. "rt thread 'imu' (tid 4242): name ok; affinity cpu 1 ok; SCHED_FIFO 80 refused:
  // EPERM (...); stack 256 KiB pre-faulted".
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
  // `body` is callable as body(StopToken) or body().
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
  bool joinable() const noexcept { return thread_.joinable(); }
  void join();
  std::thread::native_handle_type native_handle() { return thread_.native_handle(); }

 private:
  struct State;
  void start(RtThreadConfig config, std::function<void(StopToken)> body);

  std::unique_ptr<State> state_;
  std::thread thread_;
};

// ---- process level -------------------------------------------------------------------------------

struct MemoryLockReport {
  bool ok = false;           // memory is locked now
  std::string detail;        // what happened, or why not
  std::uint64_t locked_kib = 0;  // VmLck from /proc/self/status after the call
};

// mlockall(MCL_CURRENT | MCL_FUTURE): keeps every present and future page resident, so a real-time
// thread never takes a major page fault. Never fatal: on refusal the report says why (RLIMIT_MEMLOCK,
// CAP_IPC_LOCK) and the process goes on unlocked. Note that sanitizer runtimes (ASan, TSan)
// intercept mlockall as a no-op; the report detects that (success but VmLck 0) and says so.
MemoryLockReport lock_process_memory();
// munlockall(); for tests and orderly shutdown.
void unlock_process_memory() noexcept;

}  // namespace vio::rt
