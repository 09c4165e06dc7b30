// Status and Result<T>: how glass reports failures that are the caller's to handle (bad input,
// numerical failure). Asserts are reserved for programmer errors.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace glass {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,      // bad arguments or bad input data (NaN, wrong sizes, bad indices)
  kIoError,              // a file could not be opened, read or written
  kParseError,           // a file was readable but malformed
  kNotPositiveDefinite,  // a matrix that must be SPD is not
  kNoConvergence,        // an iterative method hit its cap before its tolerance
  kNumericalError,       // NaN/Inf produced during a computation
  kUsage,                // the command line itself is wrong (unknown/missing/bad flag): exit 2
  kHelp,                 // not a failure: the user asked for help, the message is the help text
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "<code name>: <message>", or "ok".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status UsageError(std::string m) { return {StatusCode::kUsage, std::move(m)}; }
inline Status IoError(std::string m) { return {StatusCode::kIoError, std::move(m)}; }
inline Status ParseError(std::string m) { return {StatusCode::kParseError, std::move(m)}; }

// A value or the Status explaining why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    assert(!status_.ok() && "Result constructed from an ok Status without a value");
  }
  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & {
    assert(ok());
    return *value_;
  }
  const T& value() const& {
    assert(ok());
    return *value_;
  }
  T&& value() && {
    assert(ok());
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() { return value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace glass

#define GLASS_RETURN_IF_ERROR(expr)        \
  do {                                     \
    ::glass::Status _glass_st = (expr);    \
    if (!_glass_st.ok()) return _glass_st; \
  } while (0)
