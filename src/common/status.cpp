#include "common/status.h"

namespace glass {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid argument";
    case StatusCode::kIoError:
      return "I/O error";
    case StatusCode::kParseError:
      return "parse error";
    case StatusCode::kNotPositiveDefinite:
      return "not positive definite";
    case StatusCode::kNoConvergence:
      return "no convergence";
    case StatusCode::kHelp:
      return "help";
    case StatusCode::kUsage:
      return "usage error";
    case StatusCode::kNumericalError:
      return "numerical error";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  return std::string(StatusCodeName(code_)) + ": " + message_;
}

}  // namespace glass
