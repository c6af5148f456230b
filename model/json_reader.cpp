#include "model/json_reader.hpp"

#include <cmath>
#include <fstream>
#include <memory>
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

/// Follows the parser's events to know the JSON path of each key, so that a duplicate
/// key is reported where it is.
class DuplicateKeyGuard {
 public:
  /// Where the parser is now: the innermost key or array element.
  std::string where() const {
    if (frames_.empty()) return "(top)";
    const Frame& top = frames_.back();
    const std::string inner = path();
    return top.is_object ? json_path(inner, top.key) : json_path(inner, static_cast<std::size_t>(top.index + 1));
  }
  bool operator()(int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        count_element();
        frames_.push_back({event == Event::object_start, {}, {}, -1});
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
      case Event::key: {
        Frame& top = frames_.back();
        std::string key = parsed.get<std::string>();
        if (!top.keys.insert(key).second) {
          throw InvalidInput(json_path(path(), key), "duplicate key");
        }
        top.key = std::move(key);
        break;
      }
      case Event::value:
        count_element();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    long index;
  };
  void count_element() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }
  /// Path of the object the parser is in (the innermost frame).
  std::string path() const {
    std::string out;
    for (std::size_t k = 0; k + 1 < frames_.size(); ++k) {
      const Frame& f = frames_[k];
      if (f.is_object) {
        out = json_path(out, f.key);
      } else {
        out = json_path(out, static_cast<std::size_t>(f.index));
      }
    }
    return out;
  }
  std::vector<Frame> frames_;
};

}  // namespace

std::string json_path(const std::string& base, const std::string& key) {
  return base.empty() ? key : base + "." + key;
}
std::string json_path(const std::string& base, std::size_t index) {
  return base + "[" + std::to_string(index) + "]";
}

nlohmann::json parse_strict_json(const std::string& text) {
  // The parser copies its callback; the guard itself is shared so that its position is
  // still known when the parser throws.
  auto guard = std::make_shared<DuplicateKeyGuard>();
  auto callback = [guard](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    return (*guard)(depth, event, parsed);
  };
  try {
    return nlohmann::json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const nlohmann::json::out_of_range& e) {
    // A number too large for a double ("1e999"): no position from nlohmann, so use ours.
    std::string what = e.what();
    const auto close = what.find("] ");
    throw InvalidInput(guard->where(), close == std::string::npos ? what : what.substr(close + 2));
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann says "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
    std::string what = e.what();
    const std::string marker = "parse error at ";
    auto at = what.find(marker);
    if (at != std::string::npos) {
      what = what.substr(at + marker.size());
      auto colon = what.find(": ");
      if (colon != std::string::npos) {
        throw InvalidInput(what.substr(0, colon), "invalid JSON: " + what.substr(colon + 2));
      }
    }
    throw InvalidInput("", "invalid JSON: " + what);
  }
}

std::string read_text_file(const std::string& file, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InvalidInput(file, "cannot open the file");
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

ObjectReader::ObjectReader(const nlohmann::json& value, std::string path)
    : value_(value), path_(std::move(path)) {
  if (!value_.is_object()) {
    throw InvalidInput(path_.empty() ? "(top)" : path_, std::string("must be an object, got ") + type_name(value_));
  }
}

const nlohmann::json& ObjectReader::required(const std::string& key) {
  auto it = value_.find(key);
  if (it == value_.end()) throw InvalidInput(path_of(key), "is required but missing");
  read_.insert(key);
  return *it;
}

const nlohmann::json* ObjectReader::optional(const std::string& key) {
  auto it = value_.find(key);
  if (it == value_.end()) return nullptr;
  read_.insert(key);
  return &*it;
}

std::string ObjectReader::required_string(const std::string& key) {
  return json_string(required(key), path_of(key));
}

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
    throw InvalidInput(path_of(key), "must lie in [" + std::to_string(min) + ", " + std::to_string(max) +
                                         "], got " + describe_number(x));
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
    if (!read_.count(it.key())) throw InvalidInput(path_of(it.key()), "unknown key");
  }
}

}  // namespace platoon
