// The ranges glass accepts for sizes a user chooses: thread counts (a config's threads, a
// command's --threads) and shape sets decoded or built in memory before they are written.
#pragma once

#include <cstdint>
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

// The most bytes of vertex positions (3 doubles per vertex) one shape set may hold in memory.
inline constexpr double kMaxShapeSetBytes = 4e9;

// `count` shapes of `vertices` vertices fit kMaxShapeSetBytes, or an error "NAME = N: N shapes
// of V vertices need G GB; at most 4 GB at a time" (checked before anything is allocated).
inline Status CheckShapeSetFits(const std::string& name, int64_t count, int64_t vertices) {
  const double bytes = 24.0 * static_cast<double>(count) * static_cast<double>(vertices);
  if (bytes <= kMaxShapeSetBytes) return Status::Ok();
  return InvalidArgument(name + " = " + std::to_string(count) + ": " + std::to_string(count) +
                         " shapes of " + std::to_string(vertices) + " vertices need " +
                         std::to_string(static_cast<long long>(bytes / 1e9 + 0.5)) +
                         " GB; at most 4 GB at a time");
}

}  // namespace glass
