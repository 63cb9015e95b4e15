// Status and StatusOr: how library code reports bad input (STYLE.md section 7).
// Anything that comes from a file, a bag or a user returns one of these with a
// message that says what, where (file, key, topic, stamp), expected and found.
// CHECK stays for programmer errors.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "lvicalib/logging.h"

namespace lvicalib {

class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !message_.has_value(); }
  /// The error message; empty for OK.
  const std::string& message() const {
    static const std::string kEmpty;
    return message_ ? *message_ : kEmpty;
  }
  /// Prefixes context, e.g. the file name: "imu.yaml: " + message.
  /// "context: message", unless the message already starts with the
  /// context (a path named twice in a row says nothing more).
  Status WithContext(const std::string& context) const {
    if (ok() || message_->rfind(context, 0) == 0) return *this;
    return Status(context + ": " + *message_);
  }

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
};

template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    CHECK(!status_.ok()) << "StatusOr constructed from an OK status without a value";
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  const T& value() const& {
    CHECK(ok()) << "value() of a failed StatusOr: " << status_.message();
    return *value_;
  }
  T& value() & {
    CHECK(ok()) << "value() of a failed StatusOr: " << status_.message();
    return *value_;
  }
  T&& value() && {
    CHECK(ok()) << "value() of a failed StatusOr: " << status_.message();
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace lvicalib

/// Returns the status from the enclosing function if it is an error.
#define LVICALIB_RETURN_IF_ERROR(expr)          \
  do {                                          \
    ::lvicalib::Status lvicalib_status_ = (expr); \
    if (!lvicalib_status_.ok()) {               \
      return lvicalib_status_;                  \
    }                                           \
  } while (false)
