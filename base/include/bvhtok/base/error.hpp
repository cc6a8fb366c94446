// Errors that carry their context (file, line, column, reason), in the spirit of LLVM's Expected<T>:
// library functions that can fail on input return Expected<T>, and the CLI only prints what they say.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace bvhtok {
inline namespace base {

/// A diagnostic about one place in one input: `file:line:column: error: message`.
/// line and column are 1-based; 0 means "not known" and is left out of the text.
struct Error {
  std::string file;     ///< the path as given by the caller (may be empty for in-memory input)
  int line = 0;         ///< 1-based line, 0 when the problem is not tied to a line
  int column = 0;       ///< 1-based column in bytes, 0 when unknown
  std::string message;  ///< what was wrong and, where it helps, what was expected

  /// `file:line:column: <severity>: message`, leaving out the parts that are not known.
  std::string to_string(const char* severity = "error") const;
};

/// An Error tied to no file (a bad option, an inconsistency between inputs): prints as `error: message`.
Error general_error(std::string message);

/// An Error about the file at `file` as a whole (no line or column): `file: error: message`.
Error file_error(std::string file, std::string message);

/// An Error at byte `offset` of `text` (an input held in memory), with its 1-based line and column.
Error error_at_offset(std::string_view text, std::size_t offset, std::string file, std::string message);

/// `text` in single quotes for a message: at most `max_bytes` bytes of it (then "..."), control bytes
/// shown as '?' ("'Frame Time:'", "'0.5x'").
std::string quoted_excerpt(std::string_view text, std::size_t max_bytes = 40);

/// The shortest decimal text that reads back as `value` ("0.4", "26", "1.9000000000000001").
std::string shortest_decimal(double value);

/// Either a value of type T or an Error. Check with `ok()` (or `if (result)`) before `value()`.
template <class T>
class Expected {
 public:
  Expected(T value) : state_(std::move(value)) {}          // NOLINT: implicit by design
  Expected(Error error) : state_(std::move(error)) {}      // NOLINT: implicit by design

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const { return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

/// Expected<void>: success or an Error.
struct Status {
  Status() = default;
  Status(Error error) : error_(std::move(error)), failed_(true) {}  // NOLINT: implicit by design
  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return error_; }

 private:
  Error error_;
  bool failed_ = false;
};

}  // namespace base
}  // namespace bvhtok
