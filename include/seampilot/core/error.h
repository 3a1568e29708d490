// Errors in SeamPilot (docs/conventions.md):
// - a broken contract (a caller passed what the API forbids) throws ContractError with
//   file:line, through SP_CHECK*;
// - an expected failure (bad file, no solution, unreadable image) is a Status / Result<T>
//   that the caller must look at.
#pragma once

#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace seampilot {

class ContractError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void throwContractError(const char* file, int line, const std::string& message);

// An expected failure: a message meant for the user, naming the file, key or value.
class Status {
 public:
  Status() = default;
  static Status ok() { return Status(); }
  // An empty message still makes an error (it becomes "unknown error").
  static Status error(std::string message) {
    return Status(message.empty() ? std::string("unknown error") : std::move(message));
  }

  [[nodiscard]] bool isOk() const { return message_.empty(); }
  explicit operator bool() const { return isOk(); }
  [[nodiscard]] const std::string& message() const;

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::string message_;  // empty when ok
};

// A value or the Status that says why there is none.
template <typename T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}         // NOLINT(google-explicit-constructor)
  Result(Status status) : status_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    if (status_.isOk()) throwContractError(__FILE__, __LINE__, "Result built from an ok Status without a value");
  }

  [[nodiscard]] bool isOk() const { return value_.has_value(); }
  explicit operator bool() const { return isOk(); }

  [[nodiscard]] const T& value() const& {
    if (!isOk()) throwContractError(__FILE__, __LINE__, "Result::value() on an error: " + message());
    return *value_;
  }
  [[nodiscard]] T& value() & {
    if (!isOk()) throwContractError(__FILE__, __LINE__, "Result::value() on an error: " + message());
    return *value_;
  }
  [[nodiscard]] T&& value() && {
    if (!isOk()) throwContractError(__FILE__, __LINE__, "Result::value() on an error: " + message());
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  [[nodiscard]] const Status& status() const { return status_; }
  [[nodiscard]] const std::string& message() const { return status_.message(); }

 private:
  std::optional<T> value_;
  Status status_;  // ok exactly when value_ holds a value
};

namespace detail {
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}
}  // namespace detail

}  // namespace seampilot

#define SP_CHECK(condition, ...)                                                                    \
  do {                                                                                              \
    if (!(condition)) {                                                                             \
      ::seampilot::throwContractError(                                                              \
          __FILE__, __LINE__,                                                                       \
          ::seampilot::detail::concat("check failed: " #condition " " __VA_OPT__(, ) __VA_ARGS__)); \
    }                                                                                               \
  } while (false)

#define SP_CHECK_GT(a, b, ...) SP_CHECK((a) > (b), "(", (a), " vs ", (b), ") " __VA_OPT__(, ) __VA_ARGS__)
#define SP_CHECK_GE(a, b, ...) SP_CHECK((a) >= (b), "(", (a), " vs ", (b), ") " __VA_OPT__(, ) __VA_ARGS__)
#define SP_CHECK_LT(a, b, ...) SP_CHECK((a) < (b), "(", (a), " vs ", (b), ") " __VA_OPT__(, ) __VA_ARGS__)
#define SP_CHECK_LE(a, b, ...) SP_CHECK((a) <= (b), "(", (a), " vs ", (b), ") " __VA_OPT__(, ) __VA_ARGS__)
#define SP_CHECK_EQ(a, b, ...) SP_CHECK((a) == (b), "(", (a), " vs ", (b), ") " __VA_OPT__(, ) __VA_ARGS__)
