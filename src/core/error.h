// Errors a user can act on. A ConfigError names where the bad value came from (file and key),
// the value itself and what is allowed, so the message alone is enough to fix the input.
#pragma once

#include <stdexcept>
#include <string>

namespace ss {

/// Bad input: a case file, a --set override or a command-line option.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& source, const std::string& key, const std::string& value,
              const std::string& allowed)
      : std::runtime_error(format(source, key, value, allowed)),
        source_(source), key_(key), value_(value), allowed_(allowed) {}

  const std::string& source() const { return source_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& allowed() const { return allowed_; }

 private:
  static std::string format(const std::string& source, const std::string& key,
                            const std::string& value, const std::string& allowed) {
    std::string m = source;
    if (!key.empty()) m += ": key '" + key + "'";
    if (!value.empty()) m += ": value " + value;
    if (!allowed.empty()) m += ": " + allowed;
    return m;
  }
  std::string source_, key_, value_, allowed_;
};

/// A failure while running (numerical blow-up, I/O error). Carries a plain message.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run whose physics went wrong: non-finite values, energy from nowhere, an overlap or a step
/// far beyond what the contact model allows, a jammed device. The trial stops; its result, if
/// written, is marked failed, and the program exits with code 3.
class UnstableError : public RuntimeError {
 public:
  using RuntimeError::RuntimeError;
};

}  // namespace ss
