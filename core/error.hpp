#pragma once
/// \file error.hpp
/// The error hierarchy. Library code throws; only tools/ catches, prints and maps to exit codes.
///
/// - InputError: the user's input is wrong (a file, a JSON field, an option). Exit code 2.
/// - InternalError: a bug or an impossible state inside vgrade. Exit code 3.
/// - Cancelled: the progress hook asked a long operation to stop. Not bad input; the
///   operation leaves no result and writes nothing. Exit code 130.

#include <stdexcept>
#include <string>
#include <utility>

namespace vgrade {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input. `source` names the file (or option), `field` the JSON path, line or key at fault
/// (may be empty). what() reads "source: field: message".
class InputError : public Error {
 public:
  InputError(std::string source, std::string field, const std::string& message)
      : Error(compose(source, field, message)),
        source_(std::move(source)),
        field_(std::move(field)),
        message_(message) {}

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  static std::string compose(const std::string& source, const std::string& field,
                             const std::string& message) {
    std::string s = source;
    if (!field.empty()) s += (s.empty() ? "" : ": ") + field;
    if (!s.empty()) s += ": ";
    return s + message;
  }
  std::string source_;
  std::string field_;
  std::string message_;
};

/// A bug: an invariant inside vgrade did not hold.
class InternalError : public Error {
 public:
  using Error::Error;
};

/// A long operation stopped because its progress hook returned false. `stage` names it.
class Cancelled : public Error {
 public:
  explicit Cancelled(const std::string& stage)
      : Error(stage.empty() ? "cancelled" : stage + ": cancelled"), stage_(stage) {}
  const std::string& stage() const { return stage_; }

 private:
  std::string stage_;
};

}  // namespace vgrade
