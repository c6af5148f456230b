// The exact solvers against a plain brute force over every profile of small games.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <tuple>

#include "model/deviation_cost.hpp"
#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
#include "model/game_state.hpp"
#include "model/generator.hpp"
#include "model/number_text.hpp"
#include "model/saving_model.hpp"
#include "model/subgames.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/enumeration/equilibrium_frontier.hpp"
#include "solvers/exact/exact.hpp"
#include "solvers/exact/lagrangian.hpp"
#include "solvers/exact/local_moves.hpp"
#include "solvers/exact/state_table.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

struct BruteForce {
  std::set<Profile> equilibria;
  double optimum = -1e308;
  double max_potential = -1e308;
};

/// Every profile, evaluated from scratch; NE by the definition with the tolerance.
BruteForce brute_force(const Game& game) {
  BruteForce out;
  for (long long code = 0; code < testing::profile_count(game); ++code) {
    const Profile s = testing::decode_profile(game, code);
    const Evaluation ev = evaluate(game, s);
    out.optimum = std::max(out.optimum, ev.welfare);
    out.max_potential = std::max(out.max_potential, ev.potential);
    bool ne = true;
    for (int i = 0; i < game.vehicle_count() && ne; ++i) {
      for (int t = game.first_slot(i); t <= game.last_slot(i) && ne; ++t) {
        if (plain_value(game, s, i, t, Objective::utility) > ev.utilities[static_cast<std::size_t>(i)] + kTolerance)
          ne = false;
      }
    }
    if (ne) out.equilibria.insert(s);
  }
  return out;
}

Game small_game(Rng& rng) {
  for (;;) {
    Game game(testing::random_small_instance(rng, 7, 7));
    if (game.vehicle_count() >= 3 && testing::profile_count(game) <= 20000) return game;
  }
}

Result solve(const Game& game, const char* name, Options options = {}) {
  return find_solver(name)->solve(game, options, Hooks{});
}

TEST(Exact, AgreeWithBruteForceOnThreeHundredRandomGames) {
  Rng rng(314);
  for (int g = 0; g < 300; ++g) {
    const Game game = small_game(rng);
    const BruteForce truth = brute_force(game);
    ASSERT_FALSE(truth.equilibria.empty()) << "a potential game always has a pure NE";

    const Result en = solve(game, "enumerate");
    ASSERT_EQ(en.status, Status::optimal);
    const EquilibriumSummary& sum = *en.report_as<EquilibriumSummary>();
    std::set<Profile> found;
    for (const Equilibrium& e : sum.equilibria) {
      found.insert(e.profile);
      const Evaluation ev = evaluate(game, e.profile);
      EXPECT_NEAR(e.welfare, ev.welfare, 1e-9);
      EXPECT_NEAR(e.potential, ev.potential, 1e-9);
      EXPECT_TRUE(improvements(game, e.profile).empty()) << "evaluate's check, game " << g;
    }
    EXPECT_EQ(found, truth.equilibria) << "game " << g;
    EXPECT_EQ(sum.count, static_cast<double>(truth.equilibria.size()));
    EXPECT_NEAR(sum.social_optimum, truth.optimum, 1e-9) << "game " << g;

    const Result opt = solve(game, "optimum");
    ASSERT_EQ(opt.status, Status::optimal);
    EXPECT_NEAR(evaluate(game, opt.profile).welfare, truth.optimum, 1e-9) << "game " << g;
    EXPECT_NEAR(*opt.bound, truth.optimum, 1e-9);

    const Result pot = solve(game, "potential-max");
    ASSERT_EQ(pot.status, Status::optimal);
    EXPECT_NEAR(evaluate(game, pot.profile).potential, truth.max_potential, 1e-9) << "game " << g;
    EXPECT_TRUE(truth.equilibria.count(pot.profile)) << "the potential maximiser is an NE, game " << g;

    // The same maximisers with the priced (Lagrangian) bounds on, which only larger games
    // switch on by default.
    StopWatch watch(Limits{}, nullptr);
    const Maximum priced_w = maximise(game, ExactObjective::welfare, watch, nullptr, DpSettings{0, 65});
    const Maximum priced_phi = maximise(game, ExactObjective::potential, watch, nullptr, DpSettings{0, 65});
    ASSERT_TRUE(priced_w.proven && priced_phi.proven);
    EXPECT_NEAR(priced_w.value, truth.optimum, 1e-9) << "game " << g;
    EXPECT_NEAR(priced_phi.value, truth.max_potential, 1e-9) << "game " << g;

    const Result brd = solve(game, "best-response");
    EXPECT_TRUE(truth.equilibria.count(brd.profile)) << "game " << g;
    const Result coop = solve(game, "cooperative-local");
    EXPECT_GE(truth.optimum + 1e-9, evaluate(game, coop.profile).welfare);
    for (const Profile& s : truth.equilibria) EXPECT_GE(sum.social_optimum + 1e-9, evaluate(game, s).welfare);
    double worst = 1e308, best = -1e308;
    for (const Profile& s : truth.equilibria) {
      worst = std::min(worst, evaluate(game, s).welfare);
      best = std::max(best, evaluate(game, s).welfare);
    }
    EXPECT_NEAR(evaluate(game, en.profile).welfare, best, 1e-9);
    const auto poa = welfare_ratio(truth.optimum, worst);
    ASSERT_EQ(sum.price_of_anarchy.has_value(), poa.has_value());
    if (poa) {
      EXPECT_NEAR(*sum.price_of_anarchy, *poa, 1e-9);
    }
  }
}

/// The member `milp` of a solution's JSON (the MILP engine's report).
nlohmann::ordered_json milp_report(const Game& game, const Result& r) {
  nlohmann::ordered_json solution = nlohmann::ordered_json::object();
  if (r.report) r.report->write_json(game, solution);
  return solution.contains("milp") ? solution["milp"] : nlohmann::ordered_json();
}

Options milp_options(const char* formulation) {
  Options o;
  o.values.set("engine", std::string("milp"));
  o.values.set("formulation", std::string(formulation));
  return o;
}

TEST(Exact, BothMilpFormulationsAgreeWithBruteForce) {
  if (!testing::has_engine("milp")) GTEST_SKIP() << "built without PLATOON_WITH_CBC";
  Rng rng(2718);
  for (int g = 0; g < 60; ++g) {
    const Game game = small_game(rng);
    const BruteForce truth = brute_force(game);
    for (const char* name : {"optimum", "potential-max"}) {
      const bool welfare = std::string(name) == "optimum";
      const double best = welfare ? truth.optimum : truth.max_potential;
      for (const char* formulation : {"envelope", "indicator"}) {
        const Result r = solve(game, name, milp_options(formulation));
        ASSERT_EQ(r.status, Status::optimal) << name << " " << formulation << " game " << g;
        const Evaluation ev = evaluate(game, r.profile);
        EXPECT_NEAR(welfare ? ev.welfare : ev.potential, best, 1e-7) << name << " " << formulation << " game " << g;
        // The root LP relaxes the MILP: never below the optimum.
        const nlohmann::ordered_json report = milp_report(game, r);
        ASSERT_TRUE(report.at("root_bound").is_number()) << report.dump();
        EXPECT_GE(report.at("root_bound").get<double>(), best - 1e-7) << name << " " << formulation << " game " << g;
        EXPECT_EQ(report.at("formulation"), formulation);
      }
    }
  }
}

TEST(Exact, AutoEngineHandsLargeSubgamesOfWToTheMilp) {
  if (!testing::has_engine("milp")) GTEST_SKIP() << "built without PLATOON_WITH_CBC";
  // 64 trucks in alpha 1500: one sub-game of 64, past the 50 where auto switches.
  const Game dense = testing::paper_game(64, 1500, 2);
  const Result w = solve(dense, "optimum");
  ASSERT_EQ(w.status, Status::optimal);
  EXPECT_FALSE(milp_report(dense, w).is_null()) << "CBC ran";
  Options dp;
  dp.values.set("engine", std::string("dp"));
  const Result program = solve(dense, "optimum", dp);
  ASSERT_EQ(program.status, Status::optimal);
  EXPECT_NEAR(evaluate(dense, w.profile).welfare, evaluate(dense, program.profile).welfare, 1e-7);
  EXPECT_TRUE(milp_report(dense, program).is_null());
  // Small games and Phi stay with the program; the program's own options select it.
  const Game small = testing::paper_game(20, 1500, 2);
  EXPECT_TRUE(milp_report(small, solve(small, "optimum")).is_null());
  EXPECT_TRUE(milp_report(dense, solve(dense, "potential-max")).is_null());
  Options knob;
  knob.values.set("pricing-from", 10.0);
  EXPECT_TRUE(milp_report(dense, solve(dense, "optimum", knob)).is_null());
}

TEST(Exact, FrontiersWiderThanOneWordAgreeWithTheMilp) {
  if (!testing::has_engine("milp")) GTEST_SKIP() << "built without PLATOON_WITH_CBC";
  // Dense games whose frontier passes 64 lanes (70, 68 and 75 windows open at once), so
  // the program's masks have two words and lanes above 63 are used: its W* must be CBC's,
  // and its max Phi a proven NE.
  for (const auto& [vehicles, alpha, seed] : {std::tuple{70, 1000.0, 1}, {90, 1500.0, 3}, {100, 1500.0, 2}}) {
    const Game game = testing::paper_game(vehicles, alpha, static_cast<std::uint64_t>(seed));
    const FrontierWidth width = frontier_width(game, independent_subgames(game).front());
    ASSERT_GT(width.width, 64) << vehicles;
    const Result cbc = solve(game, "optimum", milp_options("envelope"));
    Options dp;
    dp.values.set("engine", std::string("dp"));
    const Result program = solve(game, "optimum", dp);
    ASSERT_EQ(cbc.status, Status::optimal) << vehicles;
    ASSERT_EQ(program.status, Status::optimal) << vehicles;
    EXPECT_NEAR(evaluate(game, program.profile).welfare, evaluate(game, cbc.profile).welfare, 1e-7) << vehicles;
    const Result phi = solve(game, "potential-max");
    ASSERT_EQ(phi.status, Status::optimal) << vehicles;
    EXPECT_NEAR(*phi.bound, evaluate(game, phi.profile).potential, 1e-7) << vehicles;
    for (int i = 0; i < game.vehicle_count(); ++i)
      EXPECT_LE(plain_best_response(game, phi.profile, i, Objective::utility).gain, kTolerance) << vehicles;
  }
}

TEST(Exact, EnumerateRefusesAWideFrontierWithoutTheWideProgram) {
  // 100 trucks in alpha 1500, 75 windows open at once: past enumerate's 64 lanes. The
  // program alone proves W* there, but enumerate's W* is asked no more than its own cap
  // (on a day of thousands the wide program would run for minutes): size-cap, not proven.
  const Game game = testing::paper_game(100, 1500, 2);
  const Result r = solve(game, "enumerate");
  EXPECT_EQ(r.stop, StopReason::size_cap);
  EXPECT_NE(r.message.find("frontier of 64"), std::string::npos) << r.message;
  EXPECT_FALSE(r.report_as<EquilibriumSummary>()->optimum_proven);
  Options dp;
  dp.values.set("engine", std::string("dp"));
  EXPECT_EQ(solve(game, "optimum", dp).status, Status::optimal) << "the program itself takes it";
}

Result enumerate_within(const Game& game, double seconds) {
  Options limited;
  limited.limits.time_seconds = seconds;
  return solve(game, "enumerate", limited);
}

/// A stopped `enumerate` with a proven W*: W* is the program's optimum (returned), PoS's
/// bound is W* over the best NE seen, PoA's W* over the worst, and both are NE.
Profile expect_bounds_of_a_stopped_count(const Game& game, const Result& r) {
  const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
  EXPECT_FALSE(sum.complete);
  EXPECT_TRUE(sum.optimum_proven);
  Options dp;
  dp.values.set("engine", std::string("dp"));
  const Result optimum = solve(game, "optimum", dp);
  EXPECT_EQ(optimum.status, Status::optimal);
  EXPECT_NEAR(sum.social_optimum, evaluate(game, optimum.profile).welfare, 1e-9 * sum.social_optimum);
  // PoS is exact where the best NE was proven (then there is no bound on it), a bound
  // otherwise; PoA is a bound.
  EXPECT_NE(sum.price_of_stability.has_value(), sum.price_of_stability_at_most.has_value());
  EXPECT_EQ(sum.price_of_stability.has_value(), sum.best_proven);
  const std::optional<double> pos = sum.best_proven ? sum.price_of_stability : sum.price_of_stability_at_most;
  EXPECT_TRUE(pos && sum.price_of_anarchy_at_least);
  if (pos && sum.price_of_anarchy_at_least) {
    EXPECT_NEAR(*pos, sum.social_optimum / sum.best_welfare, 1e-9);
    EXPECT_NEAR(*sum.price_of_anarchy_at_least, sum.social_optimum / sum.worst_welfare, 1e-9);
    EXPECT_GE(*pos, 1 - 1e-12);
  }
  EXPECT_TRUE(improvements(game, r.profile).empty());
  EXPECT_TRUE(improvements(game, sum.worst).empty());
  return optimum.profile;
}

TEST(Exact, EnumerateGivesTheWideProgramTheTimeLeftUnderATimeLimit) {
  // The same game with a time limit: the count still stops at the 64 lanes, but W* is the
  // wide program's, proven.
  const Game game = testing::paper_game(100, 1500, 2);
  const Result r = enumerate_within(game, 600);
  EXPECT_EQ(r.stop, StopReason::size_cap);
  const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
  const Profile optimum = expect_bounds_of_a_stopped_count(game, r);
  // The best NE known is at least as good as best response from W*'s profile (the dynamics
  // from s = t alone gave a best NE 0.5 % worse).
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  const Profile from_optimum = sweep_dynamics(game, Objective::utility, unlimited, &optimum).profile;
  EXPECT_GE(sum.best_welfare, evaluate(game, from_optimum).welfare - 1e-9);
  // A study's row carries the bounds (PoA and PoS themselves are empty).
  const std::vector<std::string> columns = EquilibriumSummary::csv_columns();
  const std::vector<std::string> cells = sum.csv_cells(game);
  ASSERT_EQ(cells.size(), columns.size());
  const auto cell = [&](const std::string& name) {
    return cells[static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin())];
  };
  EXPECT_EQ(cell("poa"), "");
  EXPECT_EQ(cell("poa_at_least"), format_number(*sum.price_of_anarchy_at_least));
  EXPECT_EQ(cell("pos_at_most"), format_number(*sum.price_of_stability_at_most));
}

TEST(Exact, EnumerateProvesTheOptimumAndTheBestEquilibriumBeforeCountingUnderATimeLimit) {
  // A hub day (seed 2): the count does not end in 25 s (its chains of 455 and 340 trucks
  // take far longer), W* takes under a second and the best NE of every sub-game, by
  // branch and bound, about one (Release). Under a time limit both come first, so W* and
  // PoS are exact when the count stops; PoA stays a bound.
  const Game game = testing::paper_game(1000, 86400, 2);
  const Result r = enumerate_within(game, 25);
  EXPECT_EQ(r.stop, StopReason::time_limit);
  const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
  expect_bounds_of_a_stopped_count(game, r);
  EXPECT_TRUE(sum.best_proven);
  ASSERT_TRUE(sum.price_of_stability && sum.price_of_anarchy_at_least);
  EXPECT_LT(*sum.price_of_stability, 1.01);
  // The best NE is at least as good as every stand-in, and what `enumerate` returns.
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  Options dp;
  dp.values.set("engine", std::string("dp"));
  const Profile optimum = solve(game, "optimum", dp).profile;
  for (const Profile* start : std::vector<const Profile*>{nullptr, &optimum}) {
    const Profile ne = sweep_dynamics(game, Objective::utility, unlimited, start).profile;
    EXPECT_GE(sum.best_welfare, evaluate(game, ne).welfare - 1e-9);
  }
  EXPECT_NEAR(evaluate(game, r.profile).welfare, sum.best_welfare, 1e-9);
  // The worst NE known is no better than best response from every vehicle's latest slot.
  Profile latest(static_cast<std::size_t>(game.vehicle_count()));
  for (int i = 0; i < game.vehicle_count(); ++i) latest[static_cast<std::size_t>(i)] = game.last_slot(i);
  EXPECT_LE(sum.worst_welfare,
            evaluate(game, sweep_dynamics(game, Objective::utility, unlimited, &latest).profile).welfare + 1e-9);
  EXPECT_GT(*sum.price_of_anarchy_at_least, 1.1);
  // The count in rounds: a chain it cannot finish takes at most a quarter of the time left
  // at first, so the sub-games after it are counted too (Release: 1.6e12 at 3 s; stopping
  // at the first chain it could not finish gave 3.1e6 at 25 s).
  EXPECT_FALSE(sum.complete);
  EXPECT_GT(sum.count, 1e9);
  // A study's row has PoS and no bound on it.
  const std::vector<std::string> columns = EquilibriumSummary::csv_columns();
  const std::vector<std::string> cells = sum.csv_cells(game);
  const auto cell = [&](const std::string& name) {
    return cells[static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin())];
  };
  EXPECT_EQ(cell("pos"), format_number(*sum.price_of_stability));
  EXPECT_EQ(cell("pos_at_most"), "");
}

TEST(Exact, EnumerateSaysWhenTheOptimumTookTheWholeTimeLimit) {
  // 3,000 trucks in a day: W* does not end in 2 s (it takes minutes), so the count that
  // comes after it under a time limit never starts; the message says where W* stopped
  // and why nothing was counted, and the reason is the time (not the memory the count's
  // tables would have asked for afterwards).
  const Game game = testing::paper_game(3000, 86400, 1);
  const Result r = enumerate_within(game, 2);
  EXPECT_EQ(r.stop, StopReason::time_limit);
  EXPECT_EQ(r.message.rfind("time limit reached (", 0), 0u) << r.message;
  EXPECT_NE(r.message.find("the count had no time left"), std::string::npos) << r.message;
  EXPECT_FALSE(r.report_as<EquilibriumSummary>()->optimum_proven);
  EXPECT_TRUE(improvements(game, r.profile).empty());
}

TEST(Exact, EnvelopeRootBoundIsTightOnThePapersSetUp) {
  if (!testing::has_engine("milp")) GTEST_SKIP() << "built without PLATOON_WITH_CBC";
  // N = 20 in alpha 1500: the indicator LP lies 42 % above W* (CBC then stops at 10 s);
  // the envelope's per-term concave bounds leave it within a per cent (0 % on seed 1).
  for (int seed = 1; seed <= 3; ++seed) {
    const Game game = testing::paper_game(20, 1500, seed);
    const Result envelope = solve(game, "optimum", milp_options("envelope"));
    Options limited = milp_options("indicator");
    // Its root LP takes milliseconds (Release) and the search does not end: the limit only
    // has to leave the root LP done, also under the sanitizers on a loaded machine (at
    // 0.3 s one such run stopped inside it and had no root bound).
    limited.limits.time_seconds = 2;
    const Result indicator = solve(game, "optimum", limited);
    ASSERT_EQ(envelope.status, Status::optimal) << seed;
    const double optimum = evaluate(game, envelope.profile).welfare;
    EXPECT_NEAR(optimum, evaluate(game, solve(game, "optimum").profile).welfare, 1e-7) << seed;
    const double strong = milp_report(game, envelope).at("root_bound").get<double>();
    const double weak = milp_report(game, indicator).at("root_bound").get<double>();
    EXPECT_LE(strong, optimum * 1.01) << seed;
    EXPECT_GE(weak, optimum * 1.2) << seed;
  }
}

/// Every profile where no vehicle gains anything by a move, in rationals.
std::set<Profile> exact_equilibria(const Game& game) {
  const ExactPayoffs exact(game);
  auto value = [&](const Profile& s, int i, int slot) {
    Rational u = -exact.deviation(i, slot);
    for (int e : game.path(i)) {
      int n = 1;
      for (int j = 0; j < game.vehicle_count(); ++j) {
        if (j != i && s[static_cast<std::size_t>(j)] == slot && game.network().on_path(e, game.vehicle(j).destination))
          ++n;
      }
      u += exact.saving(e, n);
    }
    return u;
  };
  std::set<Profile> out;
  for (long long code = 0; code < testing::profile_count(game); ++code) {
    const Profile s = testing::decode_profile(game, code);
    bool ne = true;
    for (int i = 0; i < game.vehicle_count() && ne; ++i) {
      const Rational now = value(s, i, s[static_cast<std::size_t>(i)]);
      for (int t = game.first_slot(i); t <= game.last_slot(i) && ne; ++t) ne = !(value(s, i, t) > now);
    }
    if (ne) out.insert(s);
  }
  return out;
}

Options exact_arithmetic() {
  Options o;
  o.values.set("arithmetic", std::string("exact"));
  return o;
}

TEST(Exact, ExactArithmeticListsTheRationalEquilibriaOfRandomGames) {
  Rng rng(4242);
  for (int g = 0; g < 80; ++g) {
    const Game game = small_game(rng);
    const Result r = solve(game, "enumerate", exact_arithmetic());
    ASSERT_EQ(r.status, Status::optimal) << r.message;
    const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
    std::set<Profile> found;
    for (const Equilibrium& e : sum.equilibria) found.insert(e.profile);
    EXPECT_EQ(found, exact_equilibria(game)) << "game " << g;
    EXPECT_EQ(sum.exact_count.text(), std::to_string(found.size()));
    ASSERT_TRUE(sum.exact_decisions.has_value());
  }
}

TEST(Exact, ExactArithmeticDropsAnEquilibriumOnlyTheToleranceAllows) {
  // Joining the other truck gains 5e-10: within SPEC's 1e-9, so (A at 0, B at 3) is an NE
  // by the tolerance, and not one exactly (nor for Gambit).
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":3000.000005}]},
    "saving":{"model":"follower","kp":0.0002},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,3]},
                {"id":"B","destination":"v2","preferred":3,"window":[0,3]}]})");
  const Result tolerant = solve(game, "enumerate");
  EXPECT_EQ(tolerant.report_as<EquilibriumSummary>()->equilibria.size(), 3u);
  const Result exact = solve(game, "enumerate", exact_arithmetic());
  const EquilibriumSummary& sum = *exact.report_as<EquilibriumSummary>();
  ASSERT_EQ(sum.equilibria.size(), 2u);
  for (const Equilibrium& e : sum.equilibria) EXPECT_EQ(e.profile[0], e.profile[1]) << "together, at 0 or at 3";
  EXPECT_EQ(sum.exact_decisions->dropped, 1);
  EXPECT_GE(sum.exact_decisions->fallbacks, 2) << "both trucks of (0, 3) were near-ties";
  ASSERT_TRUE(sum.price_of_anarchy.has_value()) << "the worst NE is now the platoon";
  EXPECT_NEAR(*sum.price_of_anarchy, 1.0, 1e-12);
}

TEST(Exact, ExactArithmeticNeedsEveryEquilibriumListed) {
  const Game game = testing::paper_game(10, 1500, 1);
  Options o = exact_arithmetic();
  o.values.set("max-listed", std::int64_t{1});
  const Result r = solve(game, "enumerate", o);
  EXPECT_EQ(r.status, Status::limit_reached);
  EXPECT_EQ(r.stop, StopReason::size_cap);
  EXPECT_NE(r.message.find("raise max-listed"), std::string::npos) << r.message;
  EXPECT_TRUE(improvements(game, r.profile).empty()) << "still an NE";
}

/// A road of two 80 km segments with kp 5e-5 and kt 0.013, and preferred times on
/// multiples of 307.6923076923077 s: following over 80 km saves 4 $ of W, and one step of
/// waiting costs 4 $ less 1e-16 exactly, where the doubles make it 4.4e-16 less than 4 $.
/// So W and Phi have ties that the doubles break on the wrong side.
Game sub_ulp_game(Rng& rng, int most_vehicles = 5, int steps = 4) {
  const double step = 307.6923076923077;
  std::string vehicles;
  const int n = 2 + static_cast<int>(rng.below(static_cast<std::uint64_t>(most_vehicles) - 1));
  for (int v = 0; v < n; ++v) {
    const int k = static_cast<int>(rng.below(static_cast<std::uint64_t>(steps)));
    const int reach = 1 + static_cast<int>(rng.below(2));
    const double preferred = k * step;
    const double lo = std::max(0, k - reach) * step;
    const double hi = (k + reach) * step;
    vehicles += std::string(v == 0 ? "" : ",") + R"({"id":"T)" + std::to_string(v) + R"(","destination":")" +
                (rng.below(2) == 0 ? "v2" : "v3") + R"(","preferred":)" + shortest_text(preferred) + R"(,"window":[)" +
                shortest_text(lo) + "," + shortest_text(hi) + "]}";
  }
  return testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":80000},{"from":"v2","to":"v3","length":80000}]},
    "saving":{"model":"follower","kp":5e-5},"deviation":{"model":"linear","kt":0.013},"vehicles":[)" +
                                 vehicles + "]}");
}

/// The exact maximum of W (`welfare`) or Phi over every profile: the doubles find the
/// profiles within rounding of their maximum, rationals decide among them.
Rational exact_brute_maximum(const Game& game, bool welfare) {
  const ExactPayoffs exact(game);
  std::vector<int> everyone(static_cast<std::size_t>(game.vehicle_count()));
  for (std::size_t i = 0; i < everyone.size(); ++i) everyone[i] = static_cast<int>(i);
  std::vector<std::pair<double, Profile>> all;
  double top = -1e308;
  for (long long code = 0; code < testing::profile_count(game); ++code) {
    const Profile s = testing::decode_profile(game, code);
    const Evaluation ev = evaluate(game, s);
    all.emplace_back(welfare ? ev.welfare : ev.potential, s);
    top = std::max(top, all.back().first);
  }
  std::optional<Rational> best;
  for (const auto& [value, s] : all) {
    if (value < top - 1e-9) continue;
    const Rational v = exact_objective(game, exact, everyone, s, welfare);
    if (!best || v > *best) best = v;
  }
  return *best;
}

/// The same by a plain program over the slots in time order, all in rationals: the state
/// is who has not left yet, every subset of those free at a slot may leave there, and a
/// group's value is summed edge by edge from the exact savings (no bounds, no doubles).
Rational exact_program_maximum(const Game& game, bool welfare) {
  const ExactPayoffs exact(game);
  const int n = game.vehicle_count();
  const auto group_value = [&](std::uint64_t group, int slot) {
    Rational v = 0;
    for (int e = 0; e < game.network().edge_count(); ++e) {
      int users = 0;
      for (int i = 0; i < n; ++i)
        users += ((group >> i) & 1) != 0 && game.network().on_path(e, game.vehicle(i).destination);
      if (users == 0) continue;
      if (welfare) {
        v += Rational(users) * exact.saving(e, users);
      } else {
        for (int k = 1; k <= users; ++k) v += exact.saving(e, k);
      }
    }
    for (int i = 0; i < n; ++i) {
      if ((group >> i) & 1) v -= exact.deviation(i, slot);
    }
    return v;
  };
  std::map<std::uint64_t, Rational> states{{(std::uint64_t{1} << n) - 1, Rational(0)}};
  for (int t = 0; t < game.slot_count(); ++t) {
    std::map<std::uint64_t, Rational> next;
    for (const auto& [waiting, value] : states) {
      std::uint64_t must = 0, may = 0;
      for (int i = 0; i < n; ++i) {
        if (((waiting >> i) & 1) == 0 || game.first_slot(i) > t) continue;
        (game.last_slot(i) == t ? must : may) |= std::uint64_t{1} << i;
      }
      for (std::uint64_t sub = may;; sub = (sub - 1) & may) {
        const std::uint64_t group = must | sub;
        const Rational v = value + group_value(group, t);
        auto [at, fresh] = next.try_emplace(waiting & ~group, v);
        if (!fresh && v > at->second) at->second = v;
        if (sub == 0) break;
      }
    }
    states = std::move(next);
  }
  return states.at(0);
}

Rational exact_objective_of(const Game& game, const Profile& s, bool welfare) {
  std::vector<int> everyone(static_cast<std::size_t>(game.vehicle_count()));
  for (std::size_t i = 0; i < everyone.size(); ++i) everyone[i] = static_cast<int>(i);
  return exact_objective(game, ExactPayoffs(game), everyone, s, welfare);
}

std::string reported_exact_value(const Game& game, const Result& r, const char* member) {
  nlohmann::ordered_json json;
  if (r.report == nullptr) return "no report";
  r.report->write_json(game, json);
  return json.contains("exact_arithmetic") ? json["exact_arithmetic"][member].get<std::string>() : "none";
}

/// Two trucks to v2 over one edge of 80 km, B `gap` seconds after A, each free to take
/// the other's slot.
Game two_trucks(const char* kp, const char* kt, const char* gap) {
  return testing::game_from_json(std::string(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":80000}]},
    "saving":{"model":"follower","kp":)") +
                                 kp + R"(},"deviation":{"model":"linear","kt":)" + kt + R"(},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,)" +
                                 gap + R"(]},
                {"id":"B","destination":"v2","preferred":)" +
                                 gap + R"(,"window":[0,)" + gap + "]}]}");
}

TEST(Exact, ExactArithmeticMaximisesWhereTheDoublesGetTheSignWrong) {
  // Together, W = kp 80000 - kt gap. Here 4 - 0.013 * 307.6923076923077 = -1e-16 exactly
  // and +4.4e-16 in doubles: apart (W = 0) is the optimum, which the program's merge of
  // the two ways to "nobody waits" must see.
  const Game apart = two_trucks("5e-5", "0.013", "307.6923076923077");
  const Result tolerant = solve(apart, "optimum");
  ASSERT_EQ(tolerant.status, Status::optimal);
  EXPECT_EQ(tolerant.profile[0], tolerant.profile[1]) << "the doubles' optimum: together";
  EXPECT_EQ(rational_text(exact_objective_of(apart, tolerant.profile, true)), "-1/10000000000000000");
  const Result exact = solve(apart, "optimum", exact_arithmetic());
  ASSERT_EQ(exact.status, Status::optimal) << exact.message;
  EXPECT_NE(exact.profile[0], exact.profile[1]) << "apart, exactly better";
  EXPECT_EQ(reported_exact_value(apart, exact, "welfare"), "0");
  // enumerate's W* (for PoA and PoS) is the same program's, exact with its arithmetic.
  EXPECT_GT(solve(apart, "enumerate").report_as<EquilibriumSummary>()->social_optimum, 0.0);
  EXPECT_EQ(solve(apart, "enumerate", exact_arithmetic()).report_as<EquilibriumSummary>()->social_optimum, 0.0);

  // And 2.4 - 0.07 * 34.285714285714285 = +5e-17 exactly, -4.4e-16 in doubles: together
  // is the optimum, though the incumbent (best response's NE: apart) is ahead in doubles.
  const Game together = two_trucks("3e-5", "0.07", "34.285714285714285");
  const Result doubles = solve(together, "optimum");
  EXPECT_NE(doubles.profile[0], doubles.profile[1]) << "the doubles' optimum: apart";
  const Result exactly = solve(together, "optimum", exact_arithmetic());
  EXPECT_EQ(exactly.profile[0], exactly.profile[1]) << "together, exactly better";
  EXPECT_EQ(reported_exact_value(together, exactly, "welfare"), "1/20000000000000000");
}

TEST(Exact, ExactArithmeticMaximisersAgreeWithARationalBruteForce) {
  Rng rng(2718);
  int doubles_wrong = 0;
  std::int64_t fallbacks = 0;
  for (int g = 0; g < 150; ++g) {
    const Game game = sub_ulp_game(rng);
    for (const bool welfare : {true, false}) {
      const char* solver = welfare ? "optimum" : "potential-max";
      const Rational truth = exact_brute_maximum(game, welfare);
      ASSERT_EQ(exact_program_maximum(game, welfare), truth) << "the two references, game " << g;
      const Result exact = solve(game, solver, exact_arithmetic());
      ASSERT_EQ(exact.status, Status::optimal) << exact.message;
      EXPECT_EQ(exact_objective_of(game, exact.profile, welfare), truth) << solver << ", game " << g;
      EXPECT_EQ(reported_exact_value(game, exact, welfare ? "welfare" : "potential"), rational_text(truth));
      nlohmann::ordered_json json;
      exact.report->write_json(game, json);
      fallbacks += json["exact_arithmetic"]["fallbacks"].get<std::int64_t>();
      // A maximiser of Phi exactly is an NE with no gain at all: Gambit's.
      if (!welfare) {
        EXPECT_TRUE(exact_equilibria(game).count(exact.profile) == 1) << "game " << g;
      }
      const Result tolerant = solve(game, solver);
      if (exact_objective_of(game, tolerant.profile, welfare) < truth) ++doubles_wrong;
    }
  }
  EXPECT_GE(doubles_wrong, 10) << "the family's premise: the doubles' maximisers are often not exact ones";
  EXPECT_GT(fallbacks, 0);
}

TEST(Exact, ExactArithmeticMaximisersAgreeWithARationalProgramOnLongerChains) {
  // Chains of up to 12 trucks over 8 steps: the incumbents are rarely optimal, so the
  // program's own merges must decide the ties (the brute force above is too slow here).
  Rng rng(1618);
  int doubles_wrong = 0;
  for (int g = 0; g < 40; ++g) {
    const Game game = sub_ulp_game(rng, 12, 8);
    for (const bool welfare : {true, false}) {
      const char* solver = welfare ? "optimum" : "potential-max";
      const Rational truth = exact_program_maximum(game, welfare);
      const Result exact = solve(game, solver, exact_arithmetic());
      ASSERT_EQ(exact.status, Status::optimal) << exact.message;
      EXPECT_EQ(exact_objective_of(game, exact.profile, welfare), truth) << solver << ", game " << g;
      const Result tolerant = solve(game, solver);
      if (exact_objective_of(game, tolerant.profile, welfare) < truth) ++doubles_wrong;
    }
  }
  EXPECT_GE(doubles_wrong, 5) << "the family's premise";
}

TEST(Exact, ExactArithmeticIsTheProgramsOnly) {
  const Game game = testing::paper_game(6, 1500, 1);
  Options o = exact_arithmetic();
  o.values.set("engine", std::string("milp"));
  if (testing::has_engine("milp")) {
    EXPECT_THROW(solve(game, "optimum", o), InvalidInput);
  }
  // auto takes the engine whose option is given.
  const Result r = solve(game, "optimum", exact_arithmetic());
  EXPECT_EQ(r.status, Status::optimal);
  EXPECT_NE(reported_exact_value(game, r, "welfare"), "none");
}

TEST(Exact, PaperSetUpAgreesWithBruteForceAtEightVehicles) {
  // Enough vehicles that the search really prunes; small alpha keeps brute force feasible.
  GeneratorOptions o;
  o.vehicles = 8;
  o.alpha = 1500;
  o.window = 250;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    o.seed = seed;
    const Game game(generate_instance(o));
    ASSERT_LE(testing::profile_count(game), 20000);
    const BruteForce truth = brute_force(game);
    const Result en = solve(game, "enumerate");
    std::set<Profile> found;
    for (const Equilibrium& e : en.report_as<EquilibriumSummary>()->equilibria) found.insert(e.profile);
    EXPECT_EQ(found, truth.equilibria) << "seed " << seed;
    EXPECT_NEAR(en.report_as<EquilibriumSummary>()->social_optimum, truth.optimum, 1e-9);
  }
}

TEST(Exact, CrowdedPaperWindowsAgreeWithBruteForce) {
  // Small alpha puts every vehicle in every window: where the search leans hardest on the
  // caps a non-decreasing table allows (decided vehicles bound the platoons still to come).
  for (double alpha : {0.0, 60.0, 200.0, 700.0}) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const Game game = testing::paper_game(6, alpha, seed);
      ASSERT_TRUE(game.saving_nondecreasing());
      ASSERT_LE(testing::profile_count(game), 50000);
      const BruteForce truth = brute_force(game);
      const Result en = solve(game, "enumerate");
      ASSERT_EQ(en.status, Status::optimal);
      std::set<Profile> found;
      for (const Equilibrium& e : en.report_as<EquilibriumSummary>()->equilibria) found.insert(e.profile);
      EXPECT_EQ(found, truth.equilibria) << "alpha " << alpha << " seed " << seed;
      EXPECT_NEAR(en.report_as<EquilibriumSummary>()->social_optimum, truth.optimum, 1e-9);
      EXPECT_NEAR(evaluate(game, solve(game, "potential-max").profile).potential, truth.max_potential, 1e-9);
      StopWatch watch(Limits{}, nullptr);
      for (const DpSettings settings : {DpSettings{0, 65}, DpSettings{0, 0}, DpSettings{1e300, 0}}) {
        EXPECT_NEAR(maximise(game, ExactObjective::welfare, watch, nullptr, settings).value, truth.optimum, 1e-9);
        EXPECT_NEAR(maximise(game, ExactObjective::potential, watch, nullptr, settings).value, truth.max_potential,
                    1e-9);
      }
    }
  }
}

/// A random small game made a crowd: preferred times on a coarse grid within 60 s and
/// windows so wide that every vehicle may take every slot (random trees, non-monotone
/// tables, asymmetric costs: random_small_instance's kinds).
Game crowded_small_game(Rng& rng) {
  for (;;) {
    Instance instance = testing::random_small_instance(rng, 7, 7);
    for (Vehicle& v : instance.vehicles) {
      v.preferred = 15.0 * static_cast<double>(rng.below(5));
      v.earliest = v.preferred - 1000;
      v.latest = v.preferred + 1000;
    }
    Game game(instance);
    if (game.vehicle_count() >= 4 && testing::profile_count(game) <= 40000) return game;
  }
}

TEST(Exact, CrowdedRandomGamesAgreeWithBruteForce) {
  // Every window meets every other: the search's bounds on what waiting members and the
  // group being formed can still reach do the most here, and must never cut an NE.
  Rng rng(42);
  int non_monotone = 0;
  for (int g = 0; g < 120; ++g) {
    const Game game = crowded_small_game(rng);
    for (int i = 0; i < game.vehicle_count(); ++i) {
      ASSERT_EQ(game.first_slot(i), 0);
      ASSERT_EQ(game.last_slot(i), game.slot_count() - 1) << "a crowd: every slot in every window";
    }
    non_monotone += !game.saving_nondecreasing();
    const BruteForce truth = brute_force(game);
    const Result en = solve(game, "enumerate");
    ASSERT_EQ(en.status, Status::optimal);
    std::set<Profile> found;
    for (const Equilibrium& e : en.report_as<EquilibriumSummary>()->equilibria) found.insert(e.profile);
    EXPECT_EQ(found, truth.equilibria) << "game " << g;
  }
  EXPECT_GT(non_monotone, 10);
  EXPECT_LT(non_monotone, 110);
}

/// k trucks to one destination at each of `times` (a ring of identical trucks), every
/// window holding every time, the paper's kp and kt.
Game identical_crowd(int k, const std::vector<double>& times) {
  std::string vehicles;
  int id = 0;
  for (double t : times) {
    for (int j = 0; j < k; ++j) {
      vehicles += std::string(vehicles.empty() ? "" : ",") + R"({"id":")" + std::to_string(++id) +
                  R"(","destination":"v2","preferred":)" + format_number(t) + R"(,"window":[-500,600]})";
    }
  }
  return testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":200000}]},
    "saving":{"model":"follower","kp":5e-5},"deviation":{"model":"linear","kt":0.015},
    "vehicles":[)" + vehicles + "]}");
}

TEST(Exact, IdenticalTrucksHaveOneEquilibriumPerSlotAsCountedByHand) {
  // Trucks to one destination: one that moves from a group of n1 to one of n2 >= n1 gains
  // at least kp L (1/n2 - 1/(n2 + 1)) >= kp L / (N (N - 1)) = 10 $ / 380 = 0.026 $ (N <= 20)
  // and loses at most 0.015 $/s x 1.2 s = 0.018 $ (slots 0.3 s apart): so an NE has them
  // all together, at any of the m slots, and every such profile is one (alone anywhere
  // saves nothing). m NE.
  for (const auto& [k, m] : std::vector<std::pair<int, int>>{{1, 3}, {2, 4}, {3, 5}, {4, 5}, {10, 2}}) {
    std::vector<double> times;
    for (int j = 0; j < m; ++j) times.push_back(0.3 * j);
    const Game game = identical_crowd(k, times);
    ASSERT_EQ(game.slot_count(), m);
    const Result en = solve(game, "enumerate");
    ASSERT_EQ(en.status, Status::optimal) << k << " x " << m;
    const EquilibriumSummary& sum = *en.report_as<EquilibriumSummary>();
    EXPECT_EQ(sum.exact_count.text(), std::to_string(m)) << k << " x " << m;
    for (const Equilibrium& e : sum.equilibria) {
      EXPECT_EQ(std::set<int>(e.profile.begin(), e.profile.end()).size(), 1u) << "all together";
    }
    if (testing::profile_count(game) <= 100000) {
      EXPECT_EQ(brute_force(game).equilibria.size(), static_cast<std::size_t>(m));
    }
  }
}

/// The objective's edge term per metre for a platoon of n, from its marginals.
std::vector<double> platoon_terms(const Game& game, Objective objective) {
  std::vector<double> term(1, 0.0);
  for (double h : game.marginals(objective)) term.push_back(term.back() + h);
  return term;
}

double objective_of(const Game& game, const Profile& s, Objective objective) {
  const Evaluation ev = evaluate(game, s);
  return objective == Objective::welfare ? ev.welfare : ev.potential;
}

TEST(Exact, LocalMovesEndWhereNoMemberAndNoWholeGroupGains) {
  // From random profiles of one-sub-game games (small random tables, and the paper's
  // trucks in dense windows, where platoons are large): after the local search no member
  // gains by a move alone, no slot's whole group gains by moving to a slot all its
  // members allow, and the objective never fell, each checked by evaluating the moved
  // profile (W for the welfare marginals, Phi for the utility's).
  Rng rng(91);
  std::vector<Game> games;
  for (int g = 0; g < 400 && games.size() < 60; ++g) {
    Game game = small_game(rng);
    if (independent_subgames(game).size() == 1) games.push_back(std::move(game));
  }
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    GeneratorOptions o;
    o.vehicles = 10 + static_cast<int>(seed % 4) * 4;
    o.alpha = 400;
    o.window = 300;
    o.seed = seed;
    Game game(generate_instance(o));
    if (independent_subgames(game).size() == 1) games.push_back(std::move(game));
  }
  ASSERT_GE(games.size(), 60U);
  StopWatch watch(Limits{}, nullptr);
  int group_moves_checked = 0;
  for (std::size_t g = 0; g < games.size(); ++g) {
    const Game& game = games[g];
    const auto groups = independent_subgames(game);
    const Subgame sub = make_subgame(game, groups.front());
    for (Objective objective : {Objective::welfare, Objective::utility}) {
      std::vector<int> slots(static_cast<std::size_t>(sub.size()));
      Profile start(static_cast<std::size_t>(game.vehicle_count()));
      for (int m = 0; m < sub.size(); ++m) {
        const int i = sub.vehicles[static_cast<std::size_t>(m)];
        slots[static_cast<std::size_t>(m)] =
            game.first_slot(i) + static_cast<int>(rng.below(static_cast<std::uint64_t>(game.action_count(i))));
        start[static_cast<std::size_t>(i)] = slots[static_cast<std::size_t>(m)];
      }
      improve_by_local_moves(sub, game.marginals(objective), platoon_terms(game, objective), slots, watch);
      Profile s(static_cast<std::size_t>(game.vehicle_count()));
      for (int m = 0; m < sub.size(); ++m)
        s[static_cast<std::size_t>(sub.vehicles[static_cast<std::size_t>(m)])] = slots[static_cast<std::size_t>(m)];
      game.check_profile(s);
      const double value = objective_of(game, s, objective);
      const double margin = 1e-9 * std::max(1.0, std::abs(value));
      EXPECT_GE(value, objective_of(game, start, objective) - margin) << "game " << g;
      for (int i = 0; i < game.vehicle_count(); ++i) {
        for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
          Profile moved = s;
          moved[static_cast<std::size_t>(i)] = t;
          EXPECT_LE(objective_of(game, moved, objective), value + margin) << "game " << g << " vehicle " << i;
        }
      }
      for (int from = 0; from < game.slot_count(); ++from) {
        int lo = 0;
        int hi = game.slot_count() - 1;
        bool any = false;
        for (int i = 0; i < game.vehicle_count(); ++i) {
          if (s[static_cast<std::size_t>(i)] != from) continue;
          any = true;
          lo = std::max(lo, game.first_slot(i));
          hi = std::min(hi, game.last_slot(i));
        }
        for (int to = lo; any && to <= hi; ++to) {
          Profile moved = s;
          for (int& slot : moved) slot = slot == from ? to : slot;
          EXPECT_LE(objective_of(game, moved, objective), value + margin) << "game " << g << " slot " << from;
          ++group_moves_checked;
        }
      }
    }
  }
  EXPECT_GT(group_moves_checked, 1000);
}

TEST(Exact, LocalMovesShiftAWholePlatoon) {
  // Four trucks to v4 preferring 0, 14, 16 and 30 s, all leaving at 0: each saves far more
  // in the platoon than its deviation costs, so no one moves alone, but the platoon as a
  // whole saves 28 s of deviation (0.42 $) at 14 s. The local search must find that.
  Instance instance;
  instance.network = RoadTree::build("v1", paper_road_segments());
  instance.saving = std::make_shared<FollowerSaving>(5e-5);
  instance.deviation = std::make_shared<LinearDeviation>(0.015);
  for (double t : {0.0, 14.0, 16.0, 30.0}) {
    Vehicle v;
    v.id = std::to_string(instance.vehicles.size() + 1);
    v.destination = instance.network.find_node("v4");
    v.preferred = t;
    v.earliest = t - 60;
    v.latest = t + 60;
    instance.vehicles.push_back(std::move(v));
  }
  const Game game(std::move(instance));
  const Subgame sub = make_subgame(game, {0, 1, 2, 3});
  StopWatch watch(Limits{}, nullptr);
  for (Objective objective : {Objective::welfare, Objective::utility}) {
    std::vector<int> slots(4, game.find_slot(0.0));
    const double before = objective_of(game, Profile(4, game.find_slot(0.0)), objective);
    improve_by_local_moves(sub, game.marginals(objective), platoon_terms(game, objective), slots, watch);
    Profile s(4);
    for (int m = 0; m < 4; ++m)
      s[static_cast<std::size_t>(sub.vehicles[static_cast<std::size_t>(m)])] = slots[static_cast<std::size_t>(m)];
    EXPECT_EQ(std::set<int>(s.begin(), s.end()).size(), 1U) << "the platoon stays together";
    EXPECT_NEAR(objective_of(game, s, objective), before + 0.015 * 28, 1e-9);
  }
}

TEST(Exact, SlotRelaxationBoundsTheOptimumAtEveryStep) {
  // Weak duality holds for any prices: after 0, 1, 3 or 30 subgradient steps (aimed at a
  // target far below, so the steps are large and the prices arbitrary) the bound is at
  // least the brute-force maximum, for W and Phi, on games of one sub-game.
  Rng rng(77);
  int checked = 0;
  for (int g = 0; g < 400 && checked < 120; ++g) {
    const Game game = small_game(rng);
    const auto groups = independent_subgames(game);
    if (groups.size() != 1) continue;
    ++checked;
    const BruteForce truth = brute_force(game);
    const Subgame sub = make_subgame(game, groups.front());
    StopWatch watch(Limits{}, nullptr);
    for (Objective objective : {Objective::welfare, Objective::utility}) {
      std::vector<double> term(1, 0.0);
      for (double h : game.marginals(objective)) term.push_back(term.back() + h);
      const double best = objective == Objective::welfare ? truth.optimum : truth.max_potential;
      for (int steps : {0, 1, 3, 30}) {
        SlotRelaxation relaxation(sub, term, watch);
        relaxation.optimise(best - 100, steps, [](const std::vector<int>&) { return -1e308; });
        if (steps == 0) continue;  // no prices yet: the bound is infinite
        EXPECT_GE(relaxation.total_bound() + 1e-9, best) << "game " << g << " steps " << steps;
      }
    }
  }
  EXPECT_GE(checked, 50);
}

TEST(Exact, PricedAndPlainProgramsAgreeBeyondBruteForce) {
  // Games of 12 to 16 vehicles in crowded windows (random trees, non-monotone tables, both
  // deviation models, and the paper's set-up): the program with every priced bound on and
  // the program with none must find the same maxima, and each maximiser must evaluate to it;
  // so must the program on masks of more than one word.
  Rng rng(4242);
  std::vector<Game> games;
  while (games.size() < 30) {
    Game game(testing::random_small_instance(rng, 16, 9));
    if (game.vehicle_count() >= 12) games.push_back(std::move(game));
  }
  for (std::uint64_t seed = 1; seed <= 10; ++seed)
    games.push_back(testing::paper_game(14, 300.0 * static_cast<double>(seed), seed));
  StopWatch watch(Limits{}, nullptr);
  for (std::size_t g = 0; g < games.size(); ++g) {
    for (ExactObjective objective : {ExactObjective::welfare, ExactObjective::potential}) {
      const Maximum priced = maximise(games[g], objective, watch, nullptr, DpSettings{0, 65});
      const Maximum plain = maximise(games[g], objective, watch, nullptr, DpSettings{1e300, 65});
      // The same program with lanes reused as windows close (what chains above 64 get).
      const Maximum lanes_priced = maximise(games[g], objective, watch, nullptr, DpSettings{0, 0});
      const Maximum lanes_plain = maximise(games[g], objective, watch, nullptr, DpSettings{1e300, 0});
      // The first exact pass stopped at once, so the neighbourhood search and a second pass follow.
      DpSettings retried{0, 0};
      retried.quick_pass_nodes = 1;
      const Maximum neighbourhoods = maximise(games[g], objective, watch, nullptr, retried);
      // Masks of two and four words (what frontiers above 64 lanes get); the second also
      // through the neighbourhood search, whose neighbourhoods are then one-word programs.
      DpSettings two_words{0, 0};
      two_words.lanes_at_least = 128;
      DpSettings four_words = retried;
      four_words.lanes_at_least = 256;
      const Maximum wide = maximise(games[g], objective, watch, nullptr, two_words);
      const Maximum wide_neighbourhoods = maximise(games[g], objective, watch, nullptr, four_words);
      ASSERT_TRUE(priced.proven && plain.proven && lanes_priced.proven && lanes_plain.proven && neighbourhoods.proven &&
                  wide.proven && wide_neighbourhoods.proven)
          << "game " << g;
      const double margin = 1e-9 * std::max(1.0, std::abs(plain.value));
      EXPECT_NEAR(priced.value, plain.value, margin) << "game " << g;
      EXPECT_NEAR(lanes_priced.value, plain.value, margin) << "game " << g;
      EXPECT_NEAR(lanes_plain.value, plain.value, margin) << "game " << g;
      EXPECT_NEAR(neighbourhoods.value, plain.value, margin) << "game " << g;
      EXPECT_NEAR(wide.value, plain.value, margin) << "game " << g;
      EXPECT_NEAR(wide_neighbourhoods.value, plain.value, margin) << "game " << g;
      const Evaluation ev = evaluate(games[g], priced.profile);
      EXPECT_NEAR(objective == ExactObjective::welfare ? ev.welfare : ev.potential, priced.value, 1e-9) << "game " << g;
    }
  }
}

TEST(Exact, TheIncumbentIsOptimalInEveryNeighbourhoodOfTenConsecutiveMembers) {
  // The program's incumbent alone (no exact pass), on chains of 14 to 22 trucks in narrow
  // windows: every block of ten members consecutive by first slot (the neighbourhood
  // search's smallest, at every fifth member), searched by brute force with the others
  // held, gains nothing over it; and it is at least as good as both sweeps' outcomes.
  DpSettings incumbent_only{0, 65};
  incumbent_only.exact_pass = false;
  StopWatch watch(Limits{}, nullptr);
  int blocks = 0;
  int improved_on_sweeps = 0;
  Rng rng(31);
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    GeneratorOptions o;
    o.vehicles = 14 + static_cast<int>(seed % 9);
    o.seed = seed;
    // The paper's trucks, destinations and tables, but one unbroken chain: a truck every
    // 30 to 40 s, each window holding its neighbours' times and at most one more.
    Instance instance = generate_instance(o);
    double t = 0;
    for (Vehicle& v : instance.vehicles) {
      t += rng.uniform(30, 40);
      v.preferred = t;
      v.earliest = t - 45;
      v.latest = t + 45;
    }
    const Game game(std::move(instance));
    for (ExactObjective objective : {ExactObjective::welfare, ExactObjective::potential}) {
      const auto value = [&](const Profile& s) {
        const Evaluation ev = evaluate(game, s);
        return objective == ExactObjective::welfare ? ev.welfare : ev.potential;
      };
      const Maximum found = maximise(game, objective, watch, nullptr, incumbent_only);
      game.check_profile(found.profile);
      const double sweeps = std::max(value(sweep_dynamics(game, Objective::utility, watch).profile),
                                     value(sweep_dynamics(game, Objective::welfare, watch).profile));
      EXPECT_GE(found.value, sweeps - 1e-9) << "seed " << seed;
      if (found.value > sweeps + 1e-6) ++improved_on_sweeps;
      for (const std::vector<int>& members : independent_subgames(game)) {
        if (members.size() <= 10) continue;
        std::vector<int> order = members;  // by first slot, ties by index, as the search takes them
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return game.first_slot(a) < game.first_slot(b); });
        for (std::size_t begin = 0; begin == 0 || begin + 5 < order.size(); begin += 5) {
          const std::vector<int> block(order.begin() + static_cast<std::ptrdiff_t>(begin),
                                       order.begin() + static_cast<std::ptrdiff_t>(std::min(order.size(), begin + 10)));
          long long profiles = 1;
          for (int i : block) profiles *= game.action_count(i);
          if (profiles > 300000) continue;
          ++blocks;
          Profile s = found.profile;
          double best = -1e308;
          for (long long code = 0; code < profiles; ++code) {
            long long rest = code;
            for (int i : block) {
              s[static_cast<std::size_t>(i)] = game.first_slot(i) + static_cast<int>(rest % game.action_count(i));
              rest /= game.action_count(i);
            }
            best = std::max(best, value(s));
          }
          EXPECT_LE(best, found.value + 1e-9 * std::max(1.0, std::abs(found.value)))
              << "seed " << seed << " block from " << begin;
        }
      }
    }
  }
  EXPECT_GE(blocks, 40);
  EXPECT_GE(improved_on_sweeps, 3);
}

TEST(Exact, IndependentSubgamesNeverShareASlotAndAnEdge) {
  Rng rng(9);
  for (int g = 0; g < 200; ++g) {
    const Game game(testing::random_small_instance(rng, 10, 8));
    const auto groups = independent_subgames(game);
    std::vector<int> group_of(static_cast<std::size_t>(game.vehicle_count()), -1);
    int total = 0;
    for (std::size_t k = 0; k < groups.size(); ++k) {
      for (int i : groups[k]) group_of[static_cast<std::size_t>(i)] = static_cast<int>(k);
      total += static_cast<int>(groups[k].size());
    }
    EXPECT_EQ(total, game.vehicle_count());
    for (int i = 0; i < game.vehicle_count(); ++i) {
      for (int j = 0; j < game.vehicle_count(); ++j) {
        if (group_of[static_cast<std::size_t>(i)] == group_of[static_cast<std::size_t>(j)]) continue;
        const bool overlap = game.first_slot(i) <= game.last_slot(j) && game.first_slot(j) <= game.last_slot(i);
        EXPECT_FALSE(overlap && game.root_branch(i) == game.root_branch(j));
      }
    }
  }
}

TEST(Exact, AdmissibleWindowsHoldEveryEquilibriumAndEveryMaximiser) {
  Rng rng(1729);
  int narrowed_ne = 0, narrowed_w = 0, games = 0;
  for (int g = 0; g < 300; ++g) {
    const Game game = small_game(rng);
    const std::vector<SlotRange> ne_windows = admissible_windows(game, Objective::utility);
    const std::vector<SlotRange> w_windows = admissible_windows(game, Objective::welfare);
    const auto inside = [&](const Profile& s, const std::vector<SlotRange>& windows) {
      for (int i = 0; i < game.vehicle_count(); ++i) {
        const SlotRange w = windows[static_cast<std::size_t>(i)];
        if (s[static_cast<std::size_t>(i)] < w.first || s[static_cast<std::size_t>(i)] > w.last) return false;
      }
      return true;
    };
    const BruteForce truth = brute_force(game);
    for (const Profile& s : truth.equilibria) EXPECT_TRUE(inside(s, ne_windows)) << "an NE outside, game " << g;
    for (long long code = 0; code < testing::profile_count(game); ++code) {
      const Profile s = testing::decode_profile(game, code);
      const Evaluation ev = evaluate(game, s);
      if (ev.welfare >= truth.optimum - 1e-12) {
        EXPECT_TRUE(inside(s, w_windows)) << "a W maximiser outside, game " << g;
      }
      if (ev.potential >= truth.max_potential - 1e-12) {
        EXPECT_TRUE(inside(s, ne_windows)) << "a Phi maximiser outside, game " << g;
      }
    }
    // The program on the narrowed windows (the default).
    const DpSettings narrowed;
    for (const bool welfare : {true, false}) {
      StopWatch watch(Limits{0, 0, 0}, nullptr);
      const Maximum m =
          maximise(game, welfare ? ExactObjective::welfare : ExactObjective::potential, watch, nullptr, narrowed);
      ASSERT_TRUE(m.proven);
      EXPECT_NEAR(m.value, welfare ? truth.optimum : truth.max_potential, 1e-9) << "game " << g;
    }
    bool cut_ne = false, cut_w = false;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      cut_ne = cut_ne || ne_windows[k].first > game.first_slot(i) || ne_windows[k].last < game.last_slot(i);
      cut_w = cut_w || w_windows[k].first > game.first_slot(i) || w_windows[k].last < game.last_slot(i);
      EXPECT_TRUE(game.first_slot(i) <= ne_windows[k].first && ne_windows[k].last <= game.last_slot(i));
    }
    narrowed_ne += cut_ne ? 1 : 0;
    narrowed_w += cut_w ? 1 : 0;
    ++games;
  }
  // The premise of the brute-force comparisons above, which search these same games with
  // the narrowed windows: narrowing happens in many of them.
  EXPECT_GE(narrowed_ne, 60);
  EXPECT_GE(narrowed_w, 60);
}

TEST(Exact, TinyLimitsReportLimitReachedWithAValidProfile) {
  const Game game = testing::paper_game(12, 300, 2);
  for (const char* name : {"enumerate", "optimum", "potential-max"}) {
    Options tiny;
    tiny.limits.nodes = 5;
    const Result r = solve(game, name, tiny);
    EXPECT_EQ(r.status, Status::limit_reached) << name;
    game.check_profile(r.profile);
    EXPECT_FALSE(r.message.empty());
    if (std::string(name) != "enumerate") {
      ASSERT_TRUE(r.bound.has_value());
      // The bound of a stopped search still bounds the true maximum.
      const Evaluation best = evaluate(game, solve(game, name).profile);
      EXPECT_GE(*r.bound + 1e-9, std::string(name) == "optimum" ? best.welfare : best.potential) << name;
    }
  }
  Options memory;
  memory.limits.memory_bytes = 1000;
  EXPECT_EQ(solve(game, "optimum", memory).status, Status::limit_reached);
}

TEST(Exact, StateTableKeepsEveryStateThroughItsGrowthsAndTimesThem) {
  StateTable<std::uint64_t, double> table;
  // Nothing measured yet: the first growths are not held back.
  EXPECT_EQ(table.seconds_to_grow(), 0.0);
  constexpr std::uint64_t kStates = 300000;
  for (std::uint64_t k = 0; k < kStates; ++k) {
    const auto [value, fresh] = table.try_emplace(k * 0x9E3779B97F4A7C15ULL, static_cast<double>(k));
    EXPECT_TRUE(fresh);
    EXPECT_EQ(*value, static_cast<double>(k));
  }
  EXPECT_EQ(table.size(), kStates);
  for (std::uint64_t k = 0; k < kStates; k += 997) {
    const double* value = table.find(k * 0x9E3779B97F4A7C15ULL);
    ASSERT_NE(value, nullptr);
    EXPECT_EQ(*value, static_cast<double>(k));
  }
  EXPECT_FALSE(table.try_emplace(0, -1.0).second);
  EXPECT_EQ(table.find(1), nullptr);
  // A table of hundreds of thousands of states took measurable time to grow, so the next
  // growth, twice as large, is predicted to take some.
  EXPECT_GT(table.seconds_to_grow(), 0.0);
}

TEST(Exact, CancelStopsEveryExactEngineWithItsBestSoFar) {
  const Game game = testing::paper_game(20, 1500, 1);
  std::atomic<bool> cancel{true};
  Hooks hooks;
  hooks.cancel = &cancel;
  for (const char* engine : {"dp", "milp"}) {
    if (!testing::has_engine(engine)) continue;
    Options options;
    options.values.set("engine", std::string(engine));
    for (const char* name : {"optimum", "potential-max"}) {
      const Result r = find_solver(name)->solve(game, options, hooks);
      EXPECT_EQ(r.status, Status::limit_reached) << name << " " << engine;
      EXPECT_EQ(r.message.rfind("interrupted", 0), 0u) << r.message << ": " << name << " " << engine;
      game.check_profile(r.profile);
    }
  }
  const Result en = find_solver("enumerate")->solve(game, Options{}, hooks);
  EXPECT_EQ(en.status, Status::limit_reached);
  EXPECT_TRUE(improvements(game, en.profile).empty()) << "the fallback is still an NE";
}

TEST(Exact, PriceRatiosFollowTheSpecForNonPositiveDenominators) {
  EXPECT_EQ(*welfare_ratio(10, 5), 2.0);
  EXPECT_EQ(*welfare_ratio(0, 0), 1.0);
  EXPECT_EQ(*welfare_ratio(1e-12, -1e-12), 1.0);
  EXPECT_FALSE(welfare_ratio(3, 0).has_value());
  EXPECT_FALSE(welfare_ratio(3, -1).has_value());
}

TEST(Exact, EveryShippedInstanceSatisfiesTheInvariants) {
  int checked = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(PLATOON_SOURCE_DIR) / "instances")) {
    if (entry.path().extension() != ".json") continue;
    const Game game(load_instance(entry.path().string()));
    const Result en = solve(game, "enumerate");
    ASSERT_EQ(en.status, Status::optimal) << entry.path();
    std::set<Profile> ne;
    for (const Equilibrium& e : en.report_as<EquilibriumSummary>()->equilibria) {
      ne.insert(e.profile);
      EXPECT_TRUE(improvements(game, e.profile).empty());
      EXPECT_GE(en.report_as<EquilibriumSummary>()->social_optimum + 1e-9, e.welfare);
    }
    EXPECT_TRUE(ne.count(solve(game, "potential-max").profile)) << entry.path();
    EXPECT_TRUE(ne.count(solve(game, "best-response").profile)) << entry.path();
    const double w_star = evaluate(game, solve(game, "optimum").profile).welfare;
    EXPECT_NEAR(w_star, en.report_as<EquilibriumSummary>()->social_optimum, 1e-9);
    EXPECT_GE(w_star + 1e-9, evaluate(game, solve(game, "cooperative-local").profile).welfare);
    ++checked;
  }
  EXPECT_GE(checked, 5) << "instances/ lost its files";
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(ExactCount, ProductsAreExactPastSixtyFourBits) {
  ExactCount c;
  EXPECT_EQ(c.text(), "1");
  // 3^50 = 717897987691852588770249, far past 2^64, by repeated small and large factors.
  for (int k = 0; k < 25; ++k) c.multiply(3);
  c.multiply(847288609443ULL);  // 3^25
  EXPECT_EQ(c.text(), "717897987691852588770249");
  EXPECT_FALSE(c.fits());
  EXPECT_EQ(count_json(c), nlohmann::ordered_json("717897987691852588770249"));
  ExactCount small(43);
  small.multiply(1000000007ULL);
  EXPECT_TRUE(small.fits());
  EXPECT_EQ(small.value(), 43000000301ULL);
  EXPECT_EQ(count_json(small), nlohmann::ordered_json(43000000301ULL));
  ExactCount zero(5);
  zero.multiply(0);
  EXPECT_EQ(zero.text(), "0");
}

/// Copies 1 to `copies` of `block`, each 100,000 s later than the one before (windows of
/// different copies never meet), appended to `into`'s vehicles.
void add_far_copies(Instance& into, const std::vector<Vehicle>& block, int copies) {
  for (int copy = 1; copy <= copies; ++copy) {
    for (Vehicle v : block) {
      v.id += "-" + std::to_string(copy);
      const double shift = 100000.0 * copy;
      v.preferred += shift;
      v.earliest += shift;
      v.latest += shift;
      into.vehicles.push_back(v);
    }
  }
}

TEST(ExactCount, EnumerateCountsTheProductOfIndependentSubGames) {
  // Far-apart copies of one small game: the count is the product of the copies' counts.
  const Game one = testing::paper_game(4, 300, 5);
  const Result single = find_solver("enumerate")->solve(one, Options{});
  const double per_copy = single.report_as<EquilibriumSummary>()->count;
  ASSERT_GE(per_copy, 3.0);
  Instance many = one.instance();
  add_far_copies(many, one.instance().vehicles, 59);
  const Game game(many);
  Options options;
  options.values.set("max-listed", std::int64_t{0});
  const Result r = find_solver("enumerate")->solve(game, options);
  ASSERT_EQ(r.status, Status::optimal);
  ExactCount expected;
  for (int copy = 0; copy < 60; ++copy) expected.multiply(static_cast<std::uint64_t>(per_copy));
  EXPECT_EQ(r.report_as<EquilibriumSummary>()->exact_count.text(), expected.text());
  EXPECT_FALSE(expected.fits()) << "the check is meant to pass 2^64";
}

TEST(ExactCount, AStoppedEnumerationBoundsThePriceOfAnarchyAndOfStability) {
  // Stopped inside a dense block, enumerate still returns an NE and bounds PoA from below
  // and PoS from above; the complete run's PoA and PoS must lie within them.
  Instance many = testing::paper_game(14, 600, 5).instance();
  add_far_copies(many, testing::paper_game(4, 300, 5).instance().vehicles, 5);
  const Game game(many);
  const Result full = find_solver("enumerate")->solve(game, Options{});
  ASSERT_EQ(full.status, Status::optimal);
  const EquilibriumSummary& truth = *full.report_as<EquilibriumSummary>();
  ASSERT_TRUE(truth.price_of_anarchy && truth.price_of_stability);
  int stopped = 0;
  // Node limits at fractions of what the complete search takes, so they stop it however
  // fast the search becomes.
  const std::int64_t whole = full.stats.nodes;
  ASSERT_GT(whole, 1000);
  for (std::int64_t nodes : {whole / 100, whole / 10, whole / 2}) {
    Options options;
    options.limits.nodes = nodes;
    const Result r = find_solver("enumerate")->solve(game, options);
    if (r.status == Status::optimal) continue;
    ++stopped;
    const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
    for (int i = 0; i < game.vehicle_count(); ++i)
      EXPECT_LE(plain_best_response(game, r.profile, i, Objective::utility).gain, kTolerance) << nodes;
    ASSERT_TRUE(sum.price_of_anarchy_at_least.has_value()) << nodes;
    EXPECT_LE(*sum.price_of_anarchy_at_least, *truth.price_of_anarchy + 1e-9) << nodes;
    EXPECT_GE(*sum.price_of_anarchy_at_least, 1.0 - 1e-9) << nodes;
    if (sum.price_of_stability_at_most) {
      EXPECT_GE(*sum.price_of_stability_at_most, *truth.price_of_stability - 1e-9);
    }
    EXPECT_LE(sum.worst_welfare, truth.best_welfare + 1e-9) << nodes;
    EXPECT_GE(sum.worst_welfare, truth.worst_welfare - 1e-9) << nodes;
  }
  EXPECT_GE(stopped, 2) << "the limits are meant to stop the search";
}

TEST(ExactCount, AStoppedEnumerationCountsEverySubGameEasierThanTheOneItStoppedIn) {
  // A dense block of 20 trucks (first in the file, so it holds the smallest vehicle index)
  // and 30 far-apart copies of a small game: under a node limit the search takes the
  // narrow copies first, so the count's lower bound is their product, not 1.
  const Game one = testing::paper_game(4, 300, 5);
  const double per_copy = find_solver("enumerate")->solve(one, Options{}).report_as<EquilibriumSummary>()->count;
  ASSERT_GE(per_copy, 3.0);
  Instance many = testing::paper_game(20, 1500, 6).instance();
  add_far_copies(many, one.instance().vehicles, 30);
  const Game game(many);
  Options options;
  options.limits.nodes = 50000;  // the copies take a few hundred; the block more than 10^6
  const Result r = find_solver("enumerate")->solve(game, options);
  ASSERT_EQ(r.status, Status::limit_reached);
  // The block's own narrow sub-games may multiply it further; taken in file order the
  // search stopped in the block before any copy (a bound of at most 150).
  EXPECT_GE(r.report_as<EquilibriumSummary>()->count, std::pow(per_copy, 30));
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

/// The count, the best and the worst NE's W of `sum` are brute force's, and its worst NE
/// is one of brute force's NE.
void expect_brute_force_equilibria(const Game& game, const BruteForce& truth, const EquilibriumSummary& sum,
                                   std::size_t g) {
  EXPECT_EQ(sum.exact_count.text(), std::to_string(truth.equilibria.size())) << "game " << g;
  double worst = 1e308, best = -1e308;
  for (const Profile& s : truth.equilibria) {
    worst = std::min(worst, evaluate(game, s).welfare);
    best = std::max(best, evaluate(game, s).welfare);
  }
  EXPECT_NEAR(sum.best_welfare, best, 1e-9) << "game " << g;
  EXPECT_NEAR(sum.worst_welfare, worst, 1e-9) << "game " << g;
  EXPECT_TRUE(truth.equilibria.count(sum.worst)) << "the worst NE is an NE, game " << g;
}

TEST(FrontierCount, AgreesWithBruteForceOnRandomAndCrowdedGames) {
  // Every sub-game counted over the frontier (frontier-from 0, lanes reused as windows
  // close): the count, the best and the worst NE must be brute force's, on random trees
  // with non-monotone tables and asymmetric deviation costs and on the paper's set-up.
  Rng rng(2718);
  std::vector<Game> games;
  for (int g = 0; g < 200; ++g) games.push_back(small_game(rng));
  for (double alpha : {0.0, 200.0, 700.0})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) games.push_back(testing::paper_game(6, alpha, seed));
  Options counted;
  counted.values.set("frontier-from", std::int64_t{0});
  for (std::size_t g = 0; g < games.size(); ++g) {
    const Game& game = games[g];
    const BruteForce truth = brute_force(game);
    const Result r = solve(game, "enumerate", counted);
    ASSERT_EQ(r.status, Status::optimal) << "game " << g;
    const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
    expect_brute_force_equilibria(game, truth, sum, g);
    EXPECT_TRUE(truth.equilibria.count(r.profile)) << "the best NE is an NE, game " << g;
    const auto poa = welfare_ratio(truth.optimum, sum.worst_welfare);
    ASSERT_EQ(sum.price_of_anarchy.has_value(), poa.has_value()) << "game " << g;
    if (poa) {
      EXPECT_NEAR(*sum.price_of_anarchy, *poa, 1e-9);
    }
  }
}

TEST(FrontierCount, AgreesWithTheListingWhereManyMembersAreFreeAtOnce) {
  // Dense windows leave more than six members free at a slot, where the program prunes a
  // member left waiting that no later slot can satisfy: brute force cannot reach these
  // sizes, the listing search (checked against it above) can.
  Options counted, listed;
  counted.values.set("frontier-from", std::int64_t{0});
  listed.values.set("max-listed", std::int64_t{1000000});
  for (const auto& [n, alpha, seed] : std::vector<std::tuple<int, double, std::uint64_t>>{
           {10, 100, 1}, {10, 150, 2}, {11, 200, 3}, {11, 200, 4}, {12, 200, 2}}) {
    const Game game = testing::paper_game(n, alpha, seed);
    const Result a = solve(game, "enumerate", counted);
    const Result b = solve(game, "enumerate", listed);
    ASSERT_EQ(a.status, Status::optimal);
    ASSERT_EQ(b.status, Status::optimal);
    const EquilibriumSummary& x = *a.report_as<EquilibriumSummary>();
    const EquilibriumSummary& y = *b.report_as<EquilibriumSummary>();
    EXPECT_EQ(x.exact_count.text(), y.exact_count.text()) << "N = " << n << ", seed " << seed;
    EXPECT_NEAR(x.best_welfare, y.best_welfare, 1e-9) << "N = " << n << ", seed " << seed;
    EXPECT_NEAR(x.worst_welfare, y.worst_welfare, 1e-9) << "N = " << n << ", seed " << seed;
    EXPECT_GE(y.count, 10.0) << "meant to have many NE";
  }
}

TEST(FrontierCount, ListingHandsASubgameWithMoreThanMaxListedToTheFrontier) {
  // With max-listed 2 every sub-game with a third NE is listed to two and then counted
  // over the frontier: the count, best and worst must still be brute force's, and the two
  // listed products the first two a full listing gives.
  Rng rng(1414);
  std::vector<Game> games;
  for (int g = 0; g < 120; ++g) games.push_back(small_game(rng));
  for (std::uint64_t seed = 1; seed <= 3; ++seed) games.push_back(testing::paper_game(7, 300, seed));
  Options short_list, long_list;
  short_list.values.set("max-listed", std::int64_t{2});
  int handed_over = 0;
  for (std::size_t g = 0; g < games.size(); ++g) {
    const Game& game = games[g];
    const BruteForce truth = brute_force(game);
    const Result r = solve(game, "enumerate", short_list);
    ASSERT_EQ(r.status, Status::optimal) << "game " << g;
    const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
    expect_brute_force_equilibria(game, truth, sum, g);
    const Result listed = solve(game, "enumerate", long_list);
    const EquilibriumSummary& full = *listed.report_as<EquilibriumSummary>();
    ASSERT_EQ(sum.equilibria.size(), std::min<std::size_t>(2, full.equilibria.size())) << "game " << g;
    for (std::size_t k = 0; k < sum.equilibria.size(); ++k)
      EXPECT_EQ(sum.equilibria[k].profile, full.equilibria[k].profile) << "game " << g << ", NE " << k;
    if (truth.equilibria.size() > 2) ++handed_over;
  }
  EXPECT_GE(handed_over, 20) << "too few games exercise the hand-over";
}

/// W of the members of `group` alone under `profile` (a sub-game's share of W).
double group_welfare(const Game& game, const Profile& profile, const std::vector<int>& group) {
  const Evaluation ev = evaluate(game, profile);
  double welfare = 0;
  for (int v : group) welfare += ev.utilities[static_cast<std::size_t>(v)];
  return welfare;
}

TEST(FrontierBest, BranchAndBoundFindsBruteForcesBestEquilibriumOfEverySubgame) {
  // From the worst NE's W (every pass of lowered floors runs), from the best NE's own and
  // from above it (no NE reaches that): the best NE of each independent sub-game must be brute force's,
  // and its slots, put into brute force's best NE, an NE. Random trees, non-monotone
  // tables, asymmetric deviation costs and the paper's set-up.
  Rng rng(4242);
  std::vector<Game> games;
  games.reserve(156);
  for (int g = 0; g < 150; ++g) games.push_back(small_game(rng));
  for (double alpha : {200.0, 700.0})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) games.push_back(testing::paper_game(7, alpha, seed));
  int searched = 0;
  for (std::size_t g = 0; g < games.size(); ++g) {
    const Game& game = games[g];
    const BruteForce truth = brute_force(game);
    if (truth.equilibria.empty()) continue;
    for (const std::vector<int>& group : independent_subgames(game)) {
      double best = -1e308, worst = 1e308;
      Profile best_profile;
      for (const Profile& p : truth.equilibria) {
        const double w = group_welfare(game, p, group);
        if (w > best) {
          best = w;
          best_profile = p;
        }
        worst = std::min(worst, w);
      }
      const Subgame sub = make_subgame(game, group, true);
      StopWatch watch(Limits{0, 0, 0}, nullptr);
      std::optional<LocalEquilibrium> found;
      ASSERT_TRUE(best_equilibrium(game, sub, worst, watch, found)) << "game " << g;
      ASSERT_TRUE(found) << "an NE reaches the known one's W, game " << g;
      EXPECT_NEAR(found->welfare, best, 1e-9) << "game " << g;
      Profile p = best_profile;
      for (std::size_t k = 0; k < group.size(); ++k) p[static_cast<std::size_t>(group[k])] = found->slots[k];
      EXPECT_TRUE(truth.equilibria.count(p)) << "the best NE is an NE, game " << g;
      EXPECT_NEAR(group_welfare(game, p, group), best, 1e-9) << "game " << g;
      if (best > worst + 1e-6) ++searched;
      // From the best NE's own W the search still ends there, and from above it finds none.
      std::optional<LocalEquilibrium> again, none;
      ASSERT_TRUE(best_equilibrium(game, sub, best, watch, again)) << "game " << g;
      ASSERT_TRUE(again) << "game " << g;
      EXPECT_NEAR(again->welfare, best, 1e-9) << "game " << g;
      ASSERT_TRUE(best_equilibrium(game, sub, best + 1e-3, watch, none)) << "game " << g;
      EXPECT_FALSE(none) << "no NE beats the best, game " << g;
    }
  }
  EXPECT_GE(searched, 40) << "too few sub-games with two NE of different W";
}

TEST(FrontierBest, BranchAndBoundAgreesWithTheListingWhereManyMembersAreFreeAtOnce) {
  // Dense windows: many waiting members with different thresholds at once, where states
  // are dropped as dominated. From the worst NE's W, the best NE of the whole game (the
  // sub-games' best added up) must be the full listing's.
  Options listed;
  listed.values.set("max-listed", std::int64_t{1000000});
  for (const auto& [n, alpha, seed] : std::vector<std::tuple<int, double, std::uint64_t>>{
           {10, 100, 1}, {10, 150, 2}, {11, 200, 3}, {11, 200, 4}, {12, 200, 2}, {14, 300, 1}, {14, 300, 2}}) {
    const Game game = testing::paper_game(n, alpha, seed);
    const Result all = solve(game, "enumerate", listed);
    ASSERT_EQ(all.status, Status::optimal);
    const EquilibriumSummary& sum = *all.report_as<EquilibriumSummary>();
    double best = 0;
    for (const std::vector<int>& group : independent_subgames(game)) {
      const Subgame sub = make_subgame(game, group, true);
      StopWatch watch(Limits{0, 0, 0}, nullptr);
      std::optional<LocalEquilibrium> found;
      ASSERT_TRUE(best_equilibrium(game, sub, group_welfare(game, sum.worst, group), watch, found));
      ASSERT_TRUE(found);
      best += found->welfare;
    }
    EXPECT_NEAR(best, sum.best_welfare, 1e-9) << "N = " << n << ", seed " << seed;
  }
}

/// Branch and bound from the count's worst NE against the count's best on every sub-game
/// of at least `smallest` members, adding to `compared`.
void expect_best_as_counted(const Game& game, std::size_t smallest, int& compared) {
  const std::vector<SlotRange> windows = admissible_windows(game, Objective::utility);
  for (const std::vector<int>& group : independent_subgames(game, windows)) {
    if (group.size() < smallest) continue;
    const Subgame sub = make_subgame(game, group, true, windows_of(windows, group));
    StopWatch watch(Limits{0, 0, 0}, nullptr);
    FrontierEquilibria counted;
    ASSERT_TRUE(count_equilibria(game, sub, watch, counted));
    std::optional<LocalEquilibrium> found;
    ASSERT_TRUE(best_equilibrium(game, sub, counted.worst.welfare, watch, found));
    ASSERT_TRUE(found) << group.size() << " trucks";
    EXPECT_NEAR(found->welfare, counted.best.welfare, 1e-9) << group.size() << " trucks";
    ++compared;
  }
}

TEST(FrontierBest, BranchAndBoundAgreesWithTheCountOnADayOfFourHundredTrucks) {
  // Chains of up to a hundred trucks, which brute force cannot reach and the count
  // finishes: from the worst NE's W, the best must be the count's.
  int compared = 0;
  expect_best_as_counted(testing::paper_game(400, 86400, 1), 20, compared);
  EXPECT_GE(compared, 3);
}

TEST(FrontierBest, BranchAndBoundKeepsTheStatesDominanceMustNotDrop) {
  // Days where dropping dominated states decides the answer: a state is dropped only for
  // one that asks no more of every member still to come (a decided member's number at
  // least its, a waiting one's at most). Found among 360 paper games of 16-60 trucks by
  // turning one direction: with the waiting members' reversed, branch and bound misses
  // the best NE of three of these days (by 0.8-0.9 $), with the decided members' the
  // fourth (by 0.017 $). Each sub-game's best against the count's.
  int compared = 0;
  for (const auto& [n, alpha, seed] : std::vector<std::tuple<int, double, std::uint64_t>>{
           {24, 5000, 12}, {30, 2400, 7}, {30, 5000, 4}, {24, 2400, 7}}) {
    SCOPED_TRACE("N = " + std::to_string(n) + ", seed " + std::to_string(seed));
    expect_best_as_counted(testing::paper_game(n, alpha, seed), 5, compared);
  }
  EXPECT_GE(compared, 4);
}

/// A chain of `blocks` pairs, one sub-game: pair j (to v3 for even j, v4 for odd j) wants
/// slots j T and j T + 60; the first truck's window is its slot and its partner's, the
/// second's reaches the next pair's first slot, which chains the pairs. Pairs to different
/// branches share only a 1e-6 m root edge (worth far below the tolerance), so each pair
/// has exactly 2 NE (together at either slot) and the chain 2^blocks; W* takes every pair
/// together at a cost of one 60 s deviation.
Game chain_of_pairs(int blocks) {
  std::string vehicles;
  const double period = 600;
  for (int j = 0; j < blocks; ++j) {
    const double p = period * j;
    const std::string to = j % 2 == 0 ? "v3" : "v4";
    if (j > 0) vehicles += ",";
    vehicles += "{\"id\": \"x" + std::to_string(j) + "\", \"destination\": \"" + to +
                "\", \"preferred\": " + std::to_string(p) + ", \"window\": [" + std::to_string(p) + ", " +
                std::to_string(p + 60) + "]},";
    vehicles += "{\"id\": \"y" + std::to_string(j) + "\", \"destination\": \"" + to +
                "\", \"preferred\": " + std::to_string(p + 60) + ", \"window\": [" + std::to_string(p) + ", " +
                std::to_string(p + period) + "]}";
  }
  return testing::game_from_json(R"({"format": "platoon-instance/1", "name": "chain-of-pairs",
    "network": {"origin": "v1", "edges": [{"from": "v1", "to": "v2", "length": 1e-6},
      {"from": "v2", "to": "v3", "length": 100000}, {"from": "v2", "to": "v4", "length": 100000}]},
    "saving": {"model": "table", "values": [0, 0.0001]},
    "deviation": {"model": "linear", "kt": 0.01},
    "vehicles": [)" + vehicles + "]}");
}

TEST(FrontierCount, ShortChainsOfPairsAgreeWithBruteForce) {
  for (int blocks = 1; blocks <= 4; ++blocks) {
    const Game game = chain_of_pairs(blocks);
    const BruteForce truth = brute_force(game);
    Options counted;
    counted.values.set("frontier-from", std::int64_t{0});
    const Result r = solve(game, "enumerate", counted);
    EXPECT_EQ(truth.equilibria.size(), std::size_t{1} << blocks) << blocks << " blocks";
    EXPECT_EQ(r.report_as<EquilibriumSummary>()->exact_count.text(), std::to_string(truth.equilibria.size()))
        << blocks << " blocks";
  }
}

TEST(FrontierCount, AChainOfPairsHasTwoToTheBlocksEquilibria) {
  const int blocks = 70;  // 140 vehicles in one chain: past the listing's 64 and 2^64
  const Game game = chain_of_pairs(blocks);
  ASSERT_EQ(independent_subgames(game).size(), 1u);
  Options options;
  options.values.set("max-listed", std::int64_t{0});
  const Result r = solve(game, "enumerate", options);
  ASSERT_EQ(r.status, Status::optimal) << r.message;
  const EquilibriumSummary& sum = *r.report_as<EquilibriumSummary>();
  ExactCount expected;
  for (int j = 0; j < blocks; ++j) expected.multiply(2);
  EXPECT_EQ(sum.exact_count.text(), expected.text());
  EXPECT_EQ(sum.exact_count.text(), "1180591620717411303424");
  // Each pair together saves 2 f(2) = 0.0002 $/m over 100 km and pays 60 s x 0.01 $/s.
  const double per_pair = 0.0002 * 100000 - 0.6;
  EXPECT_NEAR(sum.social_optimum, blocks * per_pair, 1e-6);
  EXPECT_TRUE(sum.optimum_proven);
  EXPECT_NEAR(sum.best_welfare, blocks * per_pair, 1e-6);
  EXPECT_NEAR(sum.worst_welfare, blocks * per_pair, 1e-6);
  EXPECT_TRUE(improvements(game, r.profile).empty());
  EXPECT_TRUE(improvements(game, sum.worst).empty());
  // The lanes: no more than the pairs whose windows overlap.
  const Result pot = solve(game, "potential-max");
  ASSERT_EQ(pot.status, Status::optimal);
  EXPECT_TRUE(improvements(game, pot.profile).empty());
  EXPECT_LE(frontier_width(game, independent_subgames(game).front()).width, 4);
}

TEST(ExactCount, SumsAndProductsOfLargeCounts) {
  ExactCount a(0xffffffffffffffffULL);
  a.add(ExactCount(1));
  EXPECT_EQ(a.text(), "18446744073709551616");  // 2^64
  ExactCount b = a;
  b.multiply(a);
  EXPECT_EQ(b.text(), "340282366920938463463374607431768211456");  // 2^128
  b.add(b);
  EXPECT_EQ(b.text(), "680564733841876926926749214863536422912");
  EXPECT_NEAR(b.approximate(), 6.80564733841876926926749214863536422912e38, 1e24);
  EXPECT_TRUE(ExactCount(0).is_zero());
}

}  // namespace
}  // namespace platoon
