// Text formatting shared by the library's progress lines and the command line.
#pragma once

#include <string>

namespace glass {

// "45.2s", "3m12s", "1h02m": durations in progress lines.
std::string FormatDuration(double seconds);

}  // namespace glass
