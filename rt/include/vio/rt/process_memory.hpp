#pragma once
// Process-wide memory set-up for real-time threads: memory locking, and the glibc settings that
// decide how much memory the locking holds resident.
//
// mlockall(MCL_CURRENT | MCL_FUTURE) keeps every page a real-time thread may touch resident, so it
// never takes a page fault; it also reads in and pins everything merely *mapped*: each thread's
// whole stack (glibc's default is RLIMIT_STACK, 8 MiB), each malloc arena's grown heap, and every
// page of every shared library, used or not. The calls below keep that to what the process uses:
//
//   vio::rt::set_default_thread_stack_kib(512);   // threads created without a size
//   vio::rt::set_malloc_arena_max(1);             // no per-thread malloc arenas
//   ...create what must exist (devices, datasets)...
//   auto rep = vio::rt::lock_process_memory({.on_fault_objects = {"libopencv_imgcodecs"}});
//
// All of them must run before the real-time threads start. None is fatal: each returns why it
// was refused, and the process goes on.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vio::rt {

struct MemoryLockOptions {
  // Shared objects, by the start of their file name or soname (e.g. "libopencv_imgcodecs"), that
  // no real-time thread calls. Their pages, and those of every object loaded only on their behalf
  // (the DT_NEEDED closure below them, minus what anything else needs too), are locked as they are
  // first touched (mlockall MCL_ONFAULT semantics) instead of being read in and pinned up front.
  // Everything else (the executable, the libraries it needs by another path, heap, stacks, anonymous
  // and later mappings) is read in and locked as by mlockall(MCL_CURRENT | MCL_FUTURE).
  // Empty: plain mlockall(MCL_CURRENT | MCL_FUTURE).
  std::vector<std::string> on_fault_objects;
};

struct MemoryLockReport {
  bool ok = false;               // memory is locked now
  std::string detail;            // what happened, or why not
  std::uint64_t locked_kib = 0;  // VmLck from /proc/self/status after the call (counts on-fault ranges whole)
  std::size_t on_fault_object_count = 0;  // shared objects locked on first touch only
  std::uint64_t on_fault_kib = 0;         // what they map
};

// Locks the process's memory (see MemoryLockOptions); keeps every present and future page that a
// real-time thread uses resident, so it never takes a major page fault. Never fatal: on refusal the
// report says why (RLIMIT_MEMLOCK, CAP_IPC_LOCK) and the process goes on unlocked. Sanitizer
// runtimes (ASan, TSan) intercept mlockall as a no-op; the report detects that (success but VmLck
// 0) and says so. Call it before the real-time threads start: a mapping made by another thread
// while it runs may stay unlocked.
MemoryLockReport lock_process_memory(const MemoryLockOptions& options = {});
// munlockall(); for tests and orderly shutdown.
void unlock_process_memory() noexcept;

// pthread_setattr_default_np: the stack size of every thread created afterwards without an explicit
// size (std::thread, library worker threads, RtThread with stack_kib 0). Rounded up to whole pages.
// Returns an empty string, or why it was refused.
std::string set_default_thread_stack_kib(std::size_t kib);
// The stack size a thread created now without an explicit size gets, in KiB.
std::size_t default_thread_stack_kib();

// mallopt(M_ARENA_MAX, arenas): glibc otherwise gives threads their own arenas (up to 8 per core),
// each a 64 MiB reservation whose grown part stays resident and locked. With 1 every thread
// allocates from the main heap; fine when real-time threads do not allocate after start. Call it
// before any second thread exists. Returns an empty string, or why it was refused.
std::string set_malloc_arena_max(int arenas);

}  // namespace vio::rt
