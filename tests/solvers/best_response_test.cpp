// The dynamics: BRD ends in an NE, cooperative-local never lowers W and ends where no
// single change raises it, the fast and from-scratch paths agree move for move.
#include <gtest/gtest.h>

#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

TEST(BestResponse, EndsInAnEquilibriumOnRandomGames) {
  Rng rng(1);
  for (int g = 0; g < 500; ++g) {
    const Game game(testing::random_small_instance(rng, 10, 9));
    const Result r = find_solver("best-response")->solve(game, Options{}, Hooks{});
    ASSERT_EQ(r.status, Status::equilibrium);
    EXPECT_TRUE(improvements(game, r.profile).empty()) << "game " << g;
    // Potential never falls along the way (it rises by more than the tolerance per move).
    EXPECT_GE(evaluate(game, r.profile).potential, evaluate(game, game.preferred_profile()).potential - 1e-12);
  }
}

TEST(BestResponse, IncrementalAndFromScratchTakeTheSameMoves) {
  Rng rng(2);
  for (int g = 0; g < 200; ++g) {
    const Game game(testing::random_small_instance(rng, 10, 9));
    for (const char* name : {"best-response", "cooperative-local"}) {
      Options fast;
      fast.trace = true;
      Options plain = fast;
      plain.values.set("incremental", false);
      const Result a = find_solver(name)->solve(game, fast, Hooks{});
      const Result b = find_solver(name)->solve(game, plain, Hooks{});
      ASSERT_EQ(a.profile, b.profile) << name << " game " << g;
      ASSERT_EQ(a.trace.size(), b.trace.size());
      EXPECT_EQ(a.stats.rounds, b.stats.rounds);
      for (std::size_t k = 0; k < a.trace.size(); ++k) {
        EXPECT_EQ(a.trace[k].vehicle, b.trace[k].vehicle);
        EXPECT_EQ(a.trace[k].to, b.trace[k].to);
      }
    }
  }
}

TEST(BestResponse, TraceRecordsEveryMoveWithThePotentialAfterIt) {
  Rng rng(4);
  for (int g = 0; g < 100; ++g) {
    const Game game(testing::random_small_instance(rng, 10, 9));
    Options o;
    o.trace = true;
    const Result r = find_solver("best-response")->solve(game, o, Hooks{});
    ASSERT_EQ(static_cast<std::int64_t>(r.trace.size()), r.stats.moves);
    Profile s = game.preferred_profile();
    double last = evaluate(game, s).potential;
    for (const Move& m : r.trace) {
      ASSERT_EQ(s[static_cast<std::size_t>(m.vehicle)], m.from);
      s[static_cast<std::size_t>(m.vehicle)] = m.to;
      const double phi = evaluate(game, s).potential;
      EXPECT_NEAR(m.potential, phi, 1e-9);
      EXPECT_GT(phi, last + kTolerance / 2);  // every move is an improvement
      last = phi;
    }
    EXPECT_EQ(s, r.profile);
  }
}

TEST(CooperativeLocal, NeverLowersWelfareAndEndsWhereNoSingleChangeRaisesIt) {
  Rng rng(5);
  for (int g = 0; g < 300; ++g) {
    const Game game(testing::random_small_instance(rng, 10, 9));
    Options o;
    o.trace = true;
    const Result r = find_solver("cooperative-local")->solve(game, o, Hooks{});
    ASSERT_EQ(r.status, Status::local_optimum);
    Profile s = game.preferred_profile();
    double w = evaluate(game, s).welfare;
    for (const Move& m : r.trace) {
      s[static_cast<std::size_t>(m.vehicle)] = m.to;
      const double next = evaluate(game, s).welfare;
      EXPECT_GT(next, w + kTolerance / 2);
      w = next;
    }
    const double final_w = evaluate(game, r.profile).welfare;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
        Profile moved = r.profile;
        moved[static_cast<std::size_t>(i)] = t;
        EXPECT_LE(evaluate(game, moved).welfare, final_w + kTolerance);
      }
    }
  }
}

TEST(BestResponse, SweepLimitStopsWithLimitReached) {
  const Game game = testing::paper_game(40, 3000, 3);
  Options opt;
  opt.limits.nodes = 1;
  const Result r = find_solver("best-response")->solve(game, opt, Hooks{});
  ASSERT_GT(r.stats.moves, 0);  // this draw needs more than one sweep
  EXPECT_EQ(r.status, Status::limit_reached);
  EXPECT_EQ(r.stats.rounds, 1);
  game.check_profile(r.profile);
}

TEST(BestResponse, CancelFlagStopsBeforeTheFirstSweep) {
  const Game game = testing::paper_game(20, 1500, 1);
  std::atomic<bool> cancel{true};
  Hooks hooks;
  hooks.cancel = &cancel;
  const Result r = find_solver("best-response")->solve(game, Options{}, hooks);
  EXPECT_EQ(r.status, Status::limit_reached);
  EXPECT_EQ(r.profile, game.preferred_profile());
}

TEST(Registry, NamesRoundTrip) {
  for (const SolverEntry& e : registered_solvers()) EXPECT_EQ(find_solver(e.name), &e);
  EXPECT_EQ(find_solver("no-such-solver"), nullptr);
  EXPECT_NE(solver_names().find("best-response"), std::string::npos);
}

}  // namespace
}  // namespace platoon
