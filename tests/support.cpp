#include "tests/support.hpp"

#include "model/evaluation.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "solvers/registry.hpp"

#include <memory>

namespace platoon::testing {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream l(line);
    while (std::getline(l, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    out.push_back(cells);
  }
  return out;
}

Instance random_small_instance(Rng& rng, int max_vehicles, int max_nodes) {
  const int nodes = 2 + static_cast<int>(rng.below(static_cast<std::uint64_t>(max_nodes - 1)));
  std::vector<RoadSegment> segments;
  for (int k = 1; k < nodes; ++k) {
    const auto parent = rng.below(static_cast<std::uint64_t>(k));
    // Lengths of a few whole kilometres plus a fraction, so that ties are rare but possible.
    segments.push_back({"n" + std::to_string(parent), "n" + std::to_string(k),
                        1000.0 * static_cast<double>(1 + rng.below(5)) + (rng.below(2) ? 0.0 : rng.uniform(0, 500))});
  }
  Instance inst;
  inst.name = "random-small";
  inst.network = RoadTree::build("n0", segments);
  if (rng.below(2) == 0) {
    inst.saving = std::make_shared<FollowerSaving>(1e-3 * (0.5 + rng.uniform()));
  } else {
    std::vector<double> table;
    const int k = 1 + static_cast<int>(rng.below(4));
    for (int j = 0; j < k; ++j) table.push_back(rng.below(4) == 0 ? 0.0 : 1e-3 * rng.uniform());
    inst.saving = std::make_shared<TableSaving>(table);
  }
  if (rng.below(2) == 0) {
    inst.deviation = std::make_shared<LinearDeviation>(rng.uniform(0.0, 0.2));
  } else {
    inst.deviation =
        std::make_shared<AsymmetricDeviation>(rng.below(4) == 0 ? 0.0 : rng.uniform(0.0, 0.2), rng.uniform(0.0, 0.3));
  }
  const int vehicles = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(max_vehicles)));
  for (int i = 0; i < vehicles; ++i) {
    Vehicle v;
    v.id = "x" + std::to_string(i);
    v.destination = inst.network.find_node("n" + std::to_string(1 + rng.below(static_cast<std::uint64_t>(nodes - 1))));
    v.preferred = 10.0 * static_cast<double>(rng.below(6));
    v.earliest = v.preferred - 10.0 * static_cast<double>(rng.below(4));
    v.latest = v.preferred + 10.0 * static_cast<double>(rng.below(4));
    inst.vehicles.push_back(v);
  }
  return inst;
}

Game paper_game(int vehicles, double alpha, std::uint64_t seed) {
  GeneratorOptions o;
  o.vehicles = vehicles;
  o.alpha = alpha;
  o.seed = seed;
  return Game(generate_instance(o));
}

Game game_from_json(const std::string& text) { return Game(parse_instance(text, "test")); }

long long profile_count(const Game& game) {
  long long total = 1;
  for (int i = 0; i < game.vehicle_count(); ++i) total *= game.action_count(i);
  return total;
}

Profile decode_profile(const Game& game, long long code) {
  Profile s(static_cast<std::size_t>(game.vehicle_count()));
  for (int i = 0; i < game.vehicle_count(); ++i) {
    s[static_cast<std::size_t>(i)] = game.first_slot(i) + static_cast<int>(code % game.action_count(i));
    code /= game.action_count(i);
  }
  return s;
}

double fleet_utility(const Game& game, const Players& players, int p, const Profile& s) {
  const Evaluation ev = evaluate(game, s);
  double total = 0;
  for (int i : players.members(p)) total += ev.utilities[static_cast<std::size_t>(i)];
  return total;
}

double brute_fleet_response(const Game& game, const Players& players, int p, const Profile& s, Profile& chosen) {
  const std::vector<int>& members = players.members(p);
  const double now = fleet_utility(game, players, p, s);
  // Joint actions in lexicographic order, the first truck most significant.
  std::vector<std::pair<Profile, double>> joint;
  Profile t = s;
  for (int i : members) t[static_cast<std::size_t>(i)] = game.first_slot(i);
  for (;;) {
    joint.emplace_back(t, fleet_utility(game, players, p, t));
    std::size_t j = members.size();
    while (j > 0) {
      const int i = members[j - 1];
      int& slot = t[static_cast<std::size_t>(i)];
      if (slot < game.last_slot(i)) {
        ++slot;
        break;
      }
      slot = game.first_slot(i);
      --j;
    }
    if (j == 0) break;
  }
  double best = now;
  for (const auto& [profile, value] : joint) best = std::max(best, value);
  chosen = s;
  if (!(best > now + kTolerance)) return best;
  // The rule's order: departures as (slot, truck) pairs in time order, compared
  // lexicographically.
  std::vector<std::pair<int, int>> earliest;
  for (const auto& [profile, value] : joint) {
    if (value < best - kTolerance) continue;
    std::vector<std::pair<int, int>> departures;
    for (int i : members) departures.emplace_back(profile[static_cast<std::size_t>(i)], i);
    std::sort(departures.begin(), departures.end());
    if (earliest.empty() || departures < earliest) {
      earliest = departures;
      chosen = profile;
    }
  }
  return best;
}

bool fleet_equilibrium(const Game& game, const Profile& s) {
  const Players players = Players::by_fleet(game);
  for (int p = 0; p < players.count(); ++p) {
    Profile chosen;
    if (brute_fleet_response(game, players, p, s, chosen) > fleet_utility(game, players, p, s) + kTolerance)
      return false;
  }
  return true;
}

bool has_engine(const std::string& name) {
  const SolverEntry* optimum = find_solver("optimum");
  const OptionSpec* engine = optimum ? optimum->option("engine") : nullptr;
  if (engine == nullptr) return false;
  return std::find(engine->choices.begin(), engine->choices.end(), name) != engine->choices.end();
}

}  // namespace platoon::testing
