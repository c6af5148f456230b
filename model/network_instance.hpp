#pragma once
/// The network game's instance file, `platoon-network/1` (docs/explanation/network-game.md):
/// read as strictly as `platoon-instance/1`, every error naming its JSON path.

#include <string>

#include "model/network_game.hpp"

namespace platoon {

/// Parses a `platoon-network/1` document; `default_name` when it has no `name`. Throws
/// InvalidInput naming the JSON path and the reason.
NetworkInstance parse_network_instance(const std::string& text, const std::string& default_name);

/// Reads and parses a file; errors are prefixed with the file's name.
NetworkInstance load_network_instance(const std::string& file);

/// The instance as `platoon-network/1` JSON text (round-trip precision; every route written).
std::string network_instance_to_json(const NetworkInstance& instance);

}  // namespace platoon
