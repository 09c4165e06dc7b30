// Whole-file reads and atomic writes: an output file is either complete or absent, never half
// written (write to a temporary beside it, flush, then rename over the target).
#pragma once

#include <string>

#include "common/status.h"

namespace glass {

// Reads the whole file at `path`. Errors name the path: unreadable, or a directory.
Result<std::string> ReadFileToString(const std::string& path);

// A fresh temporary name beside `path` ("PATH.tmp.PID.N"), unique in this process: what atomic
// writers write before renaming onto `path` (owned folders recognise the pattern as glass's).
std::string TemporaryPath(const std::string& path);

// Writes `contents` to `path` atomically: a temporary file in the same directory is written,
// flushed and renamed onto `path`. The parent directory must exist. On failure `path` is left as
// it was and the temporary is removed.
Status WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace glass
