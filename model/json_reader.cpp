#include "model/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "model/errors.hpp"

namespace platoon {
namespace {

const char* type_name(const nlohmann::json& v) {
  if (v.is_number()) return "a number";
  return v.type_name();
}

std::string describe_number(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

/// A SAX pass that builds nothing: it follows the parser to know the JSON path of each
/// key, rejects duplicate keys there, and turns parse errors into InvalidInput. (The DOM
/// parser's callback variant would do the same but is quadratic in array length.)
class StrictChecker {
 public:
  bool null() { return element(); }
  bool boolean(bool) { return element(); }
  bool number_integer(nlohmann::json::number_integer_t) { return element(); }
  bool number_unsigned(nlohmann::json::number_unsigned_t) { return element(); }
  bool number_float(nlohmann::json::number_float_t, const std::string&) { return element(); }
  bool string(std::string&) { return element(); }
  bool binary(nlohmann::json::binary_t&) { return element(); }
  bool start_object(std::size_t) {
    element();
    frames_.push_back({true, {}, {}, -1});
    return true;
  }
  bool end_object() {
    frames_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    element();
    frames_.push_back({false, {}, {}, -1});
    return true;
  }
  bool end_array() {
    frames_.pop_back();
    return true;
  }
  bool key(std::string& key) {
    Frame& top = frames_.back();
    if (!top.keys.insert(key).second) throw InvalidInput(json_path(outer_path(), key), "duplicate key");
    top.key = key;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception& e) {
    std::string what = e.what();
    if (e.id == 406) {
      // A number too large for a double ("1e999"): nlohmann gives no position, we do.
      const auto close = what.find("] ");
      throw InvalidInput(where(), close == std::string::npos ? what : what.substr(close + 2));
    }
    // nlohmann says "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
    const std::string marker = "parse error at ";
    const auto at = what.find(marker);
    if (at != std::string::npos) {
      what = what.substr(at + marker.size());
      const auto colon = what.find(": ");
      if (colon != std::string::npos)
        throw InvalidInput(what.substr(0, colon), "invalid JSON: " + what.substr(colon + 2));
    }
    throw InvalidInput("", "invalid JSON: " + what);
  }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    long index;
  };
  bool element() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
    return true;
  }
  /// Path of the innermost container.
  std::string outer_path() const {
    std::string out;
    for (std::size_t k = 0; k + 1 < frames_.size(); ++k) {
      const Frame& f = frames_[k];
      out = f.is_object ? json_path(out, f.key) : json_path(out, static_cast<std::size_t>(f.index));
    }
    return out;
  }
  /// Path of the value being read.
  std::string where() const {
    if (frames_.empty()) return "(top)";
    const Frame& top = frames_.back();
    return top.is_object ? json_path(outer_path(), top.key)
                         : json_path(outer_path(), static_cast<std::size_t>(top.index + 1));
  }
  std::vector<Frame> frames_;
};

}  // namespace

std::string json_path(const std::string& base, const std::string& key) { return base.empty() ? key : base + "." + key; }
std::string json_path(const std::string& base, std::size_t index) { return base + "[" + std::to_string(index) + "]"; }

nlohmann::json parse_strict_json(const std::string& text) {
  StrictChecker checker;
  nlohmann::json::sax_parse(text, &checker, nlohmann::json::input_format_t::json, /*strict=*/true,
                            /*ignore_comments=*/false);
  return nlohmann::json::parse(text);
}

std::string read_text_file(const std::string& file, std::size_t max_bytes) {
  std::ifstream opened;
  if (file != "-") {
    opened.open(file, std::ios::binary);
    if (!opened) throw InvalidInput(file, "cannot open the file");
  }
  // "-" is standard input, as the command line accepts it for any input file.
  std::istream& in = file == "-" ? std::cin : opened;
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw InvalidInput(file, "the file is larger than the limit of " + std::to_string(max_bytes) + " bytes");
    }
  }
  if (in.bad()) throw InvalidInput(file, "cannot read the file");
  return text;
}

double json_number(const nlohmann::json& value, const std::string& path, double min) {
  if (!value.is_number()) throw InvalidInput(path, std::string("must be a number, got ") + type_name(value));
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw InvalidInput(path, "must be a finite number");
  if (x < min) throw InvalidInput(path, "must be >= " + describe_number(min) + ", got " + describe_number(x));
  return x;
}

std::string json_string(const nlohmann::json& value, const std::string& path) {
  if (!value.is_string()) throw InvalidInput(path, std::string("must be a string, got ") + type_name(value));
  return value.get<std::string>();
}

const nlohmann::json& json_array(const nlohmann::json& value, const std::string& path) {
  if (!value.is_array()) throw InvalidInput(path, std::string("must be an array, got ") + type_name(value));
  return value;
}

ObjectReader::ObjectReader(const nlohmann::json& value, std::string path) : value_(value), path_(std::move(path)) {
  if (!value_.is_object()) {
    throw InvalidInput(path_.empty() ? "(top)" : path_, std::string("must be an object, got ") + type_name(value_));
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

const nlohmann::json& ObjectReader::required(const std::string& key) {
  auto it = value_.find(key);
  if (it == value_.end()) {
    // A missing key is often a misspelt one: name the look-alike, which is unknown too.
    for (auto other = value_.begin(); other != value_.end(); ++other) {
      if (edit_distance(other.key(), key) <= 2 && other.key() != key) {
        throw InvalidInput(path_of(key), "is required but missing (\"" + other.key() +
                                             "\" is there instead: an unknown key, misspelt?)");
      }
    }
    throw InvalidInput(path_of(key), "is required but missing");
  }
  read_.insert(key);
  return *it;
}

const nlohmann::json* ObjectReader::optional(const std::string& key) {
  asked_.insert(key);
  auto it = value_.find(key);
  if (it == value_.end()) return nullptr;
  read_.insert(key);
  return &*it;
}

std::string ObjectReader::required_string(const std::string& key) { return json_string(required(key), path_of(key)); }

double ObjectReader::required_number(const std::string& key, double min) {
  return json_number(required(key), path_of(key), min);
}

double ObjectReader::optional_number(const std::string& key, double fallback, double min) {
  const nlohmann::json* v = optional(key);
  return v ? json_number(*v, path_of(key), min) : fallback;
}

long long ObjectReader::required_integer(const std::string& key, long long min, long long max) {
  const nlohmann::json& v = required(key);
  const double x = json_number(v, path_of(key));
  if (!v.is_number_integer() && std::floor(x) != x) throw InvalidInput(path_of(key), "must be a whole number");
  if (x < static_cast<double>(min) || x > static_cast<double>(max)) {
    throw InvalidInput(path_of(key), "must lie in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
                                         describe_number(x));
  }
  return static_cast<long long>(x);
}

long long ObjectReader::optional_integer(const std::string& key, long long fallback, long long min, long long max) {
  return has(key) ? required_integer(key, min, max) : fallback;
}

std::string ObjectReader::optional_string(const std::string& key, const std::string& fallback) {
  const nlohmann::json* v = optional(key);
  return v ? json_string(*v, path_of(key)) : fallback;
}

bool ObjectReader::optional_bool(const std::string& key, bool fallback) {
  const nlohmann::json* v = optional(key);
  if (!v) return fallback;
  if (!v->is_boolean()) throw InvalidInput(path_of(key), std::string("must be true or false, got ") + type_name(*v));
  return v->get<bool>();
}

void ObjectReader::finish() const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (read_.count(it.key())) continue;
    // A misspelt key is the likeliest unknown one: name the known key it is nearest to
    // (an optional key the reader asked for and the object lacks), when it is near enough.
    std::string nearest;
    std::size_t best = 3;
    for (const std::string& known : asked_) {
      if (value_.contains(known)) continue;
      const std::size_t d = edit_distance(it.key(), known);
      if (d < best && d < std::max<std::size_t>(known.size(), 2) / 2 + 1) {
        best = d;
        nearest = known;
      }
    }
    throw InvalidInput(path_of(it.key()),
                       nearest.empty() ? "unknown key" : "unknown key (did you mean \"" + nearest + "\"?)");
  }
}

}  // namespace platoon
