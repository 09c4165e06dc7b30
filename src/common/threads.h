// The one range of every thread count glass accepts (a config's threads, a command's --threads).
#pragma once

#include <string>

#include "common/status.h"

namespace glass {

// 0 means every core. The cap keeps a count far past any machine from reaching OpenMP: libgomp
// keeps a team's bookkeeping on the stack, and 100000 threads overflowed it (a segfault).
inline constexpr int kMaxThreads = 1024;

// `name` = `threads`, or an error "NAME = T: must be in [0, 1024] (0 = all cores)".
inline Status CheckThreadCount(const std::string& name, int threads) {
  if (threads >= 0 && threads <= kMaxThreads) return Status::Ok();
  return InvalidArgument(name + " = " + std::to_string(threads) + ": must be in [0, " +
                         std::to_string(kMaxThreads) + "] (0 = all cores)");
}

}  // namespace glass
