#pragma once
/// Random days of trucks on a corridor of hubs: the network game's first generator.

#include <cstdint>

#include "model/network_game.hpp"

namespace platoon {

struct CorridorOptions {
  int hubs = 10;              ///< h1 -> h2 -> ... -> hN, every node a hub
  int trucks = 1000;          ///< in a day
  double day = 86400;         ///< t_i ~ U(0, day)
  double window = 500;        ///< at the origin: [t_i - window, t_i + window]
  double max_wait = 600;      ///< seconds each truck may wait in all at later hubs
  double min_length = 50000;  ///< edge lengths U(min, max) metres, whole metres
  double max_length = 150000;
  double speed = 25;  ///< m/s: travel time length / speed, whole seconds
  double kp = 5e-5;
  double kt = 1.5e-2;
  double waiting_cost = 1.5e-2;  ///< $ per second waited at a hub
  std::uint64_t seed = 1;
};

/// A corridor day: each truck from a uniform hub to a uniform later one, on the corridor.
NetworkInstance generate_corridor(const CorridorOptions& options);

}  // namespace platoon
