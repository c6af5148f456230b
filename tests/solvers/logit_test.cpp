// The logit branch: fixed-point residuals at every point, the uniform start, the
// stationarity of the entropy-regularised potential, requested lambdas solved exactly,
// turning points passed, and the selected NE against enumerate's set.
#include "solvers/logit/logit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "model/errors.hpp"
#include "model/generator.hpp"
#include "model/instance.hpp"
#include "model/subgames.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/logit/qre_points.hpp"
#include "solvers/logit/slot_blocks.hpp"
#include "tests/support.hpp"

extern "C" void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);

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

TEST(Logit, ALongBranchKeepsOnlyTheProbabilitiesItLists) {
  // Past listed_probabilities numbers, interior points drop their mixes: the first, the
  // requested ones and the last keep theirs, and the branch is traced the same.
  const Game game = testing::paper_game(8, 1500, 4);
  QreSettings s;
  s.lambdas = {0.5, 2};
  const QreBranch full = trace(game, s);
  s.listed_probabilities = 500;
  const QreBranch thin = trace(game, s);
  ASSERT_TRUE(full.ended && thin.ended);
  ASSERT_EQ(thin.points.size(), full.points.size());
  EXPECT_EQ(thin.end_profile, full.end_profile);
  const auto size = static_cast<std::size_t>(MixedGame(game).size());
  int dropped = 0;
  for (std::size_t k = 0; k < thin.points.size(); ++k) {
    const QrePoint& p = thin.points[k];
    EXPECT_EQ(full.points[k].p.size(), size);
    if (k == 0 || p.requested || k + 1 == thin.points.size()) {
      EXPECT_EQ(p.p, full.points[k].p) << k;
    } else {
      dropped += p.p.empty() ? 1 : 0;
    }
  }
  EXPECT_GT(dropped, 10);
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
  int pure = 0, crossed = 0;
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
    // A branch point (where the orientation changes) is crossed straight on, and only in a
    // game with a symmetry; in one without, a change sends the step back.
    if (MixedGame(game).without_symmetry()) {
      EXPECT_EQ(b.branch_points, 0);
    } else {
      crossed += b.branch_points > 0 ? 1 : 0;
    }
  }
  EXPECT_GT(pure, 20);
  EXPECT_GE(crossed, 2);  // two of the 40 when written, ending where the short steps end
}

TEST(Logit, ABranchPointOfASymmetryUpToTheOthersPlayIsCrossedStraight) {
  // Trial 22 above: 3 trucks, f(1) = f(3) = 0, a swap of trucks 0 and 2 with their two slots
  // reversed keeps every difference between a truck's slots' payoffs but not the payoffs,
  // and gives the branch a true branch point (lambda 0.8528). Taken for a jump between
  // sheets there, the step was retried shorter and slipped onto a side branch, whose end
  // depended on the step limits (0.1 and 0.02 ended elsewhere than 0.5 and the default).
  // Crossed straight, the symmetric branch goes on to a mixed NE, whatever the steps.
  Rng rng(4242);
  Instance drawn;
  for (int trial = 0; trial <= 22; ++trial) drawn = testing::random_small_instance(rng, 5, 6);
  const Game game(drawn);
  ASSERT_EQ(game.vehicle_count(), 3);
  EXPECT_FALSE(MixedGame(game).without_symmetry());
  const QreBranch whole = trace(game);
  ASSERT_TRUE(whole.ended);
  EXPECT_FALSE(whole.end_is_equilibrium);
  EXPECT_GE(whole.branch_points, 1);
  EXPECT_EQ(whole.sign_rejections, 0);
  // Its end mixes trucks 0 and 2 as mirror images (0.26 and 0.74 when written).
  const MixedGame mixed(game);
  const std::vector<double>& end = whole.points.back().p;
  for (int a = 0; a < 2; ++a) {
    const double p0 = end[static_cast<std::size_t>(mixed.index(0, game.first_slot(0) + a))];
    const double p2 = end[static_cast<std::size_t>(mixed.index(2, game.first_slot(2) + 1 - a))];
    EXPECT_NEAR(p0, p2, 1e-6);
    EXPECT_GT(std::min(p0, 1 - p0), 0.1);
  }
  for (double step : {0.5, 0.1}) {
    QreSettings s;
    s.max_step = step;
    s.max_lambda = 1e3;  // in arclength the tail is long; the mix is settled long before
    const QreBranch b = trace(game, s);
    SCOPED_TRACE(step);
    EXPECT_GE(b.branch_points, 1);
    EXPECT_EQ(b.sign_rejections, 0);
    EXPECT_EQ(b.end_profile, whole.end_profile);
  }
  // The solver sweeps from the most likely profile to a pure NE.
  const Result r = logit_solver().solve(game, {});
  ASSERT_EQ(r.status, Status::equilibrium) << r.message;
  const Result all = enumerate_solver().solve(game, {});
  const auto& listed = all.report_as<EquilibriumSummary>()->equilibria;
  EXPECT_TRUE(std::any_of(listed.begin(), listed.end(), [&](const Equilibrium& e) { return e.profile == r.profile; }));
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
// The slot-block solves and the sub-games traced one by one.

/// H(y, c, lambda) of the logit equations (logit_path.cpp), written out here afresh.
std::vector<double> logit_equations(const MixedGame& mixed, const std::vector<double>& x) {
  const int n = mixed.size();
  const auto lambda = x[static_cast<std::size_t>(n + mixed.players())];
  std::vector<double> p(static_cast<std::size_t>(n)), u;
  for (int k = 0; k < n; ++k) p[static_cast<std::size_t>(k)] = std::exp(x[static_cast<std::size_t>(k)]);
  mixed.expected_utilities(p, u);
  std::vector<double> h(static_cast<std::size_t>(n + mixed.players()), 0.0);
  for (int i = 0; i < mixed.players(); ++i) {
    double& total = h[static_cast<std::size_t>(n + i)];
    total = -1;
    for (int a = 0; a < mixed.action_count(i); ++a) {
      const auto k = static_cast<std::size_t>(mixed.offset(i) + a);
      h[k] = x[k] - lambda * u[k] + x[static_cast<std::size_t>(n + i)];
      total += p[k];
    }
  }
  return h;
}

/// The sign of det J (bordered with t when given) by dense LU of the whole Jacobian.
int dense_determinant_sign(const MixedGame& mixed, double lambda, const std::vector<double>& p,
                           const std::vector<double>& u, const std::vector<double>& slopes,
                           const std::vector<double>* t) {
  const int n = mixed.size(), m = n + mixed.players(), size = t != nullptr ? m + 1 : m;
  std::vector<int> owner(static_cast<std::size_t>(n));
  for (int i = 0; i < mixed.players(); ++i) {
    for (int a = 0; a < mixed.action_count(i); ++a) owner[static_cast<std::size_t>(mixed.offset(i) + a)] = i;
  }
  const auto cell = [&](int row, int column) -> std::size_t {
    return static_cast<std::size_t>(column) * static_cast<std::size_t>(size) + static_cast<std::size_t>(row);
  };
  std::vector<double> a(static_cast<std::size_t>(size) * static_cast<std::size_t>(size), 0.0);
  for_each_jacobian_entry(mixed, owner, lambda, p, slopes, t != nullptr ? &u : nullptr,
                          [&](int row, int column, double value) { a[cell(row, column)] += value; });
  if (t != nullptr) {
    for (int k = 0; k <= m; ++k) a[cell(m, k)] = (*t)[static_cast<std::size_t>(k)];
  }
  std::vector<int> pivots(static_cast<std::size_t>(size));
  int info = 0;
  dgetrf_(&size, &size, a.data(), &size, pivots.data(), &info);
  if (info != 0) return 0;
  int sign = 1;
  for (int d = 0; d < size; ++d) {
    if ((a[cell(d, d)] < 0) != (pivots[static_cast<std::size_t>(d)] != d + 1)) sign = -sign;
  }
  return sign;
}

TEST(LogitSlotBlocks, SolvesTheLogitEquationsJacobianSquareAndBordered) {
  // J z = b checked by central differences of H along z: independent of the solver's own
  // residual test. Mixes with probabilities down to 1e-12, lambda from 0.05 to 60; every
  // way of solving the reduced system, on dense games and on chains (trucks 250 s apart on
  // average in windows of +-500 s, whose reduced systems are banded).
  Rng rng(515);
  int solved = 0, banded = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const bool chain = trial % 2 == 1;
    const int vehicles = chain ? 30 + static_cast<int>(rng.below(40)) : 4 + static_cast<int>(rng.below(12));
    const Game game = testing::paper_game(vehicles, chain ? 250.0 * vehicles : 1500, 1 + rng.below(1000));
    const MixedGame mixed(game);
    const int n = mixed.size(), m = n + mixed.players();
    std::vector<double> x(static_cast<std::size_t>(m + 1));
    std::vector<double> p(static_cast<std::size_t>(n));
    for (int i = 0; i < mixed.players(); ++i) {
      double total = 0;
      for (int a = 0; a < mixed.action_count(i); ++a) {
        const auto k = static_cast<std::size_t>(mixed.offset(i) + a);
        p[k] = std::pow(10.0, -rng.uniform(0, 12));
        total += p[k];
      }
      for (int a = 0; a < mixed.action_count(i); ++a) p[static_cast<std::size_t>(mixed.offset(i) + a)] /= total;
    }
    for (int k = 0; k < n; ++k) x[static_cast<std::size_t>(k)] = std::log(p[static_cast<std::size_t>(k)]);
    for (int i = 0; i < mixed.players(); ++i) x[static_cast<std::size_t>(n + i)] = rng.uniform(-3, 3);
    const double lambda = 0.05 * std::pow(1200.0, rng.uniform(0, 1));
    x[static_cast<std::size_t>(m)] = lambda;
    std::vector<double> u, slopes;
    mixed.expected_utilities(p, u, &slopes);
    std::vector<int> owner(static_cast<std::size_t>(n));
    for (int i = 0; i < mixed.players(); ++i) {
      for (int a = 0; a < mixed.action_count(i); ++a) owner[static_cast<std::size_t>(mixed.offset(i) + a)] = i;
    }
    SlotBlockSolver blocks(mixed, owner);
    if (chain && 4 * blocks.bandwidth() < mixed.players()) ++banded;  // the automatic way's band
    if (!blocks.factor(lambda, p, slopes)) continue;
    using Way = SlotBlockSolver::Reduced;
    for (const auto& [bordered, way] :
         {std::pair{false, Way::dense}, std::pair{true, Way::dense}, std::pair{false, Way::banded},
          std::pair{true, Way::banded}, std::pair{false, Way::sparse}, std::pair{true, Way::sparse}}) {
      blocks.set_reduced(way);
      SCOPED_TRACE(::testing::Message() << "trial " << trial << (bordered ? " bordered" : " square") << " way "
                                        << static_cast<int>(way));
      const int size = bordered ? m + 1 : m;
      std::vector<double> b(static_cast<std::size_t>(size)), t(static_cast<std::size_t>(m + 1));
      for (double& v : b) v = rng.uniform(-1, 1);
      for (double& v : t) v = rng.uniform(-1, 1);
      std::vector<double> z;
      if (!blocks.solve(bordered ? &u : nullptr, bordered ? &t : nullptr, b, z, std::size_t(1) << 32)) continue;
      ASSERT_EQ(z.size(), b.size());
      EXPECT_EQ(blocks.determinant_sign(),
                dense_determinant_sign(mixed, lambda, p, u, slopes, bordered ? &t : nullptr));
      double z_max = 0;
      for (double v : z) z_max = std::max(z_max, std::abs(v));
      const double e = 1e-5 / std::max(1.0, z_max);
      std::vector<double> ahead = x, behind = x;
      for (int k = 0; k < size; ++k) {
        ahead[static_cast<std::size_t>(k)] += e * z[static_cast<std::size_t>(k)];
        behind[static_cast<std::size_t>(k)] -= e * z[static_cast<std::size_t>(k)];
      }
      const std::vector<double> ha = logit_equations(mixed, ahead), hb = logit_equations(mixed, behind);
      for (int k = 0; k < m; ++k) {
        const double jz = (ha[static_cast<std::size_t>(k)] - hb[static_cast<std::size_t>(k)]) / (2 * e);
        // The differences' rounding (terms of H as large as lambda u, over 2e) and truncation.
        const double rounding = 1e-14 * (1 + std::abs(ha[static_cast<std::size_t>(k)]) + lambda * 30) / e;
        EXPECT_NEAR(jz, b[static_cast<std::size_t>(k)],
                    1e-6 * (1 + std::abs(b[static_cast<std::size_t>(k)])) + rounding)
            << "row " << k;
      }
      if (bordered) {
        double tz = 0;
        for (int k = 0; k <= m; ++k) tz += t[static_cast<std::size_t>(k)] * z[static_cast<std::size_t>(k)];
        EXPECT_NEAR(tz, b[static_cast<std::size_t>(m)], 1e-9 * (1 + z_max));
      }
      ++solved;
    }
    // Random mixes leave S far from singular: the banded answer must pass the check.
    EXPECT_EQ(blocks.band_declined(), 0) << "trial " << trial;
  }
  EXPECT_GT(solved, 200);
  EXPECT_GT(banded, 20);
}

TEST(Logit, SlotBlocksAndUmfpackTraceTheSameBranch) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    const Game game = testing::paper_game(12, 1500, seed);
    QreSettings s;
    s.lambdas = {0.2, 1, 5};
    const QreBranch blocks = trace(game, s);
    s.slot_blocks = false;
    const QreBranch whole = trace(game, s);
    ASSERT_TRUE(blocks.ended && whole.ended);
    EXPECT_EQ(blocks.end_profile, whole.end_profile);
    EXPECT_EQ(blocks.turning_points, whole.turning_points);
    EXPECT_EQ(whole.solver_fallbacks, 0);
    std::vector<const QrePoint*> a, b;
    for (const QrePoint& p : blocks.points)
      if (p.requested) a.push_back(&p);
    for (const QrePoint& p : whole.points)
      if (p.requested) b.push_back(&p);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k]->lambda, b[k]->lambda);
      for (std::size_t j = 0; j < a[k]->p.size(); ++j) EXPECT_NEAR(a[k]->p[j], b[k]->p[j], 1e-9);
    }
  }
}

TEST(Logit, ABranchRewoundToAThinnedPointGetsItsProbabilitiesBack) {
  // The path's retreat rewinds the branch to a point whose probabilities were thinned
  // away; the branch's end (the most likely profile) reads them.
  const Game game = testing::paper_game(6, 1500, 3);
  const MixedGame mixed(game);
  QreBranch branch;
  QreSettings s;
  s.listed_probabilities = 0;  // every point but the first and the last thinned
  BranchRecorder recorder(mixed, branch, s);
  std::vector<std::vector<double>> mixes;
  BranchRecorder::Mark mark;
  for (int k = 0; k < 5; ++k) {
    // Player k's first slot made the most likely one, in turn.
    std::vector<double> p = mixed.uniform();
    const int player = k % mixed.players();
    const auto first = static_cast<std::size_t>(mixed.offset(player));
    p[first] += 1;
    for (int a = 0; a < mixed.action_count(player); ++a) p[first + static_cast<std::size_t>(a)] /= 2;
    std::vector<double> u;
    mixed.expected_utilities(p, u);
    recorder.record(qre_point(mixed, p, u, 0.1 * k, false));
    mixes.push_back(p);
    if (k == 2) mark = recorder.mark();
  }
  ASSERT_TRUE(branch.points[2].p.empty());
  recorder.rewind(mark, mixes[2]);
  ASSERT_EQ(branch.points.size(), 3U);
  EXPECT_EQ(branch.points.back().p, mixes[2]);
  const QreBranch& ended = recorder.finish(StopReason::none, "");
  EXPECT_EQ(ended.end_profile, most_likely(mixed, mixes[2]));
}

TEST(Logit, APathPutBackOntoAnEarlierPartOfItsBranchLeavesTheLoop) {
  // 30 trucks at a hub's density (86.4 s apart): one chain whose branch turns 6 times. Put
  // back just past its 1st turning point when it has passed its 4th (as a step landing on
  // an earlier part of the branch would), the path meets the 2nd, 3rd and 4th again, goes
  // back to the 4th's first meeting and ends as the undisturbed path does.
  const Game game = testing::paper_game(30, 30 * 86.4, 2);
  const QreBranch plain = trace(game);
  ASSERT_TRUE(plain.ended);
  ASSERT_GE(plain.turning_points, 4);
  EXPECT_EQ(plain.retreats, 0);
  QreSettings s;
  s.jump_back_after_fold = 4;
  const QreBranch put_back = trace(game, s);
  ASSERT_TRUE(put_back.ended) << put_back.message;
  EXPECT_EQ(put_back.retreats, 1);
  EXPECT_GT(put_back.retraced_steps, 0);
  EXPECT_EQ(put_back.turning_points, plain.turning_points);
  EXPECT_EQ(put_back.end_profile, plain.end_profile);
  EXPECT_EQ(put_back.steps + 1, static_cast<int>(put_back.points.size()));
  // The points up to the 4th turning point are the plain path's, and none lies off the branch.
  for (const QrePoint& p : put_back.points) EXPECT_LT(p.residual, 1e-8) << "lambda " << p.lambda;
  for (std::size_t k = 0; k < put_back.points.size() && k < plain.points.size(); ++k) {
    if (put_back.points[k].lambda != plain.points[k].lambda) {
      // They part after the retreat only, where the steps are halved.
      int turns = 0;
      for (std::size_t j = 1; j + 1 < k; ++j) {
        const double before = plain.points[j].lambda - plain.points[j - 1].lambda;
        const double after = plain.points[j + 1].lambda - plain.points[j].lambda;
        turns += (before > 0) != (after > 0) ? 1 : 0;
      }
      EXPECT_GE(turns, 4) << "the paths part at point " << k;
      break;
    }
  }
}

TEST(Logit, AStepAcrossTwoCloseSheetsIsCaughtByTheOrientation) {
  // 30 trucks at a hub's density, seed 7: a game without symmetry whose branch passes two
  // sheets so close that a step of the default control lands on the other one, where
  // the tangent and the probabilities run on alike. Only the sign of det [J; t] shows it.
  const Game game = testing::paper_game(30, 30 * 86.4, 7);
  ASSERT_TRUE(MixedGame(game).without_symmetry());
  const MixedGame mixed(game);
  // Each trace within 20,000 steps: a path off its branch can wander long.
  const auto within = [&](const QreSettings& settings) {
    StopWatch watch(Limits{0, 20000, 0}, nullptr);
    return trace_qre_branch(mixed, settings, watch);
  };
  const QreBranch kept = within({});
  ASSERT_TRUE(kept.ended) << kept.message;
  EXPECT_GE(kept.sign_rejections, 1);
  EXPECT_EQ(kept.branch_points, 0);
  // Short steps (at most 1 in arclength, some 1,900 of them) stay on the sheet without the
  // check, and end where the checked default path ends.
  QreSettings unchecked;
  unchecked.keep_orientation = false;
  QreSettings short_steps = unchecked;
  short_steps.max_step = 1;
  const QreBranch careful = within(short_steps);
  ASSERT_TRUE(careful.ended) << careful.message;
  EXPECT_EQ(careful.branch_points, 0);
  EXPECT_EQ(careful.end_profile, kept.end_profile);
  EXPECT_EQ(careful.turning_points, kept.turning_points);
  // The default steps unchecked: the orientation flips, and the path ends elsewhere (once,
  // 395 steps, when written).
  const QreBranch jumped = within(unchecked);
  EXPECT_GE(jumped.branch_points, 1);
  EXPECT_NE(jumped.end_profile, kept.end_profile);
}

TEST(Logit, SubgamesTracedOneByOneGiveTheWholeBranch) {
  // The whole game's path against its independent sub-games' paths: the same selected
  // profile, and at requested lambdas (crossed once: no turning point) the same mix and
  // expected figures; each sub-game's points are logit equilibria, and all end together.
  Rng rng(8080);
  int compared = 0;
  for (int trial = 0; trial < 40 && compared < 8; ++trial) {
    const Game game(testing::random_small_instance(rng, 9, 7));
    const std::vector<std::vector<int>> groups = independent_subgames(game);
    if (groups.size() < 2) continue;
    SCOPED_TRACE(trial);
    QreSettings s;
    s.lambdas = {0.1, 0.7, 3};
    const QreBranch whole = trace(game, s);
    if (!whole.ended || whole.turning_points > 0) continue;
    const MixedGame mixed(game);
    StopWatch watch(Limits{0, 0, 0}, nullptr);
    const QreBranch split = trace_qre_subgames(mixed, groups, s, watch);
    ASSERT_TRUE(split.ended) << split.message;
    ASSERT_EQ(split.subgames.size(), groups.size());
    EXPECT_EQ(split.end_profile, whole.end_profile);
    const double end = split.points.back().lambda;
    for (const QreBranch& part : split.subgames) {
      EXPECT_EQ(part.points.back().lambda, end);
      for (const QrePoint& p : part.points) EXPECT_LT(p.residual, 1e-8);
    }
    EXPECT_LE(split.points.back().regret, 1e-8 * split.payoff_range + 1e-15);
    // lambda 0, the three requested, the end (unless it is the last requested one)
    ASSERT_GE(split.points.size(), 4U);
    ASSERT_LE(split.points.size(), 5U);
    for (double lambda : s.lambdas) {
      const auto at = [&](const QreBranch& b) {
        return std::find_if(b.points.begin(), b.points.end(),
                            [&](const QrePoint& p) { return p.requested && p.lambda == lambda; });
      };
      ASSERT_NE(at(split), split.points.end());
      ASSERT_NE(at(whole), whole.points.end());
      const QrePoint& a = *at(split);
      const QrePoint& b = *at(whole);
      EXPECT_NEAR(a.welfare, b.welfare, 1e-7 * (1 + std::abs(b.welfare)));
      EXPECT_NEAR(a.potential, b.potential, 1e-7 * (1 + std::abs(b.potential)));
      for (std::size_t k = 0; k < a.p.size(); ++k) EXPECT_NEAR(a.p[k], b.p[k], 1e-8);
    }
    ++compared;
  }
  EXPECT_GE(compared, 4);
}

// ---------------------------------------------------------------------------------------
// The engine ipopt, against the path follower.

bool has_ipopt() {
  const SolverEntry solver = logit_solver();
  const OptionSpec* engine = solver.option("engine");
  return std::find(engine->choices.begin(), engine->choices.end(), "ipopt") != engine->choices.end();
}

/// The logit members of a solve's JSON.
nlohmann::ordered_json logit_json(const Game& game, const std::string& engine, const std::string& lambdas,
                                  const std::string& subgames = "auto") {
  Options o;
  o.values.set("engine", engine);
  o.values.set("subgames", subgames);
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

TEST(Logit, TheSubgamesOptionChoosesTheTracing) {
  // paper-5-vehicles splits in two: by default (no lambdas) traced one by one, with
  // lambdas whole; separate is refused with the ipopt engine.
  const Game game(load_instance(std::string(PLATOON_SOURCE_DIR) + "/instances/paper-5-vehicles.json"));
  ASSERT_EQ(independent_subgames(game).size(), 2U);
  const nlohmann::ordered_json separate = logit_json(game, "path", "", "auto");
  const nlohmann::ordered_json together = logit_json(game, "path", "", "together");
  EXPECT_EQ(separate["status"], "equilibrium");
  EXPECT_EQ(separate["departures"], together["departures"]);
  ASSERT_TRUE(separate.contains("subgames"));
  EXPECT_EQ(separate["subgames"].size(), 2U);
  EXPECT_FALSE(together.contains("subgames"));
  EXPECT_FALSE(logit_json(game, "path", "0.5", "auto").contains("subgames"));
  EXPECT_TRUE(logit_json(game, "path", "0.5", "separate").contains("subgames"));
  if (has_ipopt()) {
    try {
      (void)logit_json(game, "ipopt", "", "separate");
      ADD_FAILURE() << "separate with ipopt accepted";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.path(), "subgames");
    }
  }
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
  // again at 0.327404. These fold values are regression pins, not derived: they are where
  // the path follower found its two turning points (its `points` around them, 2026-12-18),
  // and the requested lambdas below are chosen between them. The path meets lambda = 0.32753 three times (lower, middle
  // and upper sheet); Ipopt, warm-started from the lower sheet, matches it there, and at 0.32756, past the fold, lands
  // on the upper sheet: E[W] jumps by more than 0.5 $ over a lambda step of 3e-5, where the path passed six requested
  // points in between.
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
  EXPECT_LE(r.stats.nodes, 5);  // Conformance's rule for every solver: none over the limit
}

}  // namespace
}  // namespace platoon
