#pragma once
/// An instance of the platoon matching game as read from a file (SPEC §3).

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "model/deviation_cost.hpp"
#include "model/errors.hpp"
#include "model/road_tree.hpp"
#include "model/saving_model.hpp"

namespace platoon {

struct Vehicle {
  std::string id;
  int destination = -1;  ///< node of the road tree, never the root
  double preferred = 0;  ///< t_i, seconds
  double earliest = 0;   ///< lo_i
  double latest = 0;     ///< hi_i
  std::string fleet;     ///< owner; empty: a fleet of its own
};

struct Instance {
  std::string name;
  RoadTree network;
  std::shared_ptr<const SavingModel> saving;
  std::shared_ptr<const DeviationCost> deviation;
  std::vector<Vehicle> vehicles;
};

/// Largest instance file the loader reads, and most vehicles it accepts.
inline constexpr std::size_t kMaxInstanceBytes = std::size_t{512} << 20;
inline constexpr std::size_t kMaxVehicles = 5'000'000;

/// Parses an instance (`platoon-instance/1`). `default_name` is used when the file has no
/// `name`. Throws InvalidInput naming the JSON path and the reason.
Instance parse_instance(const std::string& text, const std::string& default_name);

/// An instance's `network` object (`origin`, `edges`), by the same rules wherever it
/// appears (instance files, search configs); errors name `network...`.
RoadTree parse_network(const nlohmann::json& value);

/// The `saving` and `deviation` objects of an instance, read by the same rules wherever
/// they appear (instance files, study configs); errors name `path`.
std::shared_ptr<const SavingModel> parse_saving_model(const nlohmann::json& value, const std::string& path);
std::shared_ptr<const DeviationCost> parse_deviation_cost(const nlohmann::json& value, const std::string& path);

/// The most a vehicle may save or pay, in dollars. Beyond it, doubles no longer resolve
/// the 1e-9 tolerance (their spacing near 1e6 is 1.2e-10) and sums can overflow.
inline constexpr double kMaxVehicleDollars = 1e6;

/// Refuses an instance whose figures could leave the range where they are exact to the
/// tolerance: the largest saving a vehicle can make (max f times its path length) and the
/// largest deviation cost it can pay (at an end of its window) must be at most
/// kMaxVehicleDollars. InvalidInput names the model's key, the vehicle and the figure.
/// parse_instance calls it; so does whatever builds instances otherwise (the study).
void check_magnitudes(const Instance& instance);

/// Reads and parses a file; the default name is the file name without `.json`.
Instance load_instance(const std::string& file);

/// What every loader does: reads `file` (`-`: standard input) within kMaxInstanceBytes and
/// calls parse(text, default name: the file's stem, or "stdin"), an InvalidInput then
/// prefixed with the file's name.
template <class Parse>
auto load_file_with(const std::string& file, Parse parse);

/// The instance as `platoon-instance/1` JSON text (round-trip precision).
std::string instance_to_json(const Instance& instance);

class ObjectReader;

/// The readers every file of trucks shares (`platoon-instance/1`, `platoon-network/1`).
/// The non-empty list at `key` of `top`, at most kMaxVehicles long (`noun`: "vehicle").
const nlohmann::json& read_truck_list(ObjectReader& top, const std::string& key, const std::string& noun);
/// The member `id` of entry k of the list `key`: non-empty and not taken before (`seen`).
std::string read_unique_id(ObjectReader& entry, const std::string& key, std::size_t k,
                           std::unordered_map<std::string, std::size_t>& seen);
/// `preferred` and `window` [earliest, latest] holding it.
void read_preferred_window(ObjectReader& entry, double& preferred, double& earliest, double& latest);

/// A file's text (`-`: standard input), at most kMaxInstanceBytes; InvalidInput naming it.
std::string read_instance_text(const std::string& file);
/// The default name of a file's instance: its stem, or "stdin" for `-`.
std::string default_instance_name(const std::string& file);
/// `file: path` for an error found inside the file.
InvalidInput error_in_file(const std::string& file, const InvalidInput& e);

template <class Parse>
auto load_file_with(const std::string& file, Parse parse) {
  const std::string text = read_instance_text(file);
  try {
    return parse(text, default_instance_name(file));
  } catch (const InvalidInput& e) {
    throw error_in_file(file, e);
  }
}

}  // namespace platoon
