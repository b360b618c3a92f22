#pragma once
// Strict reading of YAML configuration files: every value is type- and range-checked, unknown
// keys are errors, and every error names the file, the line and the key path, e.g.
//
//     config/scenarios/paper.yaml:14: axes[0].variation.wear: expected a number in [0, 1), got 'x'
//
// A Map records which keys were read; finish() rejects the rest, so a misspelt key never
// silently falls back to a default.

#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace akfilc {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, int line, const std::string& key, const std::string& what);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

/// A numeric interval for range checks, e.g. Range::open(0, 1) for alpha.
struct Range {
  double lo = -1e308;
  double hi = 1e308;
  bool lo_open = false;
  bool hi_open = false;
  static Range any() { return {}; }
  static Range positive() { return {0.0, 1e308, true, false}; }
  static Range non_negative() { return {0.0, 1e308, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range half_open(double lo, double hi) { return {lo, hi, false, true}; }
  bool contains(double v) const;
  std::string describe() const;
};

class YamlMap {
 public:
  YamlMap(const YAML::Node& node, std::string path, std::shared_ptr<const std::string> file);

  /// Loads a file whose top level is a mapping. Throws ConfigError naming the file.
  static YamlMap load_file(const std::string& path);

  bool has(const std::string& key) const;
  double number(const std::string& key, double fallback, Range range = Range::any());
  double number(const std::string& key, Range range = Range::any());  ///< required
  long integer(const std::string& key, long fallback, long lo, long hi);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  std::string string(const std::string& key);  ///< required
  /// One of `choices`.
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& choices);
  std::vector<double> numbers(const std::string& key, std::size_t min_size,
                              Range range = Range::any());
  std::optional<YamlMap> map(const std::string& key);
  std::vector<YamlMap> list(const std::string& key);
  /// The key holds a mapping (and not a scalar or a list).
  bool is_map(const std::string& key) const;

  /// Rejects every key that was not read.
  void finish() const;
  /// Values a site has still to measure: every scalar below this map that starts with `marker`
  /// (e.g. "MEASURE metres per count of 0x6064"). Throws one ConfigError that names the first
  /// and lists them all with file, line, key and what to measure (the rest of the text).
  void refuse_placeholders(std::string_view marker) const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  [[noreturn]] void fail_here(const std::string& what) const;
  const std::string& file() const { return *file_; }
  const std::string& path() const { return path_; }
  int line() const;
  /// The directory of the file, for resolving relative paths in it.
  std::string directory() const;

 private:
  YAML::Node get(const std::string& key);
  std::string key_path(const std::string& key) const;
  int line_of(const std::string& key) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::set<std::string> used_;
};

}  // namespace akfilc
