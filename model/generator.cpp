#include "model/generator.hpp"

#include <cmath>
#include <map>
#include <sstream>

#include "model/errors.hpp"

namespace platoon {

Rng::Rng(std::uint64_t seed) : engine_(seed) {}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::uint64_t Rng::below(std::uint64_t n) {
  const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
  std::uint64_t x = next();
  while (x >= limit) x = next();
  return x % n;
}

std::vector<RoadSegment> paper_road_segments() {
  return {{"v1", "v2", 80000},  {"v2", "v3", 80000},  {"v3", "v4", 120000},  {"v3", "v5", 160000},
          {"v2", "v6", 80000},  {"v6", "v7", 80000},  {"v6", "v8", 80000},   {"v8", "v9", 20000},
          {"v8", "v10", 20000}, {"v8", "v11", 24000}, {"v10", "v12", 24000}, {"v10", "v13", 24000}};
}

namespace {

std::string number_label(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

}  // namespace

Instance generate_instance(const GeneratorOptions& o) {
  if (o.vehicles < 1 || static_cast<std::size_t>(o.vehicles) > kMaxVehicles) {
    throw InvalidInput("--vehicles",
                       "must be in [1, " + std::to_string(kMaxVehicles) + "], got " + std::to_string(o.vehicles));
  }
  if (!(o.alpha >= 0) || !(o.alpha <= 1e9)) throw InvalidInput("--alpha", "must be in [0, 1e9]");
  if (!(o.window >= 0) || !(o.window <= 1e9)) throw InvalidInput("--window", "must be in [0, 1e9]");
  if (o.network == "random" && o.nodes > 10'000'000) throw InvalidInput("--nodes", "must be at most 10000000");
  if (o.fleets < 0 || static_cast<std::size_t>(o.fleets) > kMaxVehicles) {
    throw InvalidInput("--fleets", "must be in [0, " + std::to_string(kMaxVehicles) + "]");
  }
  Rng rng(o.seed);
  std::vector<RoadSegment> segments;
  if (o.network == "paper") {
    segments = paper_road_segments();
  } else if (o.network == "random") {
    if (o.nodes < 2) throw InvalidInput("--nodes", "a random tree needs at least 2 nodes");
    if (!(o.min_length > 0) || !(o.max_length >= o.min_length)) throw InvalidInput("lengths", "need 0 < min <= max");
    segments.reserve(static_cast<std::size_t>(o.nodes) - 1);
    for (int k = 1; k < o.nodes; ++k) {
      const auto parent = rng.below(static_cast<std::uint64_t>(k));
      segments.push_back(
          {"v" + std::to_string(parent + 1), "v" + std::to_string(k + 1), rng.uniform(o.min_length, o.max_length)});
    }
  } else {
    throw InvalidInput("--network", "unknown network \"" + o.network + "\" (expected paper or random)");
  }

  Instance instance;
  instance.network = RoadTree::build("v1", segments);
  instance.saving = std::make_shared<FollowerSaving>(o.kp);
  instance.deviation = std::make_shared<LinearDeviation>(o.kt);
  std::ostringstream name;
  name << o.network << "-n" << o.vehicles << "-a" << number_label(o.alpha) << "-s" << o.seed;
  instance.name = name.str();
  const auto destinations = static_cast<std::uint64_t>(instance.network.node_count() - 1);
  instance.vehicles.reserve(static_cast<std::size_t>(o.vehicles));
  for (int i = 0; i < o.vehicles; ++i) {
    Vehicle v;
    v.id = std::to_string(i + 1);
    // Node names are "v1".."vK"; node index k+1 in name order is not the tree's index,
    // so pick by name to stay independent of how the tree numbers its nodes.
    v.destination = instance.network.find_node("v" + std::to_string(rng.below(destinations) + 2));
    v.preferred = o.alpha * rng.uniform();
    v.earliest = v.preferred - o.window;
    v.latest = v.preferred + o.window;
    instance.vehicles.push_back(std::move(v));
  }
  if (o.fleets > 0) assign_fleets(instance, o.fleets, o.fleet_split, o.fleet_shares, o.seed);
  return instance;
}

void assign_fleets(Instance& instance, int k, const std::string& split, const std::vector<double>& shares,
                   std::uint64_t seed) {
  if (k < 1) throw InvalidInput("--fleets", "must be at least 1");
  if (split != "uniform" && split != "destination" && split != "shares") {
    throw InvalidInput("--fleet-split", "expected uniform, destination or shares, got \"" + split + "\"");
  }
  if (split == "shares" && shares.size() != static_cast<std::size_t>(k)) {
    throw InvalidInput("--fleet-split", "shares needs one share per owner");
  }
  Rng rng(seed * 1000003ULL + static_cast<std::uint64_t>(k) * 7919ULL + 17);
  const auto name = [](std::uint64_t j) { return "F" + std::to_string(j + 1); };
  if (split == "destination") {
    std::map<int, std::string> owner;
    for (Vehicle& v : instance.vehicles) {
      auto [it, fresh] = owner.try_emplace(v.destination);
      if (fresh) it->second = name(rng.below(static_cast<std::uint64_t>(k)));
      v.fleet = it->second;
    }
  } else if (split == "shares") {
    double total = 0;
    for (double share : shares) total += share;
    for (Vehicle& v : instance.vehicles) {
      double u = rng.uniform() * total;
      std::size_t j = 0;
      while (j + 1 < shares.size() && u >= shares[j]) u -= shares[j++];
      v.fleet = name(j);
    }
  } else {
    for (Vehicle& v : instance.vehicles) v.fleet = name(rng.below(static_cast<std::uint64_t>(k)));
  }
  instance.name += "-f" + std::to_string(k);
}

}  // namespace platoon
