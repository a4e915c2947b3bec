#include "vio/rt/rt_thread.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string_view>

namespace vio::rt {
namespace {

constexpr std::size_t kMaxThreadNameLen = 15;       // Linux: 16 bytes including the terminating NUL
constexpr std::size_t kStackSafetyMarginKib = 32;  // left untouched below a pre-fault, for the body

std::string errno_text(int err) {
  const char* name = nullptr;
  switch (err) {
    case EPERM: name = "EPERM"; break;
    case EINVAL: name = "EINVAL"; break;
    case ENOMEM: name = "ENOMEM"; break;
    case ESRCH: name = "ESRCH"; break;
    case EAGAIN: name = "EAGAIN"; break;
    case ERANGE: name = "ERANGE"; break;
    case EFAULT: name = "EFAULT"; break;
    case ENOSYS: name = "ENOSYS"; break;
    default: break;
  }
  std::string s = name != nullptr ? std::string(name) : "errno " + std::to_string(err);
  s += " (";
  s += std::strerror(err);
  s += ")";
  return s;
}

std::string rlimit_text(rlim_t v) { return v == RLIM_INFINITY ? std::string("unlimited") : std::to_string(v); }

// "0-3,6" for a CPU set.
std::string cpu_set_text(const cpu_set_t& set) {
  std::string out;
  int first = -1;
  for (int c = 0; c <= CPU_SETSIZE; ++c) {
    const bool in = c < CPU_SETSIZE && CPU_ISSET(c, &set);
    if (in && first < 0) first = c;
    if (!in && first >= 0) {
      if (!out.empty()) out += ',';
      out += std::to_string(first);
      if (c - 1 > first) {
        out += '-';
        out += std::to_string(c - 1);
      }
      first = -1;
    }
  }
  return out.empty() ? std::string("none") : out;
}

long current_tid() noexcept { return static_cast<long>(::syscall(SYS_gettid)); }

std::string current_thread_name() {
  char buf[32] = {};
  if (::pthread_getname_np(::pthread_self(), buf, sizeof buf) != 0) return {};
  return buf;
}

void apply_name(const std::string& requested, RequestOutcome& out) {
  if (requested.empty()) return;
  const std::string name = requested.substr(0, kMaxThreadNameLen);
  const int rc = ::pthread_setname_np(::pthread_self(), name.c_str());
  if (rc != 0) {
    out = {RequestOutcome::Status::kFailed, "name '" + name + "' refused: " + errno_text(rc)};
  } else if (name.size() != requested.size()) {
    out = {RequestOutcome::Status::kOk, "name '" + requested + "' truncated to '" + name + "' (15 chars max)"};
  } else {
    out = {RequestOutcome::Status::kOk, "name ok"};
  }
}

void apply_affinity(int cpu, RequestOutcome& out) {
  if (cpu == -1) return;
  const std::string what = "affinity cpu " + std::to_string(cpu);
  if (cpu < 0 || cpu >= CPU_SETSIZE) {
    out = {RequestOutcome::Status::kFailed,
           what + " refused: invalid CPU index (use 0.." + std::to_string(CPU_SETSIZE - 1) + ", or -1 for any)"};
    return;
  }
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof allowed, &allowed) == 0 && !CPU_ISSET(cpu, &allowed)) {
    out = {RequestOutcome::Status::kFailed, what + " refused: CPU " + std::to_string(cpu) +
                                                " is not in this thread's allowed set {" + cpu_set_text(allowed) +
                                                "} (absent, offline, or excluded by taskset/cpuset)"};
    return;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
  if (rc != 0) {
    out = {RequestOutcome::Status::kFailed, what + " refused: " + errno_text(rc)};
  } else {
    out = {RequestOutcome::Status::kOk, what + " ok"};
  }
}

void apply_priority(int prio, RequestOutcome& out) {
  if (prio == 0) return;
  const std::string what = "SCHED_FIFO priority " + std::to_string(prio);
  const int lo = ::sched_get_priority_min(SCHED_FIFO);
  const int hi = ::sched_get_priority_max(SCHED_FIFO);
  if (prio < lo || prio > hi) {
    out = {RequestOutcome::Status::kFailed, what + " refused: out of range " + std::to_string(lo) + ".." +
                                                std::to_string(hi) + " (0 means SCHED_OTHER)"};
    return;
  }
  sched_param param{};
  param.sched_priority = prio;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    out = {RequestOutcome::Status::kOk, what + " ok"};
    return;
  }
  std::string detail = what + " refused: " + errno_text(rc);
  if (rc == EPERM) {
    rlimit rl{};
    const std::string limit = ::getrlimit(RLIMIT_RTPRIO, &rl) == 0 ? rlimit_text(rl.rlim_cur) : "unknown";
    detail += "; needs CAP_SYS_NICE or an rtprio limit >= " + std::to_string(prio) + " (RLIMIT_RTPRIO here is " +
              limit + ": ulimit -r, limits.conf rtprio, systemd LimitRTPRIO=), or, under RT group scheduling, "
              "an RT runtime budget for this cgroup; running SCHED_OTHER";
  }
  out = {RequestOutcome::Status::kFailed, detail};
}

// Touches `bytes` of stack below the caller's frame, one write per page, so that those pages are
// mapped (and, after mlockall, locked) before the real-time body needs them.
[[gnu::noinline]] void touch_stack(std::size_t bytes) {
  auto* p = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page_l = ::sysconf(_SC_PAGESIZE);
  const std::size_t page = page_l > 0 ? static_cast<std::size_t>(page_l) : 4096U;
  for (std::size_t i = 0; i < bytes; i += page) p[i] = 0;
  p[bytes - 1] = 0;
}

void apply_stack_prefault(std::size_t kib, RequestOutcome& out) {
  if (kib == 0) return;
  const std::string what = "stack pre-fault of " + std::to_string(kib) + " KiB";
  pthread_attr_t attr;
  if (::pthread_getattr_np(::pthread_self(), &attr) == 0) {
    void* stack_lo = nullptr;
    std::size_t stack_size = 0;
    const int rc = ::pthread_attr_getstack(&attr, &stack_lo, &stack_size);
    ::pthread_attr_destroy(&attr);
    if (rc == 0) {
      const char here = 0;
      const auto sp = reinterpret_cast<std::uintptr_t>(&here);
      const auto lo = reinterpret_cast<std::uintptr_t>(stack_lo);
      const std::size_t free_kib = sp > lo ? (sp - lo) / 1024 : 0;
      if (kib + kStackSafetyMarginKib > free_kib) {
        out = {RequestOutcome::Status::kFailed,
               what + " refused: the thread's stack is " + std::to_string(stack_size / 1024) + " KiB with ~" +
                   std::to_string(free_kib) + " KiB free, and " + std::to_string(kStackSafetyMarginKib) +
                   " KiB must stay untouched (ulimit -s sets the default)"};
        return;
      }
    }
  }
  touch_stack(kib * 1024);
  out = {RequestOutcome::Status::kOk, what + " done"};
}

std::uint64_t proc_status_kib(std::string_view key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() && line[key.size()] == ':') {
      return std::strtoull(line.c_str() + key.size() + 1, nullptr, 10);
    }
  }
  return 0;
}

bool sanitizer_build() noexcept {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
  return true;
#else
  return false;
#endif
#else
  return false;
#endif
}

}  // namespace

std::string RtThreadReport::to_string() const {
  std::string s = "rt thread '" + name + "' (tid " + std::to_string(tid) + "):";
  bool any = false;
  for (const RequestOutcome* r : {&name_request, &affinity, &priority, &stack_prefault}) {
    if (!r->requested()) continue;
    s += any ? "; " : " ";
    s += r->detail;
    any = true;
  }
  if (!any) s += " no real-time requests";
  return s;
}

struct RtThread::State {
  std::atomic<bool> stop{false};
  RtThreadReport report;
  std::mutex mutex;
  std::condition_variable cv;
  bool setup_done = false;
};

RtThread::RtThread() noexcept = default;
RtThread::RtThread(RtThread&&) noexcept = default;

RtThread& RtThread::operator=(RtThread&& other) noexcept {
  if (this != &other) {
    request_stop();
    if (thread_.joinable()) thread_.join();
    state_ = std::move(other.state_);
    thread_ = std::move(other.thread_);
  }
  return *this;
}

RtThread::~RtThread() {
  request_stop();
  if (thread_.joinable()) thread_.join();
}

const RtThreadReport& RtThread::report() const noexcept {
  static const RtThreadReport kEmpty{};
  return state_ ? state_->report : kEmpty;
}

void RtThread::request_stop() noexcept {
  if (state_) state_->stop.store(true, std::memory_order_release);
}

bool RtThread::stop_requested() const noexcept {
  return state_ && state_->stop.load(std::memory_order_acquire);
}

StopToken RtThread::stop_token() const noexcept { return state_ ? StopToken(&state_->stop) : StopToken(); }

void RtThread::join() {
  if (thread_.joinable()) thread_.join();
}

void RtThread::start(RtThreadConfig config, std::function<void(StopToken)> body) {
  state_ = std::make_unique<State>();
  State* st = state_.get();
  thread_ = std::thread([st, cfg = std::move(config), fn = std::move(body)]() mutable {
    RtThreadReport r;
    r.tid = current_tid();
    // Order: pin first (so a SCHED_FIFO thread never spins on a CPU it is about to leave), then the
    // priority, then touch the stack on the final CPU.
    apply_name(cfg.name, r.name_request);
    apply_affinity(cfg.cpu, r.affinity);
    apply_priority(cfg.fifo_priority, r.priority);
    apply_stack_prefault(cfg.prefault_stack_kib, r.stack_prefault);
    r.name = current_thread_name();
    {
      std::lock_guard<std::mutex> lock(st->mutex);
      st->report = std::move(r);
      st->setup_done = true;
    }
    st->cv.notify_all();
    fn(StopToken(&st->stop));
  });
  std::unique_lock<std::mutex> lock(st->mutex);
  st->cv.wait(lock, [st] { return st->setup_done; });
}

MemoryLockReport lock_process_memory() {
  MemoryLockReport rep;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    rep.locked_kib = proc_status_kib("VmLck");
    if (rep.locked_kib > 0) {
      rep.ok = true;
      rep.detail = "mlockall(MCL_CURRENT|MCL_FUTURE) ok: " + std::to_string(rep.locked_kib) + " KiB locked";
    } else {
      rep.ok = false;
      rep.detail = sanitizer_build()
                       ? "mlockall reported success but nothing is locked (VmLck 0 kB): the sanitizer runtime of "
                         "this build intercepts mlockall as a no-op; running unlocked"
                       : "mlockall reported success but /proc/self/status shows VmLck 0 kB; running unlocked";
    }
    return rep;
  }
  const int err = errno;
  ::munlockall();  // never leave a half-applied MCL_FUTURE behind
  rlimit rl{};
  const bool have_rl = ::getrlimit(RLIMIT_MEMLOCK, &rl) == 0;
  const std::string limit =
      !have_rl ? std::string("unknown")
               : (rl.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(rl.rlim_cur / 1024) + " KiB");
  rep.detail = "mlockall(MCL_CURRENT|MCL_FUTURE) refused: " + errno_text(err);
  if (err == ENOMEM || err == EPERM) {
    rep.detail += "; RLIMIT_MEMLOCK is " + limit + " and the process maps " +
                  std::to_string(proc_status_kib("VmSize")) +
                  " KiB: raise the limit (ulimit -l, limits.conf memlock, systemd LimitMEMLOCK=) or grant "
                  "CAP_IPC_LOCK; running unlocked (page faults possible in real-time threads)";
  }
  return rep;
}

void unlock_process_memory() noexcept { ::munlockall(); }

}  // namespace vio::rt
