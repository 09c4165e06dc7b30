// Text formatting and timing shared by the library's progress lines and the command line.
#pragma once

#include <chrono>
#include <string>

namespace glass {

using Clock = std::chrono::steady_clock;
// Seconds elapsed since t (progress lines, timings).
inline double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// "000042": the zero-padded ids of shape files (NNNNNN.obj).
std::string PaddedId(int id);

// "45.2s", "3m12s", "1h02m": durations in progress lines.
std::string FormatDuration(double seconds);

}  // namespace glass
