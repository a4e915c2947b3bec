#pragma once
// Test support: counts heap allocations made inside marked real-time sections.
//
// Linking the static library vio::rt_alloc_guard replaces the global operator new / new[] (plain,
// nothrow, aligned, aligned nothrow) and every operator delete with versions that forward to
// malloc / posix_memalign / free and, while the calling thread is inside a marked section, count the
// call in a thread-local counter. Threads outside a section pay one thread-local read.
//
//   {
//     vio::rt::AllocGuard guard;      // marks this thread's section
//     ring.try_push(x);
//     EXPECT_EQ(guard.allocations(), 0U);
//   }
//
// ScopedRtSection does the same and also adds to process-wide totals, so the body of a real-time
// thread can mark itself and a test reads rt_section_allocations() after join().
//
// Only operator new/delete are counted: direct malloc() calls (C libraries, the sanitizer runtimes'
// own bookkeeping) are not. Under ASan and TSan our definitions in the executable take precedence
// over the runtime's operator new (the runtime still intercepts the malloc/free they call, so leak,
// overflow and race checking keep working); what is lost is ASan's new/delete-vs-malloc/free
// mismatch and sized-delete checks, for the test programs that link this library only.
//
// Header of a test-only library: production code must not link it.
#include <cstddef>

namespace vio::rt {

// RAII: marks the current thread as being in a real-time section for the guard's lifetime (nested
// guards and sections are fine) and reports what operator new / delete did on this thread since.
class AllocGuard {
 public:
  AllocGuard() noexcept;
  ~AllocGuard();
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;

  std::size_t allocations() const noexcept;    // operator new calls on this thread since construction
  std::size_t deallocations() const noexcept;  // operator delete calls (non-null) since construction

 private:
  std::size_t alloc_start_;
  std::size_t dealloc_start_;
};

namespace alloc_guard {

// Like AllocGuard, and every allocation inside also goes into the process-wide totals below.
class ScopedRtSection {
 public:
  ScopedRtSection() noexcept;
  ~ScopedRtSection();
  ScopedRtSection(const ScopedRtSection&) = delete;
  ScopedRtSection& operator=(const ScopedRtSection&) = delete;

  std::size_t allocations() const noexcept;
  std::size_t deallocations() const noexcept;

 private:
  std::size_t alloc_start_;
  std::size_t dealloc_start_;
};

// Totals over all threads for allocations / deallocations inside ScopedRtSections since start-up or
// the last reset (relaxed atomics: read them after joining the threads concerned).
std::size_t rt_section_allocations() noexcept;
std::size_t rt_section_deallocations() noexcept;
void reset_rt_section_counters() noexcept;

// True when the replacement operator new is the one actually being called (i.e. the library was
// linked in and nothing else replaced operator new). Tests assert this first.
bool replacement_active() noexcept;

}  // namespace alloc_guard
}  // namespace vio::rt
