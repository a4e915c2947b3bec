#include "vio/rt/process_memory.hpp"

#include <elf.h>
#include <link.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "error_text.hpp"

namespace vio::rt {
namespace {

using detail::errno_text;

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

std::size_t page_size() noexcept {
  const long p = ::sysconf(_SC_PAGESIZE);
  return p > 0 ? static_cast<std::size_t>(p) : 4096U;
}

struct AddressRange {
  std::uintptr_t lo = 0, hi = 0;  // [lo, hi)
};

// One object of the link map (the executable, a shared library, the vDSO), from dl_iterate_phdr.
struct LoadedObject {
  std::string name;  // its soname, or the file name of its path ("" for the executable)
  std::string file;  // the file name of its path
  std::vector<std::string> needed;  // DT_NEEDED
  std::vector<AddressRange> segments;  // PT_LOAD, whole pages
  bool dynamic_read = false;           // its dynamic section could be read (or it has none)
};

std::string file_name_of(const char* path) {
  if (path == nullptr) return {};
  const char* slash = std::strrchr(path, '/');
  return slash != nullptr ? std::string(slash + 1) : std::string(path);
}

bool inside(const std::vector<AddressRange>& ranges, std::uintptr_t p, std::size_t n) {
  return std::any_of(ranges.begin(), ranges.end(),
                     [&](const AddressRange& r) { return p >= r.lo && p <= r.hi && n <= r.hi - p; });
}

// Reads DT_SONAME and DT_NEEDED from an object's dynamic section in memory. glibc relocates the
// section's address entries in place where it is writable, not where it is read-only (the vDSO;
// some ABIs), so an address below the load base is taken as unrelocated. Every string must lie in
// the object's own segments, or the object counts as unreadable (and the caller stays conservative).
void read_dynamic(const dl_phdr_info& info, LoadedObject& obj) {
  const ElfW(Phdr)* dyn_ph = nullptr;
  for (ElfW(Half) i = 0; i < info.dlpi_phnum; ++i) {
    if (info.dlpi_phdr[i].p_type == PT_DYNAMIC) dyn_ph = &info.dlpi_phdr[i];
  }
  if (dyn_ph == nullptr) {
    obj.dynamic_read = true;  // static: needs nothing
    return;
  }
  const std::uintptr_t base = info.dlpi_addr;
  const std::uintptr_t dyn_addr = base + dyn_ph->p_vaddr;
  if (!inside(obj.segments, dyn_addr, dyn_ph->p_memsz)) return;
  const auto* dyn = reinterpret_cast<const ElfW(Dyn)*>(dyn_addr);
  const std::size_t n_dyn = dyn_ph->p_memsz / sizeof(ElfW(Dyn));
  std::uintptr_t strtab = 0;
  std::size_t strsz = 0;
  std::vector<std::size_t> needed_off;
  std::size_t soname_off = SIZE_MAX;
  for (std::size_t i = 0; i < n_dyn && dyn[i].d_tag != DT_NULL; ++i) {
    switch (dyn[i].d_tag) {
      case DT_STRTAB: strtab = dyn[i].d_un.d_ptr; break;
      case DT_STRSZ: strsz = dyn[i].d_un.d_val; break;
      case DT_NEEDED: needed_off.push_back(dyn[i].d_un.d_val); break;
      case DT_SONAME: soname_off = dyn[i].d_un.d_val; break;
      default: break;
    }
  }
  if (strtab == 0 || strsz == 0) return;
  if (base != 0 && strtab < base) strtab += base;
  if (!inside(obj.segments, strtab, strsz)) return;
  const char* str = reinterpret_cast<const char*>(strtab);
  auto string_at = [&](std::size_t off, std::string& out) {
    if (off >= strsz) return false;
    const void* nul = std::memchr(str + off, '\0', strsz - off);
    if (nul == nullptr) return false;
    out.assign(str + off, static_cast<const char*>(nul));
    return true;
  };
  for (const std::size_t off : needed_off) {
    std::string s;
    if (!string_at(off, s)) return;
    obj.needed.push_back(std::move(s));
  }
  if (soname_off != SIZE_MAX) {
    std::string s;
    if (!string_at(soname_off, s)) return;
    obj.name = std::move(s);
  }
  obj.dynamic_read = true;
}

int collect_object(dl_phdr_info* info, std::size_t, void* data) {
  auto& objects = *static_cast<std::vector<LoadedObject>*>(data);
  LoadedObject obj;
  obj.file = file_name_of(info->dlpi_name);
  const std::uintptr_t page = page_size();
  for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_LOAD || ph.p_memsz == 0) continue;
    const std::uintptr_t lo = (info->dlpi_addr + ph.p_vaddr) / page * page;
    const std::uintptr_t hi = (info->dlpi_addr + ph.p_vaddr + ph.p_memsz + page - 1) / page * page;
    obj.segments.push_back({lo, hi});
  }
  read_dynamic(*info, obj);
  if (obj.name.empty()) obj.name = obj.file;
  objects.push_back(std::move(obj));
  return 0;
}

bool starts_with_any(const std::string& s, const std::vector<std::string>& prefixes) {
  return !s.empty() && std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) {
           return !p.empty() && s.compare(0, p.size(), p) == 0;
         });
}

// The objects locked on first touch: those reachable from the named ones through DT_NEEDED that
// are not reachable from the executable without passing through a named one. Anything outside the
// link graph (the vDSO, dlopen'ed objects) stays locked up front.
struct OnFaultSet {
  std::vector<std::size_t> objects;  // indices into the link map
  std::string refused;               // why none, when the graph could not be read
};

OnFaultSet on_fault_set(const std::vector<LoadedObject>& objs, const std::vector<std::string>& prefixes) {
  OnFaultSet out;
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < objs.size(); ++i) {
    by_name.emplace(objs[i].name, i);
    by_name.emplace(objs[i].file, i);
  }
  std::vector<char> named(objs.size(), 0);
  bool any_named = false;
  for (std::size_t i = 0; i < objs.size(); ++i) {
    named[i] = starts_with_any(objs[i].name, prefixes) || starts_with_any(objs[i].file, prefixes) ? 1 : 0;
    any_named = any_named || named[i] != 0;
  }
  if (!any_named || objs.empty()) return out;
  for (const auto& o : objs) {
    if (!o.dynamic_read) {
      out.refused = "the dependencies of '" + (o.name.empty() ? std::string("the executable") : o.name) +
                    "' could not be read, so every object is locked up front";
      return out;
    }
  }
  auto reach = [&](std::vector<std::size_t> todo, bool stop_at_named) {
    std::vector<char> seen(objs.size(), 0);
    for (const std::size_t i : todo) seen[i] = 1;
    while (!todo.empty()) {
      const std::size_t i = todo.back();
      todo.pop_back();
      for (const auto& dep : objs[i].needed) {
        const auto it = by_name.find(dep);
        if (it == by_name.end() || seen[it->second] != 0) continue;
        if (stop_at_named && named[it->second] != 0) continue;
        seen[it->second] = 1;
        todo.push_back(it->second);
      }
    }
    return seen;
  };
  // dl_iterate_phdr reports the executable first.
  const std::vector<char> eager = reach({0}, true);
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < objs.size(); ++i) {
    if (named[i] != 0) roots.push_back(i);
  }
  const std::vector<char> below_named = reach(roots, false);
  for (std::size_t i = 1; i < objs.size(); ++i) {
    if (below_named[i] != 0 && eager[i] == 0) out.objects.push_back(i);
  }
  return out;
}

struct Mapping {
  std::uintptr_t lo = 0, hi = 0;
  bool accessible = false;  // not PROT_NONE
  std::string name;
};

std::vector<Mapping> read_mappings() {
  std::ifstream f("/proc/self/maps");
  std::stringstream all;
  all << f.rdbuf();  // the whole file first: locking changes the mappings it lists
  std::vector<Mapping> out;
  std::string line;
  while (std::getline(all, line)) {
    Mapping m;
    char* end = nullptr;
    m.lo = static_cast<std::uintptr_t>(std::strtoull(line.c_str(), &end, 16));
    if (end == nullptr || *end != '-') continue;
    m.hi = static_cast<std::uintptr_t>(std::strtoull(end + 1, &end, 16));
    if (end == nullptr || *end != ' ' || m.hi <= m.lo) continue;
    const std::string_view perms(end + 1, std::min<std::size_t>(4, std::strlen(end + 1)));
    m.accessible = perms.size() == 4 && (perms[0] == 'r' || perms[1] == 'w' || perms[2] == 'x');
    const std::size_t path_at = line.find_first_of("/[", static_cast<std::size_t>(end - line.c_str()));
    if (path_at != std::string::npos) m.name = line.substr(path_at);
    out.push_back(std::move(m));
  }
  return out;
}

// Kernel-provided mappings that cannot be, or need not be, locked.
bool special_mapping(const std::string& name) {
  return name == "[vsyscall]" || name == "[vvar]" || name == "[vvar_vclock]" || name == "[vdso]" || name == "[uprobes]";
}

std::string refusal_detail(const char* call, int err) {
  rlimit rl{};
  const bool have_rl = ::getrlimit(RLIMIT_MEMLOCK, &rl) == 0;
  const std::string limit =
      !have_rl ? std::string("unknown")
               : (rl.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(rl.rlim_cur / 1024) + " KiB");
  std::string detail = std::string(call) + " refused: " + errno_text(err);
  if (err == ENOMEM || err == EPERM) {
    detail += "; RLIMIT_MEMLOCK is " + limit + " and the process maps " + std::to_string(proc_status_kib("VmSize")) +
              " KiB: raise the limit (ulimit -l, limits.conf memlock, systemd LimitMEMLOCK=) or grant "
              "CAP_IPC_LOCK; running unlocked (page faults possible in real-time threads)";
  }
  return detail;
}

// Completes a report whose locking calls succeeded: the sanitizer runtimes' no-op shows as VmLck 0.
void finish_report(MemoryLockReport& rep, std::string ok_detail) {
  rep.locked_kib = proc_status_kib("VmLck");
  if (rep.locked_kib > 0) {
    rep.ok = true;
    rep.detail = std::move(ok_detail);
    return;
  }
  rep.ok = false;
  rep.detail = sanitizer_build()
                   ? "mlockall reported success but nothing is locked (VmLck 0 kB): the sanitizer runtime of "
                     "this build intercepts mlockall as a no-op; running unlocked"
                   : "mlockall reported success but /proc/self/status shows VmLck 0 kB; running unlocked";
}

MemoryLockReport lock_all() {
  MemoryLockReport rep;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    finish_report(rep, "mlockall(MCL_CURRENT|MCL_FUTURE) ok: " + std::to_string(proc_status_kib("VmLck")) +
                           " KiB locked");
    return rep;
  }
  const int err = errno;
  ::munlockall();  // never leave a half-applied MCL_FUTURE behind
  rep.detail = refusal_detail("mlockall(MCL_CURRENT|MCL_FUTURE)", err);
  return rep;
}

}  // namespace

MemoryLockReport lock_process_memory(const MemoryLockOptions& options) {
  if (options.on_fault_objects.empty()) return lock_all();

  std::vector<LoadedObject> objects;
  ::dl_iterate_phdr(&collect_object, &objects);
  const OnFaultSet set = on_fault_set(objects, options.on_fault_objects);
  if (set.objects.empty()) {
    MemoryLockReport rep = lock_all();
    if (rep.ok) rep.detail += set.refused.empty() ? "; no object is locked on first touch only (none of the named "
                                                    "ones is loaded, or all they need is needed elsewhere too)"
                                                  : "; " + set.refused;
    return rep;
  }
  std::vector<AddressRange> on_fault_ranges;
  for (const std::size_t i : set.objects) {
    on_fault_ranges.insert(on_fault_ranges.end(), objects[i].segments.begin(), objects[i].segments.end());
  }

  // 1. Every present mapping: locked, but only its resident pages now, the rest as they are touched.
  MemoryLockReport rep;
  if (::mlockall(MCL_CURRENT | MCL_ONFAULT) != 0) {
    const int err = errno;
    ::munlockall();
    if (err == EINVAL) {  // a kernel before 4.4 has no MCL_ONFAULT
      rep = lock_all();
      if (rep.ok) rep.detail += "; MCL_ONFAULT is not supported (EINVAL), so everything is locked up front";
      return rep;
    }
    rep.detail = refusal_detail("mlockall(MCL_CURRENT|MCL_ONFAULT)", err);
    return rep;
  }
  // 2. Every later mapping (thread stacks, heap growth, large allocations): read in and locked when
  // made. MCL_FUTURE alone leaves the locks of step 1 as they are (mm/mlock.c apply_mlockall_flags).
  if (::mlockall(MCL_FUTURE) != 0) {
    const int err = errno;
    ::munlockall();
    rep.detail = refusal_detail("mlockall(MCL_FUTURE)", err);
    return rep;
  }
  // 3. Every present mapping outside the on-fault objects, made in step 1 or since: read in now.
  // PROT_NONE ranges (guard pages, reserved arena space) cannot be read in; they stay on-fault.
  std::uint64_t read_in_kib = 0, failed_kib = 0;
  std::size_t failures = 0;
  std::string first_failure;
  for (const Mapping& m : read_mappings()) {
    if (!m.accessible || special_mapping(m.name)) continue;
    if (inside(on_fault_ranges, m.lo, m.hi - m.lo)) {
      rep.on_fault_kib += (m.hi - m.lo) / 1024;
      continue;
    }
    if (::mlock(reinterpret_cast<const void*>(m.lo), m.hi - m.lo) == 0) {
      read_in_kib += (m.hi - m.lo) / 1024;
      continue;
    }
    const int err = errno;
    ++failures;
    failed_kib += (m.hi - m.lo) / 1024;
    if (first_failure.empty()) {
      std::ostringstream o;
      o << std::hex << m.lo << '-' << m.hi << ' ' << (m.name.empty() ? "[anon]" : m.name) << ": " << errno_text(err);
      first_failure = o.str();
    }
  }
  rep.on_fault_object_count = set.objects.size();
  std::string detail = "mlockall(MCL_CURRENT|MCL_ONFAULT), mlockall(MCL_FUTURE), mlock of every mapping ok: " +
                       std::to_string(read_in_kib) + " KiB read in and locked; " +
                       std::to_string(set.objects.size()) + " shared objects (";
  for (const auto& n : options.on_fault_objects) detail += n + "*, ";
  detail += "and what only they need; " + std::to_string(rep.on_fault_kib) +
            " KiB mapped) lock their pages on first touch";
  finish_report(rep, detail);
  if (failures > 0) {
    rep.ok = false;
    rep.detail += "; but " + std::to_string(failures) + " mappings (" + std::to_string(failed_kib) +
                  " KiB) could not be read in (first: " + first_failure +
                  "); their pages lock on first touch only (page faults possible in real-time threads)";
  }
  return rep;
}

void unlock_process_memory() noexcept { ::munlockall(); }

std::string set_default_thread_stack_kib(std::size_t kib) {
  const std::size_t page = page_size();
  const std::size_t bytes = (kib * 1024 + page - 1) / page * page;
  const std::string what = "default thread stack of " + std::to_string(kib) + " KiB";
#if defined(__SANITIZE_THREAD__)
  // ThreadSanitizer's pthread_create refuses (EINVAL) every thread created without attributes once
  // the default has been changed (std::thread included; seen with GCC 12's libtsan, glibc 2.36):
  // a TSan build keeps glibc's default rather than lose its threads.
  (void)bytes;
  return what + " not applied: ThreadSanitizer build (its pthread_create refuses threads under a changed default)";
#endif
  if (bytes < static_cast<std::size_t>(PTHREAD_STACK_MIN)) {
    return what + " refused: below PTHREAD_STACK_MIN (" + std::to_string(PTHREAD_STACK_MIN / 1024) + " KiB)";
  }
  pthread_attr_t attr;
  int rc = ::pthread_getattr_default_np(&attr);
  if (rc != 0) return what + " refused: pthread_getattr_default_np: " + errno_text(rc);
  rc = ::pthread_attr_setstacksize(&attr, bytes);
  if (rc == 0) rc = ::pthread_setattr_default_np(&attr);
  ::pthread_attr_destroy(&attr);
  if (rc != 0) return what + " refused: " + errno_text(rc);
  return {};
}

std::size_t default_thread_stack_kib() {
  pthread_attr_t attr;
  if (::pthread_getattr_default_np(&attr) != 0) return 0;
  std::size_t bytes = 0;
  ::pthread_attr_getstacksize(&attr, &bytes);
  ::pthread_attr_destroy(&attr);
  return bytes / 1024;
}

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizerAllocator = true;
#else
constexpr bool kSanitizerAllocator = false;
#endif

std::string set_malloc_arena_max(int arenas) {
  if (arenas < 1) return "malloc arena limit " + std::to_string(arenas) + " refused: must be at least 1";
  if (::mallopt(M_ARENA_MAX, arenas) != 1) {
    // AddressSanitizer's allocator replaces glibc's and refuses every mallopt() option.
    return "mallopt(M_ARENA_MAX, " + std::to_string(arenas) + ") refused" +
           (kSanitizerAllocator ? " (a sanitizer's allocator replaces glibc malloc in this build)" : "");
  }
  return {};
}

}  // namespace vio::rt
