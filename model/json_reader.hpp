#pragma once
/// Strict JSON reading shared by every file the toolkit loads: duplicate keys, unknown
/// keys, wrong types and non-finite numbers are errors that name their JSON path.

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace platoon {

/// Parses `text` as one JSON value. Throws InvalidInput with `line L, column C` for a
/// syntax error (NaN, Infinity and trailing garbage included) and with the JSON path for
/// a duplicate key.
nlohmann::json parse_strict_json(const std::string& text);

/// Reads a whole file; throws InvalidInput naming the file when it cannot be read or is
/// larger than `max_bytes`.
std::string read_text_file(const std::string& file, std::size_t max_bytes);

/// Levenshtein distance, for naming the look-alike of a misspelt key or command.
std::size_t edit_distance(const std::string& a, const std::string& b);

/// `base[index]` and `base.key` for error paths.
std::string json_path(const std::string& base, const std::string& key);
std::string json_path(const std::string& base, std::size_t index);

/// Typed access to the members of one JSON object. Every member read is remembered, so
/// that `finish()` can reject the ones nobody asked for.
class ObjectReader {
 public:
  /// Throws InvalidInput when `value` is not an object.
  ObjectReader(const nlohmann::json& value, std::string path);

  bool has(const std::string& key) const { return value_.contains(key); }
  const nlohmann::json& required(const std::string& key);
  const nlohmann::json* optional(const std::string& key);

  std::string required_string(const std::string& key);
  /// A finite number; `min` is an inclusive lower bound.
  double required_number(const std::string& key, double min = -1e308);
  double optional_number(const std::string& key, double fallback, double min = -1e308);
  /// A whole number in [min, max].
  long long required_integer(const std::string& key, long long min, long long max);
  long long optional_integer(const std::string& key, long long fallback, long long min, long long max);
  std::string optional_string(const std::string& key, const std::string& fallback);
  bool optional_bool(const std::string& key, bool fallback);

  /// Rejects any member that was not read.
  void finish() const;
  const std::string& path() const { return path_; }
  std::string path_of(const std::string& key) const { return json_path(path_, key); }

 private:
  const nlohmann::json& value_;
  std::string path_;
  std::set<std::string> read_;
  std::set<std::string> asked_;  // optional keys asked for, present or not: finish()'s suggestions
};

/// The checked number at `path`.
double json_number(const nlohmann::json& value, const std::string& path, double min = -1e308);
/// The checked string at `path`.
std::string json_string(const nlohmann::json& value, const std::string& path);
/// Throws InvalidInput unless `value` is an array.
const nlohmann::json& json_array(const nlohmann::json& value, const std::string& path);

}  // namespace platoon
