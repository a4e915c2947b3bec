#pragma once
// The process-wide settings that decide how much memory vio-firmware holds locked (issue 4/5:
// peak RSS <= 150 MB in a replay), applied before any thread exists, and the memory lock itself.
//
// mlockall(MCL_CURRENT | MCL_FUTURE) made everything merely mapped resident: 8 MiB default stacks
// for every thread (glibc takes RLIMIT_STACK), a 4 MiB stack for each of OpenCV's TBB workers,
// per-thread malloc arenas, and every page of the ~150 shared libraries that libopencv_imgcodecs
// pulls in (GDAL, ICU data, x265, poppler, ...: ~155 MB of a 290 MB peak, for the PNG decoding of
// the non-real-time replay loader and recorder threads). rt/README.md has the details.
#include <string>
#include <vector>

#include "vio/rt/process_memory.hpp"

namespace vio::firmware {

// Stack of the threads created without an explicit size: the replay loader, the recorder's and
// the CAN log's writer threads (non-real-time; PNG coding and file I/O need a few tens of KiB).
inline constexpr std::size_t kDefaultThreadStackKib = 512;

// Before any thread exists: the default thread stack, a single malloc arena (the real-time threads
// do not allocate after start, so per-thread arenas buy nothing), and OpenCV single-threaded (the
// estimator runs OpenCV on its own pinned thread; a TBB worker pool would compete with the
// real-time threads on their CPUs). Returns warnings (empty when all was applied).
std::vector<std::string> prepare_process_memory();

// rt::lock_process_memory with the shared objects no real-time thread calls (libopencv_imgcodecs
// and what only it needs) locked on first touch instead of up front.
rt::MemoryLockReport lock_firmware_memory();

}  // namespace vio::firmware
