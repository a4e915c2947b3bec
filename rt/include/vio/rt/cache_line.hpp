#pragma once
// Cache-line size used to keep independently written atomics apart (false-sharing avoidance).
#include <cstddef>

namespace vio::rt {

// 64 bytes on every x86-64 and on the Cortex-A cores the firmware targets. We deliberately do not use
// std::hardware_destructive_interference_size: GCC derives it from -mtune, so it can differ between
// translation units built with different flags (an ABI hazard GCC itself warns about with
// -Winterference-size whenever it is used in a header). Apple M-series cores have 128-byte lines; the
// cost there is occasional false sharing, not incorrectness.
inline constexpr std::size_t kCacheLineSize = 64;

}  // namespace vio::rt
