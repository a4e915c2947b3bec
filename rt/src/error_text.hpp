#pragma once
// Texts for the reports of rt_thread.cpp and process_memory.cpp (internal to vio::rt).
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace vio::rt::detail {

// "EPERM (Operation not permitted)".
inline std::string errno_text(int err) {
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

inline std::string rlimit_text(rlim_t v) { return v == RLIM_INFINITY ? std::string("unlimited") : std::to_string(v); }

}  // namespace vio::rt::detail
