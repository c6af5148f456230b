#pragma once
/// How figures are written wherever a result is reported (solution JSON, CSV cells), so
/// that every solver's report reads the same.

#include <nlohmann/json.hpp>
#include <string>

#include "model/game.hpp"

namespace platoon {

/// The shortest decimal text that reads back as exactly `x` ("0.2", "84", "1e-05").
std::string format_number(double x);
/// A count held in a double, as a whole number ("43", not "43.0"); above 2^53 in the
/// shortest exact decimal form of the double.
std::string format_count(double count);
/// The same count as a JSON number: an integer up to 2^64, a double beyond.
nlohmann::ordered_json count_json(double count);
/// `departures`: one member per vehicle, keyed by id, in file order.
nlohmann::ordered_json departures_json(const Game& game, const Profile& profile);

/// Appends a member whose key is known to be new. ordered_json looks keys up linearly,
/// which makes `object[key] = value` quadratic over 100,000 vehicle ids.
void append_member(nlohmann::ordered_json& object, const std::string& key, nlohmann::ordered_json value);

}  // namespace platoon
