#include "vio/rt/rt_thread.hpp"

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rt_test_support.hpp"

namespace {

using vio::rt::RtThread;
using vio::rt::RtThreadConfig;
using vio::rt::StopToken;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// Per-thread capabilities (Linux keeps them per task; threads created afterwards inherit them).
bool thread_has_effective_cap(int cap) {
  __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2] = {};
  if (::syscall(SYS_capget, &hdr, data) != 0) return false;
  return (data[cap / 32].effective & (1U << (cap % 32))) != 0;
}

bool drop_effective_cap_on_this_thread(int cap) {
  __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2] = {};
  if (::syscall(SYS_capget, &hdr, data) != 0) return false;
  data[cap / 32].effective &= ~(1U << (cap % 32));
  return ::syscall(SYS_capset, &hdr, data) == 0;
}

rlim_t rtprio_limit() {
  rlimit rl{};
  ::getrlimit(RLIMIT_RTPRIO, &rl);
  return rl.rlim_cur;
}

struct Observed {
  std::atomic<bool> ran{false};
  int policy = -1;
  int priority = -1;
  int cpu = -1;
  std::string name;
};

// A body that records what the thread actually got, then returns.
auto observe(Observed& o) {
  return [&o] {
    sched_param sp{};
    ::pthread_getschedparam(::pthread_self(), &o.policy, &sp);
    o.priority = sp.sched_priority;
    o.cpu = ::sched_getcpu();
    char buf[32] = {};
    ::pthread_getname_np(::pthread_self(), buf, sizeof buf);
    o.name = buf;
    o.ran.store(true);
  };
}

TEST(RtThread, PlainThreadRunsAndStops) {
  std::atomic<int> loops{0};
  RtThread t({}, [&](StopToken stop) {
    while (!stop.stop_requested()) {
      loops.fetch_add(1);
      std::this_thread::yield();
    }
  });
  EXPECT_TRUE(t.joinable());
  EXPECT_TRUE(t.report().all_ok());
  EXPECT_FALSE(t.report().priority.requested());
  EXPECT_GT(t.report().tid, 0);
  EXPECT_TRUE(contains(t.report().to_string(), "no real-time requests"));
  while (loops.load() == 0) std::this_thread::yield();
  EXPECT_FALSE(t.stop_requested());
  t.request_stop();
  EXPECT_TRUE(t.stop_requested());
  t.join();
  EXPECT_FALSE(t.joinable());
}

TEST(RtThread, DestructorStopsAndJoins) {
  std::atomic<bool> exited{false};
  {
    RtThread t({.name = "dtor"}, [&](StopToken stop) {
      while (!stop.stop_requested()) std::this_thread::yield();
      exited.store(true);
    });
  }
  EXPECT_TRUE(exited.load());
}

TEST(RtThread, MoveTransfersTheThread) {
  std::atomic<bool> exited{false};
  RtThread a({.name = "mover"}, [&](StopToken stop) {
    while (!stop.stop_requested()) std::this_thread::yield();
    exited.store(true);
  });
  RtThread b(std::move(a));
  EXPECT_FALSE(a.joinable());  // NOLINT(bugprone-use-after-move): moved-from state is specified
  EXPECT_TRUE(b.joinable());
  EXPECT_EQ(b.report().name, "mover");
  b.request_stop();
  b.join();
  EXPECT_TRUE(exited.load());
}

TEST(RtThread, NameIsSetAndLongNamesAreTruncated) {
  Observed o;
  {
    RtThread t({.name = "vio-imu"}, observe(o));
    t.join();
    EXPECT_TRUE(t.report().name_request.ok());
    EXPECT_EQ(t.report().name, "vio-imu");
  }
  EXPECT_EQ(o.name, "vio-imu");

  Observed o2;
  RtThread t2({.name = "a-very-long-thread-name"}, observe(o2));
  t2.join();
  EXPECT_TRUE(t2.report().name_request.ok());
  EXPECT_EQ(t2.report().name, "a-very-long-thr");
  EXPECT_EQ(o2.name, "a-very-long-thr");
  EXPECT_TRUE(contains(t2.report().name_request.detail, "truncated"));
}

TEST(RtThread, PinsToAnAllowedCpu) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(::sched_getaffinity(0, sizeof allowed, &allowed), 0);
  int cpu = 0;
  while (!CPU_ISSET(cpu, &allowed)) ++cpu;
  Observed o;
  RtThread t({.name = "pinned", .cpu = cpu}, observe(o));
  t.join();
  EXPECT_TRUE(t.report().affinity.ok()) << t.report().affinity.detail;
  EXPECT_EQ(o.cpu, cpu);
}

TEST(RtThread, InvalidCpuIsReportedAndTheThreadStillRuns) {
  Observed o;
  RtThread t({.name = "badcpu", .cpu = 100'000}, observe(o));
  t.join();
  EXPECT_TRUE(o.ran.load());
  EXPECT_TRUE(t.report().affinity.failed());
  EXPECT_FALSE(t.report().all_ok());
  EXPECT_TRUE(contains(t.report().affinity.detail, "invalid CPU index")) << t.report().affinity.detail;

  Observed o2;
  RtThread t2({.name = "absentcpu", .cpu = CPU_SETSIZE - 1}, observe(o2));
  t2.join();
  EXPECT_TRUE(o2.ran.load());
  EXPECT_TRUE(t2.report().affinity.failed());
  EXPECT_TRUE(contains(t2.report().affinity.detail, "not in this thread's allowed set"))
      << t2.report().affinity.detail;
  EXPECT_TRUE(contains(t2.report().to_string(), "affinity cpu 1023 refused")) << t2.report().to_string();
}

// The success path where the process may use SCHED_FIFO (root with CAP_SYS_NICE, as here, or an
// rtprio limit); otherwise the refusal must explain itself.
TEST(RtThread, FifoPriorityAppliedWhenAllowed) {
  Observed o;
  RtThread t({.name = "fifo", .fifo_priority = 10}, observe(o));
  t.join();
  EXPECT_TRUE(o.ran.load());
  const bool root_like = thread_has_effective_cap(CAP_SYS_NICE);
  std::printf("%s\n", t.report().to_string().c_str());
  if (t.report().priority.ok()) {
    EXPECT_EQ(o.policy, SCHED_FIFO);
    EXPECT_EQ(o.priority, 10);
    EXPECT_TRUE(t.report().all_ok()) << t.report().to_string();
  } else {
    // Without CAP_SYS_NICE and an rtprio limit (or, even for root, under RT group scheduling with no
    // budget) the refusal must explain itself and the thread must still have run, as SCHED_OTHER.
    EXPECT_FALSE(root_like && !contains(t.report().priority.detail, "EPERM")) << t.report().priority.detail;
    EXPECT_TRUE(contains(t.report().priority.detail, "SCHED_FIFO priority 10 refused")) << t.report().priority.detail;
    EXPECT_EQ(o.policy, SCHED_OTHER);
  }
  if (root_like) {
    // This machine (root with CAP_SYS_NICE) is expected to allow it.
    EXPECT_TRUE(t.report().priority.ok()) << t.report().priority.detail;
  }
}

TEST(RtThread, OutOfRangePriorityIsReportedAndTheThreadRunsSchedOther) {
  Observed o;
  RtThread t({.name = "prio150", .fifo_priority = 150}, observe(o));
  t.join();
  EXPECT_TRUE(o.ran.load());
  EXPECT_TRUE(t.report().priority.failed());
  EXPECT_TRUE(contains(t.report().priority.detail, "out of range 1..99")) << t.report().priority.detail;
  EXPECT_EQ(o.policy, SCHED_OTHER);
}

// Drop CAP_SYS_NICE on a helper thread (capabilities are per thread on Linux and inherited by the
// threads it creates), so the request is refused with EPERM even when the test runs as root.
TEST(RtThread, RefusedPriorityExplainsEpermAndRunsDegraded) {
  if (rtprio_limit() == RLIM_INFINITY || rtprio_limit() >= 10) {
    GTEST_SKIP() << "RLIMIT_RTPRIO allows priority 10 without CAP_SYS_NICE";
  }
  Observed o;
  bool dropped = false;
  std::string detail;
  std::string line;
  bool failed = false;
  std::thread helper([&] {
    dropped = drop_effective_cap_on_this_thread(CAP_SYS_NICE) && !thread_has_effective_cap(CAP_SYS_NICE);
    RtThread t({.name = "noperm", .fifo_priority = 10}, observe(o));
    t.join();
    failed = t.report().priority.failed();
    detail = t.report().priority.detail;
    line = t.report().to_string();
  });
  helper.join();
  ASSERT_TRUE(dropped);
  EXPECT_TRUE(o.ran.load());
  EXPECT_TRUE(failed);
  EXPECT_TRUE(contains(detail, "SCHED_FIFO priority 10 refused: EPERM")) << detail;
  EXPECT_TRUE(contains(detail, "CAP_SYS_NICE")) << detail;
  EXPECT_TRUE(contains(detail, "RLIMIT_RTPRIO here is 0")) << detail;
  EXPECT_TRUE(contains(line, "rt thread 'noperm'")) << line;
  EXPECT_EQ(o.policy, SCHED_OTHER);
}

TEST(RtThread, StackPrefault) {
  Observed o;
  RtThread t({.name = "stack", .prefault_stack_kib = 512}, observe(o));
  t.join();
  EXPECT_TRUE(o.ran.load());
  EXPECT_TRUE(t.report().stack_prefault.ok()) << t.report().stack_prefault.detail;

  Observed o2;
  RtThread t2({.name = "hugestack", .prefault_stack_kib = 1024 * 1024}, observe(o2));  // 1 GiB
  t2.join();
  EXPECT_TRUE(o2.ran.load());
  EXPECT_TRUE(t2.report().stack_prefault.failed());
  EXPECT_TRUE(contains(t2.report().stack_prefault.detail, "stack")) << t2.report().stack_prefault.detail;
}

TEST(RtThread, AllRequestsTogether) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(::sched_getaffinity(0, sizeof allowed, &allowed), 0);
  int cpu = 0;
  while (!CPU_ISSET(cpu, &allowed)) ++cpu;
  Observed o;
  RtThread t({.name = "all", .fifo_priority = 5, .cpu = cpu, .prefault_stack_kib = 128}, [&] { observe(o)(); });
  t.join();
  const std::string line = t.report().to_string();
  EXPECT_TRUE(contains(line, "rt thread 'all' (tid ")) << line;
  EXPECT_TRUE(contains(line, "name ok")) << line;
  EXPECT_TRUE(contains(line, "affinity cpu " + std::to_string(cpu))) << line;
  EXPECT_TRUE(contains(line, "SCHED_FIFO priority 5")) << line;
  EXPECT_TRUE(contains(line, "stack pre-fault of 128 KiB")) << line;
  std::printf("%s\n", line.c_str());
}

TEST(MemoryLock, LockProcessMemoryReportsOutcome) {
  const vio::rt::MemoryLockReport rep = vio::rt::lock_process_memory();
  std::printf("%s\n", rep.detail.c_str());
  EXPECT_FALSE(rep.detail.empty());
  if (vio::rt::test::kTsan || vio::rt::test::kAsan) {
    // The sanitizer runtimes turn mlockall into a no-op that reports success.
    EXPECT_FALSE(rep.ok);
    EXPECT_TRUE(contains(rep.detail, "sanitizer")) << rep.detail;
  } else if (thread_has_effective_cap(CAP_IPC_LOCK)) {
    EXPECT_TRUE(rep.ok) << rep.detail;
    EXPECT_GT(rep.locked_kib, 0U);
  } else {
    EXPECT_TRUE(rep.ok || contains(rep.detail, "RLIMIT_MEMLOCK")) << rep.detail;
  }
  vio::rt::unlock_process_memory();
}

// In a child process: no CAP_IPC_LOCK and a 64 KiB RLIMIT_MEMLOCK, so mlockall must be refused
// with a reason naming the limit, and the process carries on.
TEST(MemoryLock, RefusalNamesTheLimit) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    drop_effective_cap_on_this_thread(CAP_IPC_LOCK);
    rlimit rl{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_MEMLOCK, &rl);
    const auto rep = vio::rt::lock_process_memory();
    const std::string msg = (rep.ok ? "1" : "0") + rep.detail;
    [[maybe_unused]] const auto n = ::write(fds[1], msg.data(), msg.size());
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string msg;
  char buf[512];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    msg.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_FALSE(msg.empty());
  const bool ok = msg[0] == '1';
  const std::string detail = msg.substr(1);
  std::printf("%s\n", detail.c_str());
  EXPECT_FALSE(ok);
  if (vio::rt::test::kTsan || vio::rt::test::kAsan) {
    EXPECT_TRUE(contains(detail, "sanitizer")) << detail;
  } else {
    EXPECT_TRUE(contains(detail, "refused: ENOMEM")) << detail;
    EXPECT_TRUE(contains(detail, "RLIMIT_MEMLOCK is 64 KiB")) << detail;
    EXPECT_TRUE(contains(detail, "CAP_IPC_LOCK")) << detail;
  }
}

// The stack size the calling thread got, in KiB (pthread_getattr_np).
std::size_t own_stack_kib() {
  pthread_attr_t attr;
  if (::pthread_getattr_np(::pthread_self(), &attr) != 0) return 0;
  void* lo = nullptr;
  std::size_t size = 0;
  ::pthread_attr_getstack(&attr, &lo, &size);
  ::pthread_attr_destroy(&attr);
  return size / 1024;
}

TEST(RtThread, StackSizeIsApplied) {
  std::atomic<std::size_t> got{0};
  RtThread t({.name = "sized", .prefault_stack_kib = 64, .stack_kib = 300}, [&] { got = own_stack_kib(); });
  t.join();
  EXPECT_TRUE(t.report().stack_size.ok()) << t.report().stack_size.detail;
  EXPECT_TRUE(t.report().stack_prefault.ok()) << t.report().stack_prefault.detail;
  // 300 KiB rounded up to whole pages; glibc may add its guard page. ThreadSanitizer's
  // pthread_create enlarges every stack for its own per-thread state (899 KiB seen here).
  EXPECT_GE(got.load(), 300U);
#if !defined(__SANITIZE_THREAD__)
  EXPECT_LE(got.load(), 300U + 64U);
#endif
  EXPECT_TRUE(contains(t.report().to_string(), "stack 300 KiB ok")) << t.report().to_string();
}

TEST(RtThread, TooSmallStackIsReportedAndTheThreadRunsOnTheDefault) {
  std::atomic<bool> ran{false};
  std::atomic<std::size_t> got{0};
  RtThread t({.name = "tiny", .stack_kib = 1}, [&] {
    got = own_stack_kib();
    ran = true;
  });
  t.join();
  EXPECT_TRUE(ran.load());
  EXPECT_TRUE(t.report().stack_size.failed());
  EXPECT_FALSE(t.report().all_ok());
  EXPECT_TRUE(contains(t.report().stack_size.detail, "minimum")) << t.report().stack_size.detail;
  EXPECT_EQ(got.load(), vio::rt::default_thread_stack_kib());
}

TEST(RtThread, PrefaultLargerThanTheStackIsRefused) {
  RtThread t({.name = "small", .prefault_stack_kib = 512, .stack_kib = 256}, [] {});
  t.join();
  EXPECT_TRUE(t.report().stack_size.ok());
  EXPECT_TRUE(t.report().stack_prefault.failed()) << t.report().stack_prefault.detail;
}

TEST(ProcessMemory, DefaultThreadStackAppliesToStdThread) {
#if defined(__SANITIZE_THREAD__)
  EXPECT_NE(vio::rt::set_default_thread_stack_kib(384), "") << "a TSan build must refuse (its pthread_create would fail)";
  GTEST_SKIP() << "ThreadSanitizer's pthread_create refuses threads under a changed default stack size";
#endif
  const std::size_t before = vio::rt::default_thread_stack_kib();
  ASSERT_GT(before, 0U);
  ASSERT_EQ(vio::rt::set_default_thread_stack_kib(384), "");
  EXPECT_EQ(vio::rt::default_thread_stack_kib(), 384U);
  std::size_t got = 0;
  std::thread([&] { got = own_stack_kib(); }).join();
  EXPECT_GE(got, 384U);
  EXPECT_LE(got, 384U + 64U);
  // RtThread without a size takes the default too.
  std::atomic<std::size_t> rt_got{0};
  RtThread t({.name = "dflt"}, [&] { rt_got = own_stack_kib(); });
  t.join();
  EXPECT_FALSE(t.report().stack_size.requested());
  EXPECT_EQ(rt_got.load(), got);
  EXPECT_FALSE(vio::rt::set_default_thread_stack_kib(1).empty());  // below PTHREAD_STACK_MIN
  ASSERT_EQ(vio::rt::set_default_thread_stack_kib(before), "");
}

TEST(ProcessMemory, MallocArenaMax) {
  if (vio::rt::test::kAsan) {
    // AddressSanitizer's allocator refuses mallopt(): the refusal must say so.
    EXPECT_NE(vio::rt::set_malloc_arena_max(4).find("sanitizer"), std::string::npos);
  } else {
    EXPECT_EQ(vio::rt::set_malloc_arena_max(4), "");
  }
  EXPECT_FALSE(vio::rt::set_malloc_arena_max(0).empty());
}

// Naming libstdc++ (which the executable also needs directly) makes it, and nothing the executable
// needs by another path, lock on first touch; every other mapping is read in and locked.
TEST(MemoryLock, OnFaultObjectsAreLockedOnFirstTouchOnly) {
  const vio::rt::MemoryLockReport rep = vio::rt::lock_process_memory({.on_fault_objects = {"libstdc++"}});
  std::printf("%s\n", rep.detail.c_str());
  EXPECT_FALSE(rep.detail.empty());
  if (vio::rt::test::kTsan || vio::rt::test::kAsan) {
    EXPECT_FALSE(rep.ok);
    EXPECT_TRUE(contains(rep.detail, "sanitizer")) << rep.detail;
  } else if (thread_has_effective_cap(CAP_IPC_LOCK)) {
    ASSERT_TRUE(rep.ok) << rep.detail;
    EXPECT_GT(rep.locked_kib, 0U);
    EXPECT_EQ(rep.on_fault_object_count, 1U) << rep.detail;
    EXPECT_GT(rep.on_fault_kib, 0U);
    EXPECT_TRUE(contains(rep.detail, "libstdc++")) << rep.detail;
    // A mapping made afterwards is read in at once (MCL_FUTURE, not on fault).
    const std::size_t n = 4u << 20;
    void* p = ::mmap(nullptr, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ASSERT_NE(p, MAP_FAILED);
    std::vector<unsigned char> resident((n + 4095) / 4096);
    ASSERT_EQ(::mincore(p, n, resident.data()), 0);
    std::size_t in = 0;
    for (const unsigned char r : resident) in += (r & 1U);
    EXPECT_EQ(in, resident.size());
    ::munmap(p, n);
  } else {
    EXPECT_TRUE(rep.ok || contains(rep.detail, "RLIMIT_MEMLOCK")) << rep.detail;
  }
  vio::rt::unlock_process_memory();
}

TEST(MemoryLock, UnknownOnFaultObjectLocksEverything) {
  const vio::rt::MemoryLockReport rep = vio::rt::lock_process_memory({.on_fault_objects = {"libno-such-object"}});
  EXPECT_EQ(rep.on_fault_object_count, 0U);
  if (rep.ok) {
    EXPECT_TRUE(contains(rep.detail, "MCL_CURRENT|MCL_FUTURE")) << rep.detail;
  }
  vio::rt::unlock_process_memory();
}

}  // namespace
