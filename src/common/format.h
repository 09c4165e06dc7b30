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

// The shortest text that reads back as exactly `x` ("0.1", "1e-05", "nan"): every number glass
// writes to a file (manifests, meshes, arrays, JSON).
std::string FormatNumber(double x);
// Reads what FormatNumber writes: true when the whole of `text` is one number (nan and inf
// included: callers that need a finite value check it).
bool ParseNumber(const std::string& text, double* value);
// "1.23e-04": three significant digits for progress lines.
std::string FormatShort(double x);

// "000042": the zero-padded ids of shape files (NNNNNN.obj).
std::string PaddedId(int id);

// "45.2s", "3m12s", "1h02m": durations in progress lines.
std::string FormatDuration(double seconds);

}  // namespace glass
