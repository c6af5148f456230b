#pragma once
/// Numbers as users read them: the shortest decimal text that reads back exactly.

#include <charconv>
#include <string>

namespace platoon {

/// "0.2", "84", "1e-05": std::to_chars' shortest round-trip form.
inline std::string shortest_text(double x) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, x).ptr;
  return std::string(buffer, end);
}

}  // namespace platoon
