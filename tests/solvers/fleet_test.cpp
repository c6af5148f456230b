// Fleet owners as players: the exact fleet best response, fleet best-response dynamics and
// the fleet NE set against brute force over joint actions; one truck per fleet against the
// vehicle game; one fleet owning every truck against the social optimum.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/fleet/fleet.hpp"
#include "solvers/fleet/fleet_response.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

using testing::brute_fleet_response;
using testing::fleet_utility;

StopWatch unlimited() { return StopWatch(Limits{0, 0, std::size_t{8} << 30}, nullptr); }

/// A small random game whose trucks belong to 1..fleets owners at random.
Game fleet_game(Rng& rng, int max_vehicles, int fleets) {
  Instance inst = testing::random_small_instance(rng, max_vehicles, 7);
  for (Vehicle& v : inst.vehicles) v.fleet = "f" + std::to_string(rng.below(static_cast<std::uint64_t>(fleets)));
  return Game(std::move(inst));
}

Profile random_profile(const Game& game, Rng& rng) {
  Profile s(static_cast<std::size_t>(game.vehicle_count()));
  for (int i = 0; i < game.vehicle_count(); ++i)
    s[static_cast<std::size_t>(i)] = game.first_slot(i) + static_cast<int>(rng.below(game.action_count(i)));
  return s;
}

const SolverEntry& solver(const std::string& name) { return require_solver(name, "test"); }

/// The fleet-level NE by brute force over all profiles.
std::set<Profile> brute_fleet_equilibria(const Game& game) {
  std::set<Profile> out;
  for (long long code = 0; code < testing::profile_count(game); ++code) {
    const Profile s = testing::decode_profile(game, code);
    if (testing::fleet_equilibrium(game, s)) out.insert(s);
  }
  return out;
}

std::set<Profile> listed(const Result& r) {
  std::set<Profile> out;
  for (const Equilibrium& e : r.report_as<EquilibriumSummary>()->equilibria) out.insert(e.profile);
  return out;
}

class FleetResponseTest : public ::testing::TestWithParam<bool> {};

// Plain bounds, and (the parameter) the Lagrangian prices forced on every program.
TEST_P(FleetResponseTest, MatchesBruteForceOverJointActions) {
  Rng rng(41);
  int moved = 0, checked = 0;
  for (int g = 0; g < 150; ++g) {
    const Game game = fleet_game(rng, 7, 1 + static_cast<int>(rng.below(3)));
    const Players players = Players::by_fleet(game);
    FleetResponder responder(game, players);
    if (GetParam()) responder.set_pricing_from(0);
    for (int trial = 0; trial < 4; ++trial) {
      const Profile s = random_profile(game, rng);
      GameState state(game, s);
      for (int p = 0; p < players.count(); ++p) {
        long long joint = 1;
        for (int i : players.members(p)) joint *= game.action_count(i);
        if (joint > 5000) continue;
        Profile chosen;
        const double best = brute_fleet_response(game, players, p, s, chosen);
        StopWatch watch = unlimited();
        const auto r = responder.respond(state, p, watch);
        ASSERT_TRUE(r.has_value());
        SCOPED_TRACE("game " + std::to_string(g) + " fleet " + players.name(p));
        EXPECT_NEAR(r->current, fleet_utility(game, players, p, s), 1e-9);
        EXPECT_EQ(r->moved, best > r->current + kTolerance);
        if (r->moved) {
          EXPECT_NEAR(r->value, best, 1e-9);
        }
        for (std::size_t j = 0; j < players.members(p).size(); ++j)
          EXPECT_EQ(r->slots[j], chosen[static_cast<std::size_t>(players.members(p)[j])]);
        moved += r->moved ? 1 : 0;
        ++checked;
      }
    }
  }
  // The check must have seen both answers many times.
  EXPECT_GT(moved, 100);
  EXPECT_GT(checked - moved, 100);
}
INSTANTIATE_TEST_SUITE_P(Bounds, FleetResponseTest, ::testing::Values(false, true));

TEST(FleetResponse, OneTruckFleetsAnswerAsVehicles) {
  Rng rng(5);
  for (int g = 0; g < 40; ++g) {
    const Game game(testing::random_small_instance(rng, 6, 7));
    const Players players = Players::by_fleet(game);
    ASSERT_TRUE(players.one_vehicle_each());
    FleetResponder responder(game, players);
    const Profile s = random_profile(game, rng);
    GameState state(game, s);
    for (int i = 0; i < game.vehicle_count(); ++i) {
      StopWatch watch = unlimited();
      Profile chosen;
      brute_fleet_response(game, players, i, s, chosen);
      EXPECT_EQ(responder.respond(state, i, watch)->slots.front(), chosen[static_cast<std::size_t>(i)]);
    }
  }
}

TEST(FleetGame, OneTruckPerFleetIsTheVehicleGame) {
  Rng rng(17);
  for (int g = 0; g < 40; ++g) {
    const Game game(testing::random_small_instance(rng, 6, 7));
    const Result brd = solver("best-response").solve(game, Options{});
    const Result fbr = solver("fleet-best-response").solve(game, Options{});
    EXPECT_EQ(fbr.status, Status::equilibrium);
    EXPECT_EQ(fbr.profile, brd.profile);
    EXPECT_EQ(fbr.stats.rounds, brd.stats.rounds);
    EXPECT_EQ(fbr.stats.moves, brd.stats.moves);
    const Result en = solver("enumerate").solve(game, Options{});
    const Result fen = solver("fleet-enumerate").solve(game, Options{});
    ASSERT_EQ(fen.status, Status::optimal);
    EXPECT_EQ(listed(fen), listed(en)) << "game " << g;
    const auto* a = en.report_as<EquilibriumSummary>();
    const auto* b = fen.report_as<EquilibriumSummary>();
    EXPECT_EQ(a->exact_count.text(), b->exact_count.text());
    EXPECT_EQ(a->price_of_anarchy, b->price_of_anarchy);
    EXPECT_EQ(a->price_of_stability, b->price_of_stability);
  }
}

TEST(FleetGame, OneFleetOwningEveryTruckPlaysTheSocialOptimum) {
  Rng rng(23);
  int games = 0;
  for (int g = 0; g < 30; ++g) {
    const Game game = fleet_game(rng, 5, 1);
    if (testing::profile_count(game) > 3000) continue;
    ++games;
    double optimum = -1e308;
    for (long long code = 0; code < testing::profile_count(game); ++code)
      optimum = std::max(optimum, evaluate(game, testing::decode_profile(game, code)).welfare);
    std::set<Profile> optima;
    for (long long code = 0; code < testing::profile_count(game); ++code) {
      const Profile s = testing::decode_profile(game, code);
      if (evaluate(game, s).welfare >= optimum - kTolerance) optima.insert(s);
    }
    const Result fen = solver("fleet-enumerate").solve(game, Options{});
    EXPECT_EQ(listed(fen), optima) << "game " << g;
    EXPECT_NEAR(*fen.report_as<EquilibriumSummary>()->price_of_anarchy, 1.0, 1e-9);
    const Result fbr = solver("fleet-best-response").solve(game, Options{});
    EXPECT_NEAR(evaluate(game, fbr.profile).welfare, optimum, 1e-9);
    EXPECT_LE(fbr.stats.rounds, 2);
  }
  EXPECT_EQ(games, 30);  // every draw of five trucks is small enough: all were checked
}

TEST(FleetGame, EnumerationFindsExactlyTheBruteForceFleetEquilibria) {
  Rng rng(99);
  int games = 0, multi = 0;
  for (int g = 0; g < 120; ++g) {
    const Game game = fleet_game(rng, 6, 3);
    if (testing::profile_count(game) > 4000) continue;
    const std::set<Profile> truth = brute_fleet_equilibria(game);
    const Result fen = solver("fleet-enumerate").solve(game, Options{});
    ASSERT_EQ(fen.status, Status::optimal);
    EXPECT_EQ(listed(fen), truth) << "game " << g;
    const auto* summary = fen.report_as<FleetEquilibriumSummary>();
    EXPECT_EQ(summary->exact_count.text(), std::to_string(truth.size()));
    EXPECT_EQ(summary->sinks.has_value(), truth.empty());
    ++games;
    multi += !Players::by_fleet(game).one_vehicle_each() ? 1 : 0;
  }
  EXPECT_GT(games, 60);
  EXPECT_GT(multi, 40);
}

/// Fleet best-response dynamics by brute force: sweeps in player order, each fleet taking
/// the brute-force response; a (profile, next fleet) met again is a cycle.
struct Plain {
  Status status = Status::equilibrium;
  Profile profile;
  std::size_t cycle = 0;
};
Plain plain_fleet_dynamics(const Game& game) {
  const Players players = Players::by_fleet(game);
  Plain out;
  Profile s = game.preferred_profile();
  std::map<std::pair<Profile, int>, std::size_t> seen{{{s, 0}, 0}};
  std::size_t moves = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int p = 0; p < players.count(); ++p) {
      Profile chosen;
      brute_fleet_response(game, players, p, s, chosen);
      if (chosen == s) continue;
      s = chosen;
      changed = true;
      ++moves;
      auto [it, fresh] = seen.try_emplace({s, (p + 1) % players.count()}, moves);
      if (!fresh) {
        out.status = Status::cycle;
        out.profile = s;
        out.cycle = moves - it->second;
        return out;
      }
    }
  }
  out.profile = s;
  return out;
}

TEST(FleetGame, DynamicsAndCyclesMatchBruteForce) {
  Rng rng(7);
  int games = 0, cycles = 0;
  auto check = [&](const Game& game, const std::string& what) {
    const Plain truth = plain_fleet_dynamics(game);
    const Result r = solver("fleet-best-response").solve(game, Options{});
    SCOPED_TRACE(what);
    ASSERT_EQ(r.status, truth.status);
    EXPECT_EQ(r.profile, truth.profile);
    if (r.status == Status::cycle) {
      ++cycles;
      EXPECT_EQ(r.report_as<FleetDynamicsReport>()->cycle.size(), truth.cycle);
    } else {
      EXPECT_TRUE(testing::fleet_equilibrium(game, r.profile));
    }
  };
  for (int g = 0; g < 400; ++g) {
    const Game game = fleet_game(rng, 6, 2);
    bool small = true;
    const Players players = Players::by_fleet(game);
    for (int p = 0; p < players.count(); ++p) {
      long long joint = 1;
      for (int i : players.members(p)) joint *= game.action_count(i);
      small = small && joint <= 3000;
    }
    if (!small) continue;
    ++games;
    check(game, "game " + std::to_string(g));
  }
  // The shipped game whose fleet dynamics cycle (instances/fleet-cycle.json), so that the
  // cycle's length is checked whatever the random draws meet.
  check(Game(load_instance(std::string(PLATOON_SOURCE_DIR) + "/instances/fleet-cycle.json")), "fleet-cycle.json");
  EXPECT_GE(games, 300);
  EXPECT_GE(cycles, 2) << "one random game and fleet-cycle.json cycle";
  RecordProperty("cycles", cycles);
}

TEST(FleetGame, AFleetAboveTheCapIsALimitNamingIt) {
  Instance inst = testing::paper_game(70, 3000, 2).instance();
  for (Vehicle& v : inst.vehicles) v.fleet = "giant";
  const Game game(std::move(inst));
  const Result r = solver("fleet-best-response").solve(game, Options{});
  EXPECT_EQ(r.status, Status::limit_reached);
  EXPECT_EQ(r.stop, StopReason::size_cap);
  EXPECT_NE(r.message.find("fleet giant has 70 trucks"), std::string::npos) << r.message;
  const Result e = solver("fleet-enumerate").solve(game, Options{});
  EXPECT_EQ(e.stop, StopReason::size_cap);
}

}  // namespace
}  // namespace platoon
