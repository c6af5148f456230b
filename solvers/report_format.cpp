#include "solvers/report_format.hpp"

#include "model/number_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace platoon {

std::string format_number(double x) { return shortest_text(x); }

std::string format_count(double count) {
  if (count >= 0 && count < 9007199254740992.0 && count == std::floor(count)) {
    return std::to_string(static_cast<std::uint64_t>(count));
  }
  return format_number(count);
}

nlohmann::ordered_json count_json(double count) {
  if (count >= 0 && count < 18446744073709551616.0 && count == std::floor(count)) {
    return static_cast<std::uint64_t>(count);
  }
  return count;
}

void append_member(nlohmann::ordered_json& object, const std::string& key, nlohmann::ordered_json value) {
  using Json = nlohmann::ordered_json;
  auto& members = static_cast<std::vector<std::pair<const std::string, Json>>&>(object.get_ref<Json::object_t&>());
  members.emplace_back(key, std::move(value));
}

nlohmann::ordered_json departures_json(const Game& game, const Profile& profile) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (int i = 0; i < game.vehicle_count(); ++i) {
    append_member(out, game.vehicle(i).id, game.slot_time(profile[static_cast<std::size_t>(i)]));
  }
  return out;
}

}  // namespace platoon
