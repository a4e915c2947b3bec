// Replacement global allocation functions that count calls made inside marked sections.
// See vio/rt/alloc_guard.hpp. Everything the replacements touch is constant-initialised
// (thread-locals without dynamic initialisation, atomics), so they are safe to call at any time,
// including during static initialisation and thread start-up.
#include "vio/rt/alloc_guard.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

struct ThreadCounters {
  unsigned guard_depth;    // AllocGuard + ScopedRtSection nesting on this thread
  unsigned section_depth;  // ScopedRtSection nesting only
  std::size_t allocations;
  std::size_t deallocations;
};
constinit thread_local ThreadCounters t_counters{0, 0, 0, 0};

constinit std::atomic<std::size_t> g_section_allocations{0};
constinit std::atomic<std::size_t> g_section_deallocations{0};

inline void note_allocation() noexcept {
  ThreadCounters& c = t_counters;
  if (c.guard_depth == 0) return;
  ++c.allocations;
  if (c.section_depth != 0) g_section_allocations.fetch_add(1, std::memory_order_relaxed);
}

inline void note_deallocation(const void* p) noexcept {
  if (p == nullptr) return;
  ThreadCounters& c = t_counters;
  if (c.guard_depth == 0) return;
  ++c.deallocations;
  if (c.section_depth != 0) g_section_deallocations.fetch_add(1, std::memory_order_relaxed);
}

void* allocate(std::size_t size) noexcept {
  note_allocation();
  return std::malloc(size == 0 ? 1 : size);
}

void* allocate_aligned(std::size_t size, std::align_val_t al) noexcept {
  note_allocation();
  auto alignment = static_cast<std::size_t>(al);
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  void* p = nullptr;
  if (::posix_memalign(&p, alignment, size == 0 ? 1 : size) != 0) return nullptr;
  return p;
}

// The throwing forms loop on the new-handler as the standard requires.
void* allocate_or_throw(std::size_t size) {
  for (;;) {
    if (void* p = allocate(size)) return p;
    std::new_handler h = std::get_new_handler();
    if (h == nullptr) throw std::bad_alloc();
    h();
  }
}

void* allocate_aligned_or_throw(std::size_t size, std::align_val_t al) {
  for (;;) {
    if (void* p = allocate_aligned(size, al)) return p;
    std::new_handler h = std::get_new_handler();
    if (h == nullptr) throw std::bad_alloc();
    h();
  }
}

void deallocate(void* p) noexcept {
  note_deallocation(p);
  std::free(p);
}

}  // namespace

// ---- replaceable global allocation functions ------------------------------------------------------

void* operator new(std::size_t size) { return allocate_or_throw(size); }
void* operator new[](std::size_t size) { return allocate_or_throw(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void* operator new(std::size_t size, std::align_val_t al) { return allocate_aligned_or_throw(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) { return allocate_aligned_or_throw(size, al); }
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return allocate_aligned(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return allocate_aligned(size, al);
}

void operator delete(void* p) noexcept { deallocate(p); }
void operator delete[](void* p) noexcept { deallocate(p); }
void operator delete(void* p, std::size_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::size_t) noexcept { deallocate(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete(void* p, std::align_val_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::align_val_t) noexcept { deallocate(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { deallocate(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { deallocate(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { deallocate(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { deallocate(p); }

// ---- guards ---------------------------------------------------------------------------------------

namespace vio::rt {

AllocGuard::AllocGuard() noexcept
    : alloc_start_(t_counters.allocations), dealloc_start_(t_counters.deallocations) {
  ++t_counters.guard_depth;
}
AllocGuard::~AllocGuard() { --t_counters.guard_depth; }
std::size_t AllocGuard::allocations() const noexcept { return t_counters.allocations - alloc_start_; }
std::size_t AllocGuard::deallocations() const noexcept { return t_counters.deallocations - dealloc_start_; }

namespace alloc_guard {

ScopedRtSection::ScopedRtSection() noexcept
    : alloc_start_(t_counters.allocations), dealloc_start_(t_counters.deallocations) {
  ++t_counters.guard_depth;
  ++t_counters.section_depth;
}
ScopedRtSection::~ScopedRtSection() {
  --t_counters.section_depth;
  --t_counters.guard_depth;
}
std::size_t ScopedRtSection::allocations() const noexcept { return t_counters.allocations - alloc_start_; }
std::size_t ScopedRtSection::deallocations() const noexcept { return t_counters.deallocations - dealloc_start_; }

std::size_t rt_section_allocations() noexcept { return g_section_allocations.load(std::memory_order_relaxed); }
std::size_t rt_section_deallocations() noexcept { return g_section_deallocations.load(std::memory_order_relaxed); }
void reset_rt_section_counters() noexcept {
  g_section_allocations.store(0, std::memory_order_relaxed);
  g_section_deallocations.store(0, std::memory_order_relaxed);
}

bool replacement_active() noexcept {
  // Through a volatile function pointer so the compiler cannot pair and elide the new/delete.
  void* (*volatile do_new)(std::size_t, const std::nothrow_t&) noexcept = &::operator new;
  void (*volatile do_delete)(void*) noexcept = &::operator delete;
  std::size_t counted = 0;
  {
    AllocGuard guard;
    void* p = do_new(16, std::nothrow);
    do_delete(p);
    counted = guard.allocations();
  }
  return counted == 1;
}

}  // namespace alloc_guard
}  // namespace vio::rt
