// The logit branch: fixed-point residuals at every point, the uniform start, the
// stationarity of the entropy-regularised potential, requested lambdas solved exactly,
// turning points passed, and the selected NE against enumerate's set.
#include "solvers/logit/logit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include <nlohmann/json.hpp>

#include "model/errors.hpp"
#include "model/generator.hpp"
#include "model/instance.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

QreBranch trace(const Game& game, QreSettings settings = {}) {
  const MixedGame mixed(game);
  StopWatch watch(Limits{0, 0, 0}, nullptr);
  return trace_qre_branch(mixed, settings, watch);
}

TEST(Logit, EveryPointIsALogitEquilibriumFromTheUniformStart) {
  Rng rng(99);
  for (int trial = 0; trial < 40; ++trial) {
    const Game game(testing::random_small_instance(rng, 5, 6));
    const QreBranch b = trace(game);
    SCOPED_TRACE(trial);
    ASSERT_TRUE(b.ended) << b.message;
    const MixedGame mixed(game);
    const std::vector<double> uniform = mixed.uniform();
    ASSERT_EQ(b.points.front().lambda, 0.0);
    for (std::size_t k = 0; k < uniform.size(); ++k) EXPECT_DOUBLE_EQ(b.points.front().p[k], uniform[k]);
    for (const QrePoint& p : b.points) EXPECT_LT(p.residual, 1e-8) << "lambda " << p.lambda;
    // The end's regret is within end-regret of the payoff range.
    EXPECT_LE(b.points.back().regret, 1e-8 * b.payoff_range + 1e-15);
  }
}

TEST(Logit, PointsAreStationaryForTheEntropyRegularisedPotential) {
  // In an exact potential game the logit equilibria at lambda are the stationary points of
  // E[Phi](p) + (1/lambda) sum_i H(p_i) on the product of simplices: there,
  // dE[Phi]/dp_i(a) - (ln p_i(a) + 1) / lambda is the same for every slot a of S_i, i.e.
  // p_i = softmax(lambda dE[Phi]/dp_i). dE[Phi]/dp_i(a) is taken by differences of E[Phi]
  // (linear in each p_i), not from the utilities the branch used.
  const Game game = testing::paper_game(6, 900, 11);
  const QreBranch b = trace(game);
  const MixedGame mixed(game);
  int checked = 0;
  for (const QrePoint& point : b.points) {
    if (point.lambda > 1000) continue;
    std::vector<double> p = point.p;
    const double base = mixed.expected_figures(p).potential;
    for (int i = 0; i < game.vehicle_count(); ++i) {
      std::vector<double> scaled;
      for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
        const auto k = static_cast<std::size_t>(mixed.index(i, a));
        p[k] += 0.5;
        scaled.push_back(point.lambda * (mixed.expected_figures(p).potential - base) / 0.5);
        p[k] -= 0.5;
      }
      const double top = *std::max_element(scaled.begin(), scaled.end());
      double z = 0;
      for (double v : scaled) z += std::exp(v - top);
      for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
        const double softmax = std::exp(scaled[static_cast<std::size_t>(a - game.first_slot(i))] - top) / z;
        EXPECT_NEAR(p[static_cast<std::size_t>(mixed.index(i, a))], softmax, 1e-8)
            << "lambda " << point.lambda << " vehicle " << i;
      }
    }
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST(Logit, RequestedLambdasAreSolvedExactlyThere) {
  const Game game = testing::paper_game(8, 1500, 4);
  QreSettings s;
  s.lambdas = {0, 0.5, 2, 7.25, 200};
  const QreBranch b = trace(game, s);
  ASSERT_TRUE(b.ended);
  std::vector<double> seen;
  for (const QrePoint& p : b.points) {
    if (!p.requested) continue;
    seen.push_back(p.lambda);
    EXPECT_LT(p.residual, 1e-8) << p.lambda;
  }
  // Each requested lambda at least once (more where a turning point crosses it again).
  for (double l : s.lambdas) EXPECT_NE(std::find(seen.begin(), seen.end(), l), seen.end()) << l;
  EXPECT_GE(b.points.back().lambda, 200);
}

TEST(Logit, TheBranchPassesTurningPoints) {
  // The paper's 5-vehicle example: lambda rises, falls back and rises again (two turns of
  // the branch) before the branch selects a pure NE.
  const Game game(load_instance(std::string(PLATOON_SOURCE_DIR) + "/instances/paper-5-vehicles.json"));
  const QreBranch b = trace(game);
  ASSERT_TRUE(b.ended);
  EXPECT_GE(b.turning_points, 2);
  bool fell = false;
  for (std::size_t k = 1; k < b.points.size(); ++k) {
    if (!b.points[k].requested && !b.points[k - 1].requested && b.points[k].lambda < b.points[k - 1].lambda) {
      fell = true;
    }
  }
  EXPECT_TRUE(fell);
  EXPECT_TRUE(b.end_is_equilibrium);
}

TEST(Logit, TheSelectedProfileIsOneOfEnumeratesEquilibriaAndStepsDoNotChangeIt) {
  Rng rng(4242);
  int pure = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Game game(testing::random_small_instance(rng, 5, 6));
    if (testing::profile_count(game) > 20000) continue;
    SCOPED_TRACE(trial);
    const Result r = logit_solver().solve(game, {});
    ASSERT_EQ(r.status, Status::equilibrium) << r.message;
    const Result all = enumerate_solver().solve(game, {});
    const auto& listed = all.report_as<EquilibriumSummary>()->equilibria;
    EXPECT_TRUE(
        std::any_of(listed.begin(), listed.end(), [&](const Equilibrium& e) { return e.profile == r.profile; }));
    // A branch traced with short steps (at most 0.5 in arclength) ends at the same profile:
    // the default step control did not jump to another branch.
    const QreBranch b = trace(game);
    QreSettings fine;
    fine.max_step = 0.5;
    fine.max_lambda = 1e4;  // in arclength the tail to a huge lambda is long; the choice is made long before
    const QreBranch slow = trace(game, fine);
    EXPECT_EQ(b.end_profile, slow.end_profile) << slow.message;
    pure += b.end_is_equilibrium ? 1 : 0;
  }
  EXPECT_GT(pure, 20);
}

TEST(Logit, BadLambdasAreRefusedByName) {
  const Game game = testing::paper_game(3, 300, 1);
  for (const char* bad : {"1,x", "-1", "1,,2", "inf"}) {
    Options o;
    o.values.set("lambdas", std::string(bad));
    try {
      (void)logit_solver().solve(game, o);
      ADD_FAILURE() << bad;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.path(), "lambdas") << bad;
    }
  }
}

// ---------------------------------------------------------------------------------------
// The engine ipopt, against the path follower.

bool has_ipopt() {
  const SolverEntry solver = logit_solver();
  const OptionSpec* engine = solver.option("engine");
  return std::find(engine->choices.begin(), engine->choices.end(), "ipopt") != engine->choices.end();
}

/// The logit members of a solve's JSON.
nlohmann::ordered_json logit_json(const Game& game, const std::string& engine, const std::string& lambdas) {
  Options o;
  o.values.set("engine", engine);
  if (!lambdas.empty()) o.values.set("lambdas", lambdas);
  const Result r = logit_solver().solve(game, o);
  nlohmann::ordered_json j;
  r.report->write_json(game, j);
  j["logit"]["status"] = to_string(r.status);
  j["logit"]["message"] = r.message;
  j["logit"]["departures"] = r.profile;
  return j["logit"];
}

std::vector<double> flat_probabilities(const Game& game, const nlohmann::ordered_json& point) {
  std::vector<double> out;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    for (double p : point["probabilities"][game.vehicle(i).id]) out.push_back(p);
  }
  return out;
}

TEST(LogitIpopt, AgreesWithThePathWhereTheBranchDoesNotTurn) {
  if (!has_ipopt()) GTEST_SKIP() << "built without PLATOON_WITH_IPOPT";
  // Games of the paper's set-up (continuous preferred times): no two vehicles mirror each
  // other. Where they do (small integer games), the principal branch can pass a symmetric
  // pitchfork without turning; the path stays on it, on the symmetric mix that has become
  // a saddle, and the maximiser takes one of the two stable branches that leave it.
  int compared = 0, jumped = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Game game = testing::paper_game(3 + trial % 4, 900, 100 + trial);
    const std::string lambdas = "0,0.05,0.2,0.5,1,3,10";
    const auto path = logit_json(game, "path", lambdas);
    if (path["turning_points"] != 0) continue;
    const auto ipopt = logit_json(game, "ipopt", lambdas);
    SCOPED_TRACE(trial);
    // Without a turning point the principal branch can still pass a pitchfork (near
    // mirror-image vehicles): the path stays on the branch, on a mix that has become a
    // saddle, and the maximiser leaves it by a jump that it reports.
    if (ipopt["jumps"] != 0) {
      ++jumped;
      continue;
    }
    ASSERT_EQ(ipopt["status"], "equilibrium") << ipopt["message"];
    EXPECT_EQ(path["points"].back()["probabilities"].size(), ipopt["points"].back()["probabilities"].size());
    for (const auto& q : ipopt["points"]) EXPECT_LT(q["residual"].get<double>(), 1e-8) << q["lambda"];
    for (const auto& a : path["points"]) {
      if (!a["requested"]) continue;
      for (const auto& b : ipopt["points"]) {
        if (!b["requested"] || b["lambda"] != a["lambda"]) continue;
        const std::vector<double> pa = flat_probabilities(game, a), pb = flat_probabilities(game, b);
        for (std::size_t k = 0; k < pa.size(); ++k) EXPECT_NEAR(pa[k], pb[k], 1e-6) << "lambda " << a["lambda"];
        ++compared;
      }
    }
    // Without a turning point or a jump both end at the same pure NE.
    EXPECT_EQ(ipopt["departures"], path["departures"]);
  }
  EXPECT_GT(compared, 30);
  EXPECT_LT(jumped, 3);
}

TEST(LogitIpopt, JumpsWhereThePathFollowsAFold) {
  if (!has_ipopt()) GTEST_SKIP() << "built without PLATOON_WITH_IPOPT";
  // The paper's 5-vehicle example: the branch turns back at lambda 0.327537 and forward
  // again at 0.327404. The path meets lambda = 0.32753 three times (lower, middle and upper
  // sheet); Ipopt, warm-started from the lower sheet, matches it there, and at 0.32756,
  // past the fold, lands on the upper sheet: E[W] jumps by more than 0.5 $ over a lambda
  // step of 3e-5, where the path passed six requested points in between.
  const Game game(load_instance(std::string(PLATOON_SOURCE_DIR) + "/instances/paper-5-vehicles.json"));
  const std::string lambdas = "0.3274,0.32745,0.3275,0.32753,0.32756";
  const auto path = logit_json(game, "path", lambdas);
  const auto ipopt = logit_json(game, "ipopt", lambdas);
  std::vector<double> path_at_32753, path_between;
  bool between = false;
  for (const auto& a : path["points"]) {
    if (!a["requested"]) continue;
    const double l = a["lambda"];
    if (l == 0.32753) path_at_32753.push_back(a["expected_welfare"]);
    if (l == 0.32756) between = false;
    if (between) path_between.push_back(l);
    if (l == 0.32753 && path_at_32753.size() == 1) between = true;
  }
  ASSERT_EQ(path_at_32753.size(), 3u);
  EXPECT_GE(path_between.size(), 5u);  // 0.3275, 0.32745, 0.3274 back, 0.3274, ... forward
  double ipopt_before = 0, ipopt_after = 0;
  for (const auto& b : ipopt["points"]) {
    if (b["lambda"] == 0.32753) ipopt_before = b["expected_welfare"];
    if (b["lambda"] == 0.32756) ipopt_after = b["expected_welfare"];
  }
  EXPECT_NEAR(ipopt_before, path_at_32753.front(), 1e-6);
  EXPECT_GT(ipopt_after - ipopt_before, 0.5);
  EXPECT_LT(path_at_32753[1] - path_at_32753[0], 0.2);  // the path moves on continuously
}

TEST(LogitIpopt, SerialisedAcrossThreadsWithTheSameAnswers) {
  if (!has_ipopt()) GTEST_SKIP() << "built without PLATOON_WITH_IPOPT";
  const Game game = testing::paper_game(5, 1500, 4);
  const auto alone = logit_json(game, "ipopt", "0.5,2");
  std::vector<nlohmann::ordered_json> answers(3);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < answers.size(); ++k) {
    threads.emplace_back([&, k] { answers[k] = logit_json(game, "ipopt", "0.5,2"); });
  }
  for (std::thread& t : threads) t.join();
  for (const auto& a : answers) EXPECT_EQ(a["points"].dump(), alone["points"].dump());
}

TEST(LogitIpopt, StopsAtTheNodeLimit) {
  if (!has_ipopt()) GTEST_SKIP() << "built without PLATOON_WITH_IPOPT";
  const Game game = testing::paper_game(20, 1500, 3);
  Options o;
  o.values.set("engine", std::string("ipopt"));
  o.limits.nodes = 5;
  const Result r = logit_solver().solve(game, o);
  EXPECT_EQ(r.status, Status::limit_reached);
  EXPECT_EQ(r.stop, StopReason::node_limit);
  EXPECT_LE(r.stats.nodes, 6);
}

}  // namespace
}  // namespace platoon
