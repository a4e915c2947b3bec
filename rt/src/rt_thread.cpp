#include "vio/rt/rt_thread.hpp"

#include "error_text.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <system_error>

namespace vio::rt {
namespace {

using detail::errno_text;
using detail::rlimit_text;

constexpr std::size_t kMaxThreadNameLen = 15;       // Linux: 16 bytes including the terminating NUL
constexpr std::size_t kStackSafetyMarginKib = 32;  // left untouched below a pre-fault, for the body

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

}  // namespace

std::string RtThreadReport::to_string() const {
  std::string s = "rt thread '" + name + "' (tid " + std::to_string(tid) + "):";
  bool any = false;
  for (const RequestOutcome* r : {&name_request, &affinity, &priority, &stack_prefault, &stack_size}) {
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

RtThread::RtThread(RtThread&& other) noexcept
    : state_(std::move(other.state_)), thread_(other.thread_), joinable_(other.joinable_) {
  other.joinable_ = false;
}

RtThread& RtThread::operator=(RtThread&& other) noexcept {
  if (this != &other) {
    request_stop();
    join();
    state_ = std::move(other.state_);
    thread_ = other.thread_;
    joinable_ = other.joinable_;
    other.joinable_ = false;
  }
  return *this;
}

RtThread::~RtThread() {
  request_stop();
  join();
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
  if (!joinable_) return;
  ::pthread_join(thread_, nullptr);
  joinable_ = false;
}

// What the new thread receives; it owns it from pthread_create on.
struct RtThread::Launch {
  State* state = nullptr;
  RtThreadConfig config;
  std::function<void(StopToken)> body;
  RequestOutcome stack_size;  // decided by the creating thread
};

// Runs on the new thread. An exception escaping the body ends the process (std::terminate), as it
// does for a std::thread.
void* RtThread::thread_main(void* arg) noexcept {
  std::unique_ptr<Launch> launch(static_cast<Launch*>(arg));
  State* st = launch->state;
  const RtThreadConfig& cfg = launch->config;
  RtThreadReport r;
  r.tid = current_tid();
  // Order: pin first (so a SCHED_FIFO thread never spins on a CPU it is about to leave), then the
  // priority, then touch the stack on the final CPU.
  apply_name(cfg.name, r.name_request);
  apply_affinity(cfg.cpu, r.affinity);
  apply_priority(cfg.fifo_priority, r.priority);
  apply_stack_prefault(cfg.prefault_stack_kib, r.stack_prefault);
  r.stack_size = std::move(launch->stack_size);
  r.name = current_thread_name();
  {
    std::lock_guard<std::mutex> lock(st->mutex);
    st->report = std::move(r);
    st->setup_done = true;
  }
  st->cv.notify_all();
  std::function<void(StopToken)> body = std::move(launch->body);
  launch.reset();  // nothing of the set-up stays allocated while the body runs
  body(StopToken(&st->stop));
  return nullptr;
}

void RtThread::start(RtThreadConfig config, std::function<void(StopToken)> body) {
  state_ = std::make_unique<State>();
  State* st = state_.get();
  auto launch = std::make_unique<Launch>();
  launch->state = st;
  launch->body = std::move(body);

  pthread_attr_t attr;
  if (const int rc = ::pthread_attr_init(&attr); rc != 0) {
    throw std::system_error(rc, std::generic_category(), "RtThread: pthread_attr_init");
  }
  if (config.stack_kib > 0) {
    const std::string what = "stack " + std::to_string(config.stack_kib) + " KiB";
    const long page_l = ::sysconf(_SC_PAGESIZE);
    const std::size_t page = page_l > 0 ? static_cast<std::size_t>(page_l) : 4096U;
    const std::size_t bytes = (config.stack_kib * 1024 + page - 1) / page * page;
    const std::size_t min_bytes = static_cast<std::size_t>(PTHREAD_STACK_MIN);
    const int rc = bytes < min_bytes ? EINVAL : ::pthread_attr_setstacksize(&attr, bytes);
    if (rc != 0) {
      launch->stack_size = {RequestOutcome::Status::kFailed,
                            what + " refused: " + errno_text(rc) + "; the minimum is " +
                                std::to_string((min_bytes + 1023) / 1024) + " KiB; running on the default stack"};
    } else {
      launch->stack_size = {RequestOutcome::Status::kOk, what + " ok"};
    }
  }
  launch->config = std::move(config);
  Launch* raw = launch.get();
  int rc = ::pthread_create(&thread_, &attr, &RtThread::thread_main, raw);
  ::pthread_attr_destroy(&attr);
  if (rc != 0) {
    state_.reset();
    throw std::system_error(rc, std::generic_category(), "RtThread: pthread_create");
  }
  launch.release();  // the thread owns it now
  joinable_ = true;
  std::unique_lock<std::mutex> lock(st->mutex);
  st->cv.wait(lock, [st] { return st->setup_done; });
}

}  // namespace vio::rt
