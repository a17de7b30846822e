// Validated access to a case file (TOML) with command-line overrides.
//
// Every value is read through a typed getter that states the allowed range or choices, so a bad
// value is refused with the file, the key, the value and what is allowed. Every key that is read
// is recorded; check_unknown_keys() then refuses any key the code never asked for (a typo must
// not silently fall back to a default). The resolved configuration (defaults filled in,
// benchmark references replaced by their numbers) is kept for the result file.
//
// A string value "tc105:<path>" where a number is expected is a reference to the published
// benchmark facts (data/tc105.toml, compiled into the program): the case file says where a number
// comes from instead of repeating it.
#pragma once

#include "core/types.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ss {

/// Allowed interval of a number; open or closed ends.
struct Bounds {
  double lo = -1e308, hi = 1e308;
  bool lo_open = false, hi_open = false;
  static Bounds any() { return {}; }
  static Bounds positive() { return {0.0, 1e308, true, false}; }
  static Bounds nonneg() { return {0.0, 1e308, false, false}; }
  static Bounds closed(double a, double b) { return {a, b, false, false}; }
  static Bounds open_closed(double a, double b) { return {a, b, true, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

class Config {
 public:
  Config();
  ~Config();
  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  Config(const Config&);
  Config& operator=(const Config&);

  /// Parses a TOML file; a missing file or a syntax error is a ConfigError naming the file.
  static Config from_file(const std::string& path);
  /// Parses TOML text; `source` names it in messages (a file name or "built-in case X").
  static Config from_string(const std::string& text, const std::string& source);

  /// Applies "a.b.c=value" (the value is TOML: 3, 1e-3, true, [1,2,3], "text"; a bare word is
  /// taken as a string). Refuses a malformed assignment.
  void set_override(const std::string& assignment);

  /// Name of the file or text this configuration came from.
  const std::string& source() const;

  bool has(const std::string& key) const;

  /// Required number (a missing key is an error).
  double number(const std::string& key, Bounds b, const std::string& unit = "");
  /// Number with a default used when the key is absent.
  double number(const std::string& key, double def, Bounds b, const std::string& unit = "");
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi);
  bool boolean(const std::string& key, bool def);
  /// A string restricted to `allowed`.
  std::string choice(const std::string& key, const std::string& def,
                     const std::vector<std::string>& allowed);
  /// A free string (file names, labels).
  std::string text(const std::string& key, const std::string& def);
  /// A 3-vector [x, y, z].
  Vec3 vec3(const std::string& key, const Vec3& def);
  /// A list of 3-vectors, possibly a tc105 reference.
  std::vector<Vec3> vec3_list(const std::string& key);
  /// A list of numbers (empty when absent).
  std::vector<double> number_list(const std::string& key, Bounds b);
  /// A list of strings (empty when absent).
  std::vector<std::string> text_list(const std::string& key);
  /// A list of integers in [lo, hi] (empty when absent).
  std::vector<std::int64_t> integer_list(const std::string& key, std::int64_t lo, std::int64_t hi);
  /// Number of entries of an array of tables ([[key]]), 0 when absent.
  std::size_t table_array_size(const std::string& key);
  /// Marks a key as known without reading it (for keys read elsewhere, e.g. by the CLI).
  void mark_known(const std::string& key);
  /// Marks as known every key under `prefix` that `other` (a copy of this configuration) read.
  void mark_known_from(const Config& other, const std::string& prefix);

  /// Throws a ConfigError for the first key that no getter asked for, listing the keys that are
  /// allowed in its table.
  void check_unknown_keys() const;

  /// The configuration as resolved so far, as TOML text.
  std::string resolved_toml() const;
  /// One table of the configuration as TOML text ("" when absent), e.g. "contact".
  std::string table_toml(const std::string& table) const;

  /// The benchmark facts (data/tc105.toml as compiled in) as a read-only Config.
  static const Config& tc105();

  /// Where `key` came from, for messages: the --set assignment that gave it, else the source.
  std::string where(const std::string& key) const;

  /// Throws a ConfigError for `key` with the given value text and explanation.
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& allowed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A number for messages: up to 10 significant digits, exponent form when large or small.
std::string fmt_number(double v);

/// The contents of data/tc105.toml, compiled into the program.
const char* tc105_toml_text();
/// A built-in case file by name ("device1", "device2"); nullptr when unknown.
const char* builtin_case_text(const std::string& name);
/// Names of the built-in cases.
std::vector<std::string> builtin_case_names();

}  // namespace ss
