// SpscRing against a std::mutex + std::deque queue with the same bounded, non-blocking interface,
// in one run: two threads handing items over (producer = benchmark thread, consumer = an RtThread),
// and one thread doing a push/pop pair. Time per iteration is ns per item.
//
// The two-thread cases pin the threads to two different CPUs (the single-thread cases to one) and,
// when the process may (root / CAP_SYS_NICE), run them SCHED_FIFO priority 10, as the firmware's
// real-time threads would run: on a machine shared with other work (parallel builds, ctest -j) a
// SCHED_OTHER spinner is descheduled for whole time slices, and both queues then measure the
// scheduler rather than themselves. Each result's label says which policy was in force; set
// VIO_BENCH_NO_FIFO=1 to stay SCHED_OTHER. Kernel RT throttling (sched_rt_runtime_us) keeps the
// rest of the machine responsive meanwhile.
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "vio/rt/cpu_relax.hpp"
#include "vio/rt/rt_thread.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace {

constexpr std::size_t kCapacity = 1024;
constexpr std::uint64_t kStop = ~std::uint64_t{0};

class MutexQueue {
 public:
  bool try_push(std::uint64_t v) {
    std::lock_guard<std::mutex> lock(m_);
    if (q_.size() >= kCapacity) return false;
    q_.push_back(v);
    return true;
  }
  bool try_pop(std::uint64_t& v) {
    std::lock_guard<std::mutex> lock(m_);
    if (q_.empty()) return false;
    v = q_.front();
    q_.pop_front();
    return true;
  }

 private:
  std::mutex m_;
  std::deque<std::uint64_t> q_;
};

using Ring = vio::rt::SpscRing<std::uint64_t, kCapacity>;

constexpr int kBenchFifoPriority = 10;

bool fifo_wanted() { return std::getenv("VIO_BENCH_NO_FIFO") == nullptr; }

// The n-th CPU of the calling thread's allowed set, or -1.
int nth_allowed_cpu(int n) {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return -1;
  int seen = 0;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set) && seen++ == n) return c;
  }
  return -1;
}

// Pins the calling (benchmark) thread and makes it SCHED_FIFO for its lifetime, then restores both.
class ProducerSetup {
 public:
  ProducerSetup(int cpu, bool fifo) {
    pthread_getaffinity_np(pthread_self(), sizeof old_mask_, &old_mask_);
    pthread_getschedparam(pthread_self(), &old_policy_, &old_param_);
    if (cpu >= 0) {
      cpu_set_t one;
      CPU_ZERO(&one);
      CPU_SET(cpu, &one);
      pthread_setaffinity_np(pthread_self(), sizeof one, &one);
    }
    if (fifo) {
      sched_param p{};
      p.sched_priority = kBenchFifoPriority;
      fifo_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    }
  }
  ~ProducerSetup() {
    pthread_setschedparam(pthread_self(), old_policy_, &old_param_);
    pthread_setaffinity_np(pthread_self(), sizeof old_mask_, &old_mask_);
  }
  ProducerSetup(const ProducerSetup&) = delete;
  ProducerSetup& operator=(const ProducerSetup&) = delete;
  bool fifo() const { return fifo_; }

 private:
  cpu_set_t old_mask_{};
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
  bool fifo_ = false;
};

template <class Q>
void two_threads(benchmark::State& state) {
  auto q = std::make_unique<Q>();
  // CPUs from the unrestricted mask, before anything is pinned. SCHED_FIFO only with two CPUs: two
  // equal-priority FIFO spinners on one CPU would wait for each other until RT throttling.
  const int cpu0 = nth_allowed_cpu(0);
  const int cpu1 = nth_allowed_cpu(1);
  const bool two_cpus = cpu1 >= 0;
  const bool fifo_requested = fifo_wanted() && two_cpus;
  std::uint64_t received = 0;
  // The consumer first, while this thread is still SCHED_OTHER and unpinned (it inherits both).
  vio::rt::RtThread consumer({.name = "bench-consumer", .fifo_priority = fifo_requested ? kBenchFifoPriority : 0,
                              .cpu = two_cpus ? cpu1 : -1},
                             [&] {
                               // Counted locally: `received` lives in the producer's stack frame,
                               // and writing it per item would false-share with the producer.
                               std::uint64_t n = 0;
                               std::uint64_t v = 0;
                               for (;;) {
                                 if (!q->try_pop(v)) {
                                   vio::rt::cpu_relax();
                                   continue;
                                 }
                                 if (v == kStop) break;
                                 ++n;
                               }
                               received = n;
                             });
  const bool consumer_pinned = two_cpus && consumer.report().affinity.ok();
  ProducerSetup producer(consumer_pinned ? cpu0 : -1, fifo_requested && consumer_pinned);
  const bool both_fifo = producer.fifo() && consumer.report().priority.ok();

  std::uint64_t i = 0;
  for (auto _ : state) {
    while (!q->try_push(i)) vio::rt::cpu_relax();
    ++i;
  }
  while (!q->try_push(kStop)) vio::rt::cpu_relax();
  consumer.join();
  if (received != i) state.SkipWithError("items lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetLabel(std::string(both_fifo ? "SCHED_FIFO" : "SCHED_OTHER") + (consumer_pinned ? ", pinned to 2 CPUs" : ", unpinned"));
}

template <class Q>
void one_thread_push_pop(benchmark::State& state) {
  auto q = std::make_unique<Q>();
  ProducerSetup self(nth_allowed_cpu(0), fifo_wanted());
  state.SetLabel(self.fifo() ? "SCHED_FIFO" : "SCHED_OTHER");
  std::uint64_t i = 0;
  std::uint64_t v = 0;
  for (auto _ : state) {
    q->try_push(i++);
    q->try_pop(v);
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_TwoThreads_SpscRing(benchmark::State& s) { two_threads<Ring>(s); }
void BM_TwoThreads_MutexDeque(benchmark::State& s) { two_threads<MutexQueue>(s); }
void BM_PushPop_SpscRing(benchmark::State& s) { one_thread_push_pop<Ring>(s); }
void BM_PushPop_MutexDeque(benchmark::State& s) { one_thread_push_pop<MutexQueue>(s); }

BENCHMARK(BM_TwoThreads_SpscRing)->UseRealTime();
BENCHMARK(BM_TwoThreads_MutexDeque)->UseRealTime();
BENCHMARK(BM_PushPop_SpscRing);
BENCHMARK(BM_PushPop_MutexDeque);

}  // namespace

BENCHMARK_MAIN();
