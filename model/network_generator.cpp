#include "model/network_generator.hpp"

#include <cmath>

#include "model/errors.hpp"
#include "model/generator.hpp"

namespace platoon {

NetworkInstance generate_corridor(const CorridorOptions& options) {
  if (options.hubs < 2) throw InvalidInput("--hubs", "a corridor needs at least 2 hubs");
  if (options.trucks < 1) throw InvalidInput("--trucks", "needs at least 1 truck");
  if (!(options.window >= 0) || !(options.max_wait >= 0) || !(options.day >= 0))
    throw InvalidInput("--window", "window, wait and day must be >= 0");
  Rng rng(options.seed);
  NetworkInstance out;
  out.name = "corridor-h" + std::to_string(options.hubs) + "-n" + std::to_string(options.trucks) + "-s" +
             std::to_string(options.seed);
  for (int h = 1; h <= options.hubs; ++h) out.network.add_node("h" + std::to_string(h), true);
  for (int h = 1; h < options.hubs; ++h) {
    const double length = std::round(rng.uniform(options.min_length, options.max_length));
    // Whole seconds: sums of travel times are exact, so trucks that leave a hub together
    // and those that meet there agree on every time to the bit.
    const double time = std::max(1.0, std::round(length / options.speed));
    out.network.add_edge("h" + std::to_string(h), "h" + std::to_string(h + 1), length, time);
  }
  out.saving = std::make_shared<FollowerSaving>(options.kp);
  out.deviation = std::make_shared<LinearDeviation>(options.kt);
  out.waiting_cost = options.waiting_cost;
  for (int k = 0; k < options.trucks; ++k) {
    NetworkTruck t;
    t.id = std::to_string(k + 1);
    t.origin = static_cast<int>(rng.below(static_cast<std::uint64_t>(options.hubs - 1)));
    t.destination = t.origin + 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(options.hubs - 1 - t.origin)));
    for (int e = t.origin; e < t.destination; ++e) t.route.push_back(e);
    t.preferred = rng.uniform(0, options.day);
    t.earliest = t.preferred - options.window;
    t.latest = t.preferred + options.window;
    t.max_wait = options.max_wait;
    out.trucks.push_back(std::move(t));
  }
  return out;
}

}  // namespace platoon
