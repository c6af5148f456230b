#pragma once
/// How figures are written wherever a result is reported (solution JSON, CSV cells), so
/// that every solver's report reads the same.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/game.hpp"

namespace platoon {

/// The shortest decimal text that reads back as exactly `x` ("0.2", "84", "1e-05").
std::string format_number(double x);
/// A count held in a double, as a whole number ("43", not "43.0"); above 2^53 in the
/// shortest exact decimal form of the double.
std::string format_count(double count);
/// The same count as a JSON number: an integer up to 2^64, a double beyond.
nlohmann::ordered_json count_json(double count);
/// An exact product of whole numbers of any size, in decimal: counts of equilibria multiply
/// over independent sub-games and pass 2^64 at hub scale.
class ExactCount {
 public:
  explicit ExactCount(std::uint64_t value = 1);
  void multiply(std::uint64_t factor);
  void multiply(const ExactCount& factor);
  void add(const ExactCount& term);
  /// The nearest double (inf past its range).
  double approximate() const;
  bool is_zero() const { return limbs_.size() == 1 && limbs_[0] == 0; }
  /// Decimal digits.
  std::string text() const;
  /// True when the count fits in 64 bits (then value() is it).
  bool fits() const { return limbs_.size() <= 2; }
  std::uint64_t value() const;

 private:
  std::vector<std::uint32_t> limbs_;  // base 2^32, least significant first
};

/// The count as a JSON number when it fits in 64 bits, as a string of its digits beyond
/// (JSON readers lose precision past 2^53 or 2^64; the string never does).
nlohmann::ordered_json count_json(const ExactCount& count);

/// `departures`: one member per vehicle, keyed by id, in file order.
nlohmann::ordered_json departures_json(const Game& game, const Profile& profile);

/// Appends a member whose key is known to be new. ordered_json looks keys up linearly,
/// which makes `object[key] = value` quadratic over 100,000 vehicle ids.
void append_member(nlohmann::ordered_json& object, const std::string& key, nlohmann::ordered_json value);

}  // namespace platoon
