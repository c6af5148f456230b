// The dynamics: BRD ends in an NE, cooperative-local never lowers W and ends where no
// single change raises it, the fast and from-scratch paths agree move for move.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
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

/// Algorithm 1 (or the cooperative sweeps) in rationals, written out afresh: from s = t,
/// vehicles in file order, each moving only to a slot worth exactly more than its own,
/// the earliest of exactly the best value.
std::pair<Profile, std::int64_t> rational_sweeps(const Game& game, Objective objective) {
  const ExactPayoffs exact(game);
  auto value = [&](const Profile& s, int i, int slot) {
    Rational v = -exact.deviation(i, slot);
    for (int e : game.path(i)) {
      int m = 0;  // the others there
      for (int j = 0; j < game.vehicle_count(); ++j) {
        if (j != i && s[static_cast<std::size_t>(j)] == slot && game.network().on_path(e, game.vehicle(j).destination))
          ++m;
      }
      if (objective == Objective::utility) {
        v += exact.saving(e, m + 1);
      } else {
        v += Rational(m + 1) * exact.saving(e, m + 1) - (m > 0 ? Rational(m) * exact.saving(e, m) : Rational(0));
      }
    }
    return v;
  };
  Profile s = game.preferred_profile();
  std::int64_t moves = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      const int now = s[static_cast<std::size_t>(i)];
      Rational best = value(s, i, now);
      int to = now;
      for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
        const Rational v = value(s, i, t);
        if (v > best) {
          best = v;
          to = t;
        }
      }
      if (to != now) {
        s[static_cast<std::size_t>(i)] = to;
        ++moves;
        changed = true;
      }
    }
  }
  return {s, moves};
}

Options exact_arithmetic(bool incremental = true) {
  Options o;
  o.values.set("arithmetic", std::string("exact"));
  o.values.set("incremental", incremental);
  return o;
}

TEST(BestResponse, ExactArithmeticFollowsTheRationalRuleMoveForMove) {
  Rng rng(77);
  std::int64_t fallbacks = 0;
  for (int g = 0; g < 150; ++g) {
    const Game game(testing::random_small_instance(rng, 8, 8));
    for (const auto& [name, objective] :
         {std::pair{"best-response", Objective::utility}, std::pair{"cooperative-local", Objective::welfare}}) {
      SCOPED_TRACE(::testing::Message() << name << " game " << g);
      const auto [profile, moves] = rational_sweeps(game, objective);
      for (const bool incremental : {true, false}) {
        const Result r = find_solver(name)->solve(game, exact_arithmetic(incremental), Hooks{});
        EXPECT_EQ(r.profile, profile);
        EXPECT_EQ(r.stats.moves, moves);
        nlohmann::ordered_json j;
        ASSERT_NE(r.report, nullptr);
        r.report->write_json(game, j);
        fallbacks += j["exact_arithmetic"]["fallbacks"].get<std::int64_t>();
      }
    }
  }
  EXPECT_GT(fallbacks, 0) << "some near-tie was met (a vehicle staying put is one)";
}

TEST(BestResponse, ExactArithmeticTakesAMoveTheToleranceRefuses) {
  // A joining B at slot 3 gains 5e-10: SPEC's tolerance keeps (0, 3), exactly A moves.
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":3000.000005}]},
    "saving":{"model":"follower","kp":0.0002},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,3]},
                {"id":"B","destination":"v2","preferred":3,"window":[0,3]}]})");
  const Result tolerant = find_solver("best-response")->solve(game, Options{}, Hooks{});
  EXPECT_EQ(tolerant.profile, game.preferred_profile());
  EXPECT_EQ(tolerant.stats.moves, 0);
  const Result exact = find_solver("best-response")->solve(game, exact_arithmetic(), Hooks{});
  ASSERT_EQ(exact.status, Status::equilibrium);
  EXPECT_EQ(exact.profile[0], exact.profile[1]);
  EXPECT_EQ(exact.stats.moves, 1);
  nlohmann::ordered_json j;
  exact.report->write_json(game, j);
  EXPECT_GE(j["exact_arithmetic"]["fallbacks"].get<int>(), 1);
}

}  // namespace
}  // namespace platoon
