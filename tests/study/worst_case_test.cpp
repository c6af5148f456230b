// The worst-case search: its losses against brute force and hand calculations, its
// searches on N = 2 where the maxima are known, reproducibility, its files and its config.
#include "study/worst_case.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/generator.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

namespace fs = std::filesystem;

// The paper's set-up for two trucks bound for v12 (v1-v2-v6-v8-v10-v12: 284 km shared):
// together each saves a = f(2) L = (kp / 2) 284,000 = 7.1 $, the one that waits g seconds
// pays kt g. Joining gains 7.1 - 0.015 g, so with g > 7.1 / 0.015 = 473.33 s (and g <= 500,
// inside the windows) leaving alone is the only NE (W = 0) while the pair is worth
// W* = 14.2 - 0.015 g > 0.
constexpr double kSharedSaving = 2.5e-5 * 284000;  // a, $

Game two_trucks(const std::string& destination, double gap) {
  SearchConfig c;
  c.vehicles = {2};
  c.destinations = {destination};
  InstanceBox box(c, 2);
  // Unit coordinates of t1 = 0 and t2 = gap on the box [0, 1500].
  return Game(box.instance({0.0, gap / 1500.0}));
}

EquilibriumSummary ne_summary(const Game& game) {
  const Result r = find_solver("enumerate")->solve(game, {});
  return *r.report_as<EquilibriumSummary>();
}

TEST(WorstCase, TwoTruckExampleLosesAllOfWStarAtTheWorstNe) {
  for (double g : {480.0, 490.0, 500.0}) {
    SCOPED_TRACE(g);
    const Game game = two_trucks("v12", g);
    const EquilibriumSummary s = ne_summary(game);
    EXPECT_NEAR(s.worst_welfare, 0.0, 1e-12);
    EXPECT_NEAR(s.social_optimum, 2 * kSharedSaving - 0.015 * g, 1e-9);
    EXPECT_DOUBLE_EQ(*measure_loss(game, LossMeasure::anarchy).value, 1.0);
    // Together is not an NE either (the waiting truck would leave), so even the best NE
    // and the potential's maximiser (Phi = a - kt g < 0 together) lose everything.
    EXPECT_DOUBLE_EQ(*measure_loss(game, LossMeasure::stability).value, 1.0);
    EXPECT_DOUBLE_EQ(*measure_loss(game, LossMeasure::potential_max).value, 1.0);
    // The cooperative search's first truck moves to the second: it finds W*.
    EXPECT_NEAR(*measure_loss(game, LossMeasure::cooperative).value, 0.0, 1e-12);
  }
  // Closer than 473.33 s the pair is the only NE, and every measure is 0.
  const Game close = two_trucks("v12", 400);
  for (LossMeasure m : loss_measures()) EXPECT_NEAR(*measure_loss(close, m).value, 0.0, 1e-12) << to_string(m);
}

TEST(WorstCase, DynamicsLoseEverythingOnlyOnTheToleranceSliver) {
  // At g = a / kt joining gains 0 (within 1e-9): both "alone" and "together" are NE, and
  // Algorithm 1 stays alone (a move must gain more than 1e-9), losing the best NE's W.
  const Game tie = two_trucks("v12", kSharedSaving / 0.015);
  EXPECT_DOUBLE_EQ(*measure_loss(tie, LossMeasure::dynamics).value, 1.0);
  EXPECT_EQ(ne_summary(tie).count, 3);  // alone, and together at either truck's time
  // A millisecond closer, joining gains 1.5e-5 $: Algorithm 1 joins, the only NE.
  const LossValue closer = measure_loss(two_trucks("v12", kSharedSaving / 0.015 - 1e-3), LossMeasure::dynamics);
  ASSERT_TRUE(closer.value) << closer.skipped;
  EXPECT_NEAR(*closer.value, 0.0, 1e-12);
  // A millisecond further, alone is the only NE: its W is 0, so there is no loss to measure.
  const LossValue further = measure_loss(two_trucks("v12", kSharedSaving / 0.015 + 1e-3), LossMeasure::dynamics);
  EXPECT_EQ(further.skipped, "the best NE's W is not positive");
}

TEST(WorstCase, InstancesWithoutALossAreSkippedWithTheReason) {
  // More than 500 s apart the trucks cannot meet: W* = 0.
  const LossValue v = measure_loss(two_trucks("v12", 700), LossMeasure::stability);
  EXPECT_FALSE(v.value);
  EXPECT_EQ(v.skipped, "W* is not positive");
  const LossValue d = measure_loss(two_trucks("v12", 700), LossMeasure::dynamics);
  EXPECT_EQ(d.skipped, "the best NE's W is not positive");
}

/// SPEC §2's sweeps from s = t on plain values: each vehicle in file order takes its plain
/// best response for `objective` until a whole round moves nobody (Algorithm 1 for the
/// utility, the cooperative local search for W).
Profile plain_sweeps(const Game& game, Objective objective) {
  Profile s = game.preferred_profile();
  for (bool moved = true; moved;) {
    moved = false;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      const Improvement step = plain_best_response(game, s, i, objective);
      if (step.gain > kTolerance) {
        s[static_cast<std::size_t>(i)] = step.slot;
        moved = true;
      }
    }
  }
  return s;
}

TEST(WorstCase, LossesEqualBruteForceOnSmallGames) {
  Rng rng(20261214);
  int checked = 0, dynamics_checked = 0, lossy_cooperative = 0, lossy_dynamics = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Game game(testing::random_small_instance(rng, 5, 6));
    const long long profiles = testing::profile_count(game);
    double w_star = -1e300, best_ne = -1e300, worst_ne = 1e300, phi_max = -1e300;
    std::vector<double> phi_max_welfare;
    std::vector<std::pair<double, double>> all;  // (Phi, W)
    for (long long code = 0; code < profiles; ++code) {
      const Profile s = testing::decode_profile(game, code);
      const Evaluation e = evaluate(game, s);
      w_star = std::max(w_star, e.welfare);
      bool ne = true;
      for (int i = 0; i < game.vehicle_count() && ne; ++i) {
        ne = plain_best_response(game, s, i, Objective::utility).gain <= kTolerance;
      }
      if (ne) {
        best_ne = std::max(best_ne, e.welfare);
        worst_ne = std::min(worst_ne, e.welfare);
      }
      phi_max = std::max(phi_max, e.potential);
      all.emplace_back(e.potential, e.welfare);
    }
    // The potential's maximiser is compared only where it is unique (to 1e-7 in Phi), so
    // that no tie rule enters the comparison.
    int maximisers = 0;
    double w_at_phi_max = 0;
    for (const auto& [phi, w] : all) {
      if (phi >= phi_max - 1e-7) {
        ++maximisers;
        w_at_phi_max = w;
      }
    }
    if (!(w_star > 1e-6)) continue;
    ++checked;
    SCOPED_TRACE(trial);
    EXPECT_NEAR(*measure_loss(game, LossMeasure::stability).value, (w_star - best_ne) / w_star, 1e-9);
    EXPECT_NEAR(*measure_loss(game, LossMeasure::anarchy).value, (w_star - worst_ne) / w_star, 1e-9);
    if (maximisers == 1) {
      EXPECT_NEAR(*measure_loss(game, LossMeasure::potential_max).value, (w_star - w_at_phi_max) / w_star, 1e-9);
    }
    const double w_cooperative = evaluate(game, plain_sweeps(game, Objective::welfare)).welfare;
    EXPECT_NEAR(*measure_loss(game, LossMeasure::cooperative).value, (w_star - w_cooperative) / w_star, 1e-9);
    if (best_ne > 1e-6) {
      const double w_dynamics = evaluate(game, plain_sweeps(game, Objective::utility)).welfare;
      const LossValue d = measure_loss(game, LossMeasure::dynamics);
      EXPECT_NEAR(*d.value, (best_ne - w_dynamics) / best_ne, 1e-9);
      EXPECT_GE(*d.value, -1e-12);  // Algorithm 1 ends at an NE, never above the best
      ++dynamics_checked;
      lossy_dynamics += *d.value > 1e-6 ? 1 : 0;
    }
    lossy_cooperative += (w_star - w_cooperative) / w_star > 1e-6 ? 1 : 0;
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(dynamics_checked, 100);
  // Both losses must be non-zero somewhere, or a measure stuck at 0 would pass.
  EXPECT_GT(lossy_cooperative, 0);
  EXPECT_GT(lossy_dynamics, 0);
}

SearchConfig two_truck_search(const std::string& destination, std::vector<std::string> algorithms) {
  SearchConfig c = parse_search_config(R"({"vehicles": [2], "evaluations": 400})");
  c.destinations = {destination};
  c.algorithms = std::move(algorithms);
  return c;
}

std::vector<std::string> every_algorithm() {
  if (!nlopt_available()) return {"random"};
  return {"DIRECT-L", "CRS2-LM", "ISRES", "MLSL", "ESCH", "random"};
}

TEST(WorstCase, TwoTruckSearchesFindTheHandCalculatedMaxima) {
  // Two trucks to v12 in the paper's box (times in [0, 1500], +-500 s), g = |t1 - t2|:
  //  - stability and potential-max loss: 1 for 473.33 < g < 946.67 within the windows,
  //    i.e. on 473.33 < g <= 500 (see two_trucks); a region of positive measure.
  //  - cooperative loss: 0 everywhere: the first truck's welfare move joins the second
  //    whenever W* = 14.2 - 0.015 g > 0, which is W*.
  //  - dynamics loss: 0 except on g = 473.33 +- 1e-9 / 0.015 (the tolerance sliver of the
  //    test above), which has measure ~1e-7 s: no search of 400 points meets it.
  const SearchConfig c = two_truck_search("v12", every_algorithm());
  const InstanceBox box(c, 2);
  for (const std::string& a : c.algorithms) {
    SCOPED_TRACE(a);
    for (LossMeasure m : {LossMeasure::stability, LossMeasure::potential_max}) {
      const SearchRun r = search_one(c, box, m, a);
      ASSERT_TRUE(r.found);
      EXPECT_DOUBLE_EQ(r.best, 1.0) << to_string(m);
      EXPECT_LE(r.evaluations, c.evaluations);
    }
    for (LossMeasure m : {LossMeasure::cooperative, LossMeasure::dynamics}) {
      const SearchRun r = search_one(c, box, m, a);
      ASSERT_TRUE(r.found);
      EXPECT_NEAR(r.best, 0.0, 1e-12) << to_string(m);
    }
  }
  // Bound for v5 (320 km shared, a = 8 $ > 0.015 * 500): together is an NE at every gap
  // the windows allow, so the best NE is the optimum and the stability loss is 0.
  const SearchConfig v5 = two_truck_search("v5", every_algorithm());
  const InstanceBox box5(v5, 2);
  for (const std::string& a : v5.algorithms) {
    const SearchRun r = search_one(v5, box5, LossMeasure::stability, a);
    ASSERT_TRUE(r.found) << a;
    EXPECT_NEAR(r.best, 0.0, 1e-12) << a;
    EXPECT_GT(r.skipped, 0) << a;  // the gaps over 500 s, where W* = 0
  }
}

TEST(WorstCase, TheSameSeedGivesTheSameRun) {
  SearchConfig c = parse_search_config(R"({"vehicles": [4], "evaluations": 300, "starts": 3})");
  const InstanceBox box(c, 4);
  for (const std::string& a : every_algorithm()) {
    SCOPED_TRACE(a);
    const SearchRun first = search_one(c, box, LossMeasure::cooperative, a);
    const SearchRun second = search_one(c, box, LossMeasure::cooperative, a);
    EXPECT_EQ(first.evaluations, second.evaluations);
    EXPECT_EQ(first.best, second.best);
    EXPECT_EQ(first.best_point, second.best_point);
    EXPECT_EQ(first.best_evaluation, second.best_evaluation);
    ASSERT_EQ(first.progress.size(), second.progress.size());
    for (std::size_t k = 0; k < first.progress.size(); ++k) {
      EXPECT_EQ(first.progress[k].evaluation, second.progress[k].evaluation);
      EXPECT_EQ(first.progress[k].best, second.progress[k].best);
    }
    c.seed = 2;
    const SearchRun other = search_one(c, box, LossMeasure::cooperative, a);
    c.seed = 1;
    if (a != "DIRECT-L") {  // DIRECT-L uses no random numbers
      EXPECT_NE(other.best_point, first.best_point);
    }
  }
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("platoon-worst-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  return d;
}

/// Every worst.csv row of `dir`: its instance file, re-solved, gives exactly its value.
/// A two-truck instance's loss by hand (see two_trucks): a = f(2) L is each truck's saving
/// on the shared length L, c the mover's deviation cost to join the other; apart W = Phi =
/// 0, together W = 2a - c and Phi = a - c (relative to apart), together is an NE when
/// c - a <= tol and apart is one when a - c <= tol; Algorithm 1 and the cooperative search
/// both move the first truck to the second when that gains.
double two_truck_loss(const Game& game, LossMeasure measure) {
  double shared = 0;
  const auto p0 = game.path(0), p1 = game.path(1);
  for (std::size_t k = 0; k < std::min(p0.size(), p1.size()) && p0[k] == p1[k]; ++k) shared += game.edge_length(p0[k]);
  const double a = game.saving(2) * shared;
  const int s0 = game.preferred_slot(0), s1 = game.preferred_slot(1);
  const double c = game.allows(0, s1) ? game.deviation(0, s1) : game.deviation(1, s0);  // the first truck moves
  const double together = 2 * a - c;
  const double w_star = std::max(0.0, together);
  const double best_ne = c - a <= kTolerance ? together : 0.0;
  switch (measure) {
    case LossMeasure::stability:
      return (w_star - best_ne) / w_star;
    case LossMeasure::potential_max:
      return (w_star - (a - c > 0 ? together : 0.0)) / w_star;
    case LossMeasure::cooperative:
      return (w_star - (together > kTolerance ? together : 0.0)) / w_star;
    case LossMeasure::dynamics:
      return (best_ne - (a - c > kTolerance ? together : 0.0)) / best_ne;
    case LossMeasure::anarchy:
      break;
  }
  return (w_star - std::min(best_ne, a - c <= kTolerance ? 0.0 : together)) / w_star;
}

int check_worst_files(const fs::path& dir) {
  const auto rows = testing::csv_rows(testing::slurp((dir / "worst.csv").string()));
  EXPECT_GE(rows.size(), 2u) << dir;
  int checked = 0, two_truck_rows = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const auto& r = rows[k];
    SCOPED_TRACE(r[7]);
    LossMeasure measure = LossMeasure::stability;
    for (LossMeasure m : loss_measures()) {
      if (to_string(m) == r[0]) measure = m;
    }
    const Game game(load_instance((dir / r[7]).string()));
    EXPECT_EQ(game.vehicle_count(), std::stoi(r[1]));
    const LossValue v = measure_loss(game, measure);
    EXPECT_TRUE(v.value) << v.skipped;
    if (v.value) {
      EXPECT_EQ(*v.value, std::stod(r[2]));
    }
    if (game.vehicle_count() == 2) {
      EXPECT_NEAR(std::stod(r[2]), two_truck_loss(game, measure), 1e-12) << "the hand formula";
      ++two_truck_rows;
    }
    ++checked;
  }
  if (std::find(dir.begin(), dir.end(), fs::path("worst")) != dir.end()) {
    EXPECT_EQ(two_truck_rows, 4) << dir << ": every shipped search has N = 2 rows of its four objectives";
  }
  return checked;
}

TEST(WorstCase, WorstInstancesReSolvedFromTheirFilesGiveTheReportedValue) {
  SearchConfig c = parse_search_config(
      R"({"name": "check", "vehicles": [3, 5], "objectives": ["cooperative-loss", "dynamics-loss"],
          "evaluations": 200, "variables": {"kt": {"min": 0.005, "max": 0.03}, "window": {"min": 200, "max": 800}}})");
  c.algorithms = nlopt_available() ? std::vector<std::string>{"CRS2-LM", "random"} : std::vector<std::string>{"random"};
  const fs::path out = temp_dir("files");
  SearchRunOptions run;
  run.output_dir = out.string();
  run.threads = 2;
  const SearchOutcome outcome = run_search(c, run);
  ASSERT_EQ(outcome.runs.size(), 2 * 2 * c.algorithms.size());
  EXPECT_EQ(check_worst_files(out), 4);
  for (const char* f : {"runs.csv", "progress.csv", "summary.md", "config.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  // The saved config reads back to the same search.
  const SearchConfig again = parse_search_config(testing::slurp((out / "config.json").string()));
  EXPECT_EQ(search_config_to_json(again), search_config_to_json(c));

  // One thread or two: the same rows, timing aside.
  const fs::path one = temp_dir("one");
  run.output_dir = one.string();
  run.threads = 1;
  (void)run_search(c, run);
  const auto a = testing::csv_rows(testing::slurp((out / "runs.csv").string()));
  const auto b = testing::csv_rows(testing::slurp((one / "runs.csv").string()));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (std::size_t col : {0, 1, 2, 3, 4, 6, 7, 8}) EXPECT_EQ(a[k][col], b[k][col]) << k << "," << col;
  }
  fs::remove_all(out);
  fs::remove_all(one);
}

TEST(WorstCase, ShippedWorstInstancesGiveTheirRecordedValues) {
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(PLATOON_SOURCE_DIR) / "instances" / "worst")) {
    if (entry.is_directory()) checked += check_worst_files(entry.path());
  }
  EXPECT_GE(checked, 28);
}

TEST(WorstCase, AGivenTreeWithItsLengthsFree) {
  const SearchConfig c = parse_search_config(R"({"vehicles": [3], "seed": 4,
    "network": {"origin": "o", "edges": [{"from": "o", "to": "a", "length": 100000},
                                         {"from": "a", "to": "b", "length": 50000},
                                         {"from": "a", "to": "c", "length": 70000}]},
    "variables": {"lengths": {"min": 10000, "max": 200000}}})");
  const InstanceBox box(c, 3);
  EXPECT_EQ(box.dimension(), 3 + 3);  // three times, three edge lengths
  EXPECT_EQ(box.variable_names().back(), "length a-c");
  const Instance at = box.instance({0, 0.5, 1, 0, 0.5, 1});
  EXPECT_EQ(at.network.node_name(0), "o");
  EXPECT_DOUBLE_EQ(at.network.length(0), 10000);
  EXPECT_DOUBLE_EQ(at.network.length(1), 105000);
  EXPECT_DOUBLE_EQ(at.network.length(2), 200000);
  EXPECT_DOUBLE_EQ(at.vehicles[2].preferred, 1500);
  for (const Vehicle& v : at.vehicles) EXPECT_GT(v.destination, 0);
  EXPECT_EQ(search_config_to_json(parse_search_config(search_config_to_json(c).dump())), search_config_to_json(c));
}

TEST(WorstCase, BadConfigsNameTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"objective": ["stability-loss"]})", "objective"},
      {R"({"objectives": ["price-of-anarchy"]})", "objectives[0]: unknown objective \"price-of-anarchy\""},
      {R"({"algorithms": ["simulated-annealing"]})", "algorithms[0]: unknown algorithm"},
      {R"({"algorithms": ["random", "random"]})", "algorithms[1]"},
      {R"({"variables": {"kp": {"min": 1e-4, "max": 1e-5}}})", "variables.kp.max: must be at least min"},
      {R"({"variables": {"lengths": {"min": 0, "max": 5}}})", "variables.lengths.min"},
      {R"({"variables": {"speed": 3}})", "variables.speed"},
      {R"({"variables": {"times": 100}})", "variables: no variable is free"},
      {R"({"variables": {"kp": {"min": 1e-5, "max": 1e3}}})", "variables: the box's largest instance is out of range"},
      {R"({"destinations": ["v99"]})", "destinations[0]: \"v99\" is not a node"},
      {R"({"destinations": ["v1"]})", "destinations[0]"},
      {R"({"vehicles": [2.5]})", "vehicles[0]"},
      {R"({"polish": 1})", "polish"},
      {R"({"local": "BFGS"})", "local: unknown local algorithm \"BFGS\""},
      {R"({"evaluations": 0})", "evaluations"},
      {R"({"evaluations": 3, "starts": 4})", "starts"},
      {R"({"format": "platoon-study/1"})", "format"},
      {R"({"network": "grid"})", "network: unknown network \"grid\""},
      {R"({"network": {"origin": "o", "edges": [{"from": "o", "to": "a", "length": -5}]}})", "network.edges[0]"},
      {R"([1, 2])", "(top): must be an object"},
  };
  for (const auto& [text, expected] : cases) {
    try {
      (void)parse_search_config(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << text << " -> " << e.what();
    }
  }
}

}  // namespace
}  // namespace platoon
