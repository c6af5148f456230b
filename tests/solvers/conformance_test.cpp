// The registry's conformance suite: every registered solver, on every shipped instance and
// on random small games, against what `evaluate` recomputes and a brute force. A new
// solver is covered by registering it; nothing here names a solver.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/registry.hpp"
#include "solvers/solution_json.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

namespace fs = std::filesystem;

std::vector<std::pair<std::string, Game>> shipped_instances() {
  std::vector<std::pair<std::string, Game>> out;
  for (const auto& entry : fs::directory_iterator(fs::path(PLATOON_SOURCE_DIR) / "instances")) {
    if (entry.path().extension() == ".json")
      out.emplace_back(entry.path().filename().string(), load_instance(entry.path().string()));
  }
  return out;
}

struct Truth {
  double optimum = -1e308;
  double max_potential = -1e308;
};

Truth brute_force(const Game& game) {
  Truth t;
  for (long long code = 0; code < testing::profile_count(game); ++code) {
    const Evaluation ev = evaluate(game, testing::decode_profile(game, code));
    t.optimum = std::max(t.optimum, ev.welfare);
    t.max_potential = std::max(t.max_potential, ev.potential);
  }
  return t;
}

/// Whether `s` is an NE of the game the solver plays: the vehicles' (every vehicle alone),
/// or the fleets' (no fleet gains by any joint change of its trucks: brute force over the
/// joint actions where they are few, the exact fleet response otherwise).
bool is_equilibrium(const SolverEntry& solver, const Game& game, const Profile& s) {
  if (!solver.fleet_players) return improvements(game, s).empty();
  return testing::fleet_equilibrium(game, s);
}

/// What every solver's result must satisfy, whatever the solver.
void check_result(const SolverEntry& solver, const Game& game, const Result& r, const std::string& where) {
  SCOPED_TRACE(solver.name + " on " + where);
  game.check_profile(r.profile);
  EXPECT_EQ(r.status == Status::limit_reached, r.stop != StopReason::none) << to_string(r.stop) << " " << r.message;
  if (r.status == Status::limit_reached) {
    EXPECT_FALSE(r.message.empty());
  }
  if (r.status == Status::optimal) {
    EXPECT_TRUE(solver.exact);
  }
  if (r.status == Status::equilibrium || (solver.profile_is_equilibrium && r.status != Status::limit_reached)) {
    EXPECT_TRUE(is_equilibrium(solver, game, r.profile)) << "the returned profile is not an NE";
  }
  if (r.report) {
    for (const Profile& s : r.report->claimed_equilibria()) EXPECT_TRUE(is_equilibrium(solver, game, s));
    EXPECT_EQ(r.report->csv_cells(game).size(), solver.csv_columns.size());
  }
  const Evaluation ev = evaluate(game, r.profile);
  if (r.bound) {
    ASSERT_NE(solver.maximises, Maximises::nothing) << "a bound on nothing";
    const double value = solver.maximises == Maximises::welfare ? ev.welfare : ev.potential;
    EXPECT_GE(*r.bound + 1e-9, value);
    if (r.status == Status::optimal) {
      EXPECT_NEAR(*r.bound, value, 1e-7 * std::max(1.0, std::abs(value)));
    }
  }
  // The solution file reads back to the same profile, and its figures are evaluate()'s.
  const auto json = solution_to_json(game, solver.name, r, true);
  EXPECT_EQ(parse_solution_profile(game, json.dump()), r.profile);
  EXPECT_EQ(json["welfare"].get<double>(), ev.welfare);
  EXPECT_EQ(json["potential"].get<double>(), ev.potential);
  EXPECT_EQ(json["status"], to_string(r.status));
}

TEST(Conformance, EverySolverOnEveryShippedInstance) {
  const auto instances = shipped_instances();
  ASSERT_GE(instances.size(), 5u) << "instances/ lost its files";
  for (const SolverEntry& solver : registered_solvers()) {
    for (const auto& [name, game] : instances) {
      const Result r = solver.solve(game, Options{});
      EXPECT_NE(r.status, Status::limit_reached) << solver.name << " on " << name << ": " << r.message;
      check_result(solver, game, r, name);
    }
  }
}

TEST(Conformance, EverySolverOnRandomSmallGamesAgainstBruteForce) {
  Rng rng(777);
  int games = 0;                        // games small enough for the brute force
  std::map<std::string, int> compared;  // per maximiser: optima checked against it
  for (int g = 0; g < 60; ++g) {
    const Game game(testing::random_small_instance(rng, 6, 7));
    if (testing::profile_count(game) > 20000) continue;
    ++games;
    const Truth truth = brute_force(game);
    for (const SolverEntry& solver : registered_solvers()) {
      const Result r = solver.solve(game, Options{});
      check_result(solver, game, r, "random game " + std::to_string(g));
      // Without limits an exact solver finishes, so it must prove its answer: one that
      // stopped early (or said less than optimal) would otherwise skip the comparison.
      if (solver.exact) {
        EXPECT_EQ(r.status, Status::optimal) << solver.name << " game " << g << ": " << r.message;
      }
      if (solver.maximises == Maximises::nothing) continue;
      const Evaluation ev = evaluate(game, r.profile);
      if (solver.maximises == Maximises::welfare) {
        EXPECT_NEAR(ev.welfare, truth.optimum, 1e-9) << solver.name << " game " << g;
      }
      if (solver.maximises == Maximises::potential) {
        EXPECT_NEAR(ev.potential, truth.max_potential, 1e-9) << solver.name << " game " << g;
      }
      ++compared[solver.name];
    }
  }
  // The seed draws 60 games, of which these many are small enough; a change of the draw
  // that left fewer would check less than it says.
  EXPECT_GE(games, 40);
  int maximisers = 0;
  for (const SolverEntry& solver : registered_solvers()) {
    if (solver.maximises == Maximises::nothing) continue;
    ++maximisers;
    EXPECT_EQ(compared[solver.name], games) << solver.name;
  }
  EXPECT_GE(maximisers, 2) << "optimum and potential-max are registered";
}

TEST(Conformance, NodeLimitsHold) {
  // Large enough that every solver needs more than two nodes (sweeps for the dynamics).
  const Game game = testing::paper_game(40, 3000, 3);
  for (const SolverEntry& solver : registered_solvers()) {
    Options options;
    options.limits.nodes = 2;
    const Result r = solver.solve(game, options);
    check_result(solver, game, r, "a node limit of 2");
    EXPECT_LE(r.stats.nodes, 2) << solver.name;
    EXPECT_EQ(r.status, Status::limit_reached) << solver.name;
    EXPECT_EQ(r.stop, StopReason::node_limit) << solver.name;
  }
}

TEST(Conformance, ExpiredTimeAndCancelStopEverySolver) {
  const Game game = testing::paper_game(40, 3000, 3);
  for (const SolverEntry& solver : registered_solvers()) {
    Options expired;
    expired.limits.time_seconds = 1e-9;
    const Result late = solver.solve(game, expired);
    check_result(solver, game, late, "an expired time limit");
    EXPECT_EQ(late.stop, StopReason::time_limit) << solver.name;
    std::atomic<bool> cancel{true};
    Hooks hooks;
    hooks.cancel = &cancel;
    const Result cut = solver.solve(game, Options{}, hooks);
    check_result(solver, game, cut, "a set cancel flag");
    EXPECT_EQ(cut.stop, StopReason::cancelled) << solver.name;
  }
}

TEST(Conformance, MemoryLimitHolds) {
  // Far below what the process already holds: every solver must stop, not run on. Memory
  // is polled every 5 ms, so a solve shorter than that cannot be stopped for memory (nor
  // allocate much): the game takes every solver longer, but the fastest (the cooperative
  // local search, about 5 ms here) may finish first. Such a solve must have been that
  // short, and every other solver must stop for memory.
  const Game game = testing::paper_game(20000, 100 * 86400, 1);
  int stopped = 0;
  for (const SolverEntry& solver : registered_solvers()) {
    Options tiny;
    tiny.limits.memory_bytes = 4096;
    const Result r = solver.solve(game, tiny);
    check_result(solver, game, r, "a 4 KiB memory limit");
    if (r.stop == StopReason::memory_limit) {
      ++stopped;
    } else {
      EXPECT_EQ(r.stop, StopReason::none) << solver.name;
      EXPECT_LT(r.stats.seconds, 0.010) << solver.name << " ran past two memory polls without stopping";
    }
  }
  EXPECT_GE(stopped, static_cast<int>(registered_solvers().size()) - 1);
}

/// Values that each option's table forbids: another type, and just outside its range.
std::vector<OptionValue> forbidden_values(const OptionSpec& o) {
  using Type = OptionSpec::Type;
  switch (o.type) {
    case Type::boolean:
      return {std::string("yes"), std::int64_t{1}};
    case Type::integer:
      return {std::string("7"), true, std::int64_t(o.min) - 1, 1.5};
    case Type::real:
      return {std::string("7"), true, o.min - 1, std::nextafter(o.max, 1e308) * 2};
    case Type::choice:
      return {std::string("no-such-choice"), true};
    case Type::text:
      return {true, std::int64_t{3}};
  }
  return {};
}

TEST(Conformance, AStopWatchKeepsTheLimitThatStoppedIt) {
  // A stopped search that still asks for memory (or looks at the clock) must not have its
  // reason turned into another limit: the first one stopped it.
  StopWatch watch(Limits{0, 1, std::size_t{1} << 30}, nullptr);
  EXPECT_FALSE(watch.count_node());
  EXPECT_TRUE(watch.count_node());
  EXPECT_EQ(watch.reason(), StopReason::node_limit);
  EXPECT_TRUE(watch.would_exceed_memory(std::size_t{1} << 40));
  EXPECT_EQ(watch.reason(), StopReason::node_limit);
  EXPECT_TRUE(watch.should_stop());
  EXPECT_EQ(watch.reason(), StopReason::node_limit);
}

TEST(Conformance, BadOptionsAreRefusedByName) {
  const Game game = testing::paper_game(5, 300, 1);
  for (const SolverEntry& solver : registered_solvers()) {
    OptionValues unknown;
    unknown.set("no-such-option", true);
    try {
      solver.solve(game, Options{{}, false, unknown});
      ADD_FAILURE() << solver.name << " accepted an unknown option";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.path(), "no-such-option") << solver.name;
    }
    for (const OptionSpec& o : solver.options) {
      // Every default is itself valid.
      OptionValues defaults;
      defaults.set(o.name, o.default_value);
      EXPECT_NO_THROW(solver.resolve(defaults)) << solver.name << " " << o.name;
      for (const OptionValue& bad : forbidden_values(o)) {
        if (o.type == OptionSpec::Type::real && std::holds_alternative<double>(bad) &&
            !std::isfinite(std::get<double>(bad))) {
          continue;
        }
        OptionValues given;
        given.set(o.name, bad);
        try {
          solver.resolve(given);
          ADD_FAILURE() << solver.name << " accepted " << o.name << " = " << to_string(bad);
        } catch (const InvalidInput& e) {
          EXPECT_EQ(e.path(), o.name) << solver.name;
        }
      }
    }
  }
}

TEST(Conformance, RegistryNamesAndOptionTablesAreWellFormed) {
  for (const SolverEntry& e : registered_solvers()) {
    EXPECT_EQ(find_solver(e.name), &e);
    EXPECT_FALSE(e.description.empty()) << e.name;
    for (const OptionSpec& o : e.options) {
      EXPECT_FALSE(o.description.empty()) << e.name << " " << o.name;
      EXPECT_EQ(e.option(o.name), &o) << "option names are unique within " << e.name;
    }
  }
  EXPECT_EQ(find_solver("no-such-solver"), nullptr);
}

}  // namespace
}  // namespace platoon
