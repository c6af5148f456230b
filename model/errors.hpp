#pragma once
/// Errors raised for bad input. Bugs are not reported through these types.

#include <stdexcept>
#include <string>

namespace platoon {

/// A rejected input: `path` names where (a JSON path such as `vehicles[3].window`,
/// or `line 4, column 7` for a syntax error) and `reason` says what is wrong.
class InvalidInput : public std::runtime_error {
 public:
  InvalidInput(std::string path, std::string reason)
      : std::runtime_error(path.empty() ? reason : path + ": " + reason),
        path_(std::move(path)),
        reason_(std::move(reason)) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_;
  std::string reason_;
};

}  // namespace platoon
