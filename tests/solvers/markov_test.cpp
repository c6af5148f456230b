// The dynamics as Markov chains: the absorbed chain of random-order play against a plain
// recursion over profiles and against simulation, the sink analysis on hand-built chains
// with cycles, and the logit-response chain against the closed form of a potential game.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>

#include "model/evaluation.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/markov/random_order.hpp"
#include "solvers/markov/revision_chain.hpp"
#include "solvers/markov/vehicle_dynamics.hpp"
#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

using testing::paper_game;
using testing::random_small_instance;

StopWatch unlimited() { return StopWatch(Limits{0, 0, std::size_t{8} << 30}, nullptr); }

/// The mean of simulated figures and its standard error.
class SampleMean {
 public:
  void add(double x) {
    ++n_;
    sum_ += x;
    sum_sq_ += x * x;
  }
  double mean() const { return sum_ / n_; }
  double standard_error() const { return std::sqrt((sum_sq_ / n_ - mean() * mean()) / n_); }

 private:
  double n_ = 0, sum_ = 0, sum_sq_ = 0;
};

/// The moves out of a profile by the plain (from-scratch) rules: (vehicle, slot) pairs.
std::vector<std::pair<int, int>> plain_moves(const Game& game, const Profile& s, RevisionRule rule) {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    if (rule == RevisionRule::best) {
      const Improvement imp = plain_best_response(game, s, i, Objective::utility);
      if (imp.gain > kTolerance) out.emplace_back(i, imp.slot);
      continue;
    }
    const double now = plain_value(game, s, i, s[static_cast<std::size_t>(i)], Objective::utility);
    for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
      if (plain_value(game, s, i, a, Objective::utility) - now > kTolerance) out.emplace_back(i, a);
    }
  }
  return out;
}

/// Where play from a profile ends, by recursion over profiles with memo (no chain, no
/// graph): the reference the absorbed chain must equal.
struct Outcome {
  std::map<Profile, double> ends;
  double moves = 0, revisions = 0;
};
const Outcome& plain_outcome(const Game& game, const Profile& s, RevisionRule rule, std::map<Profile, Outcome>& memo) {
  if (auto it = memo.find(s); it != memo.end()) return it->second;
  const std::vector<std::pair<int, int>> moves = plain_moves(game, s, rule);
  Outcome out;
  if (moves.empty()) {
    out.ends[s] = 1;
  } else {
    const double k = static_cast<double>(moves.size());
    // Under `best` a step picks a vehicle, and only k of the N can move.
    out.revisions = rule == RevisionRule::best ? game.vehicle_count() / k : 1.0;
    out.moves = 1;
    for (const auto& [i, a] : moves) {
      Profile t = s;
      t[static_cast<std::size_t>(i)] = a;
      const Outcome& next = plain_outcome(game, t, rule, memo);
      for (const auto& [p, q] : next.ends) out.ends[p] += q / k;
      out.moves += next.moves / k;
      out.revisions += next.revisions / k;
    }
  }
  return memo.emplace(s, std::move(out)).first->second;
}

TEST(RandomOrder, EqualsAPlainRecursionAndEndsOnlyAtEnumeratedEquilibria) {
  Rng rng(2024);
  const SolverEntry enumerate = enumerate_solver();
  int games = 0, with_choice = 0;
  for (int trial = 0; trial < 170; ++trial) {
    // Small random games of every kind, then draws of the paper's set-up.
    const Game game = trial < 150 ? Game(random_small_instance(rng, 6, 6))
                                  : paper_game(3 + trial % 4, 200.0 * (trial % 7), static_cast<std::uint64_t>(trial));
    const Result all = enumerate.solve(game, Options{});
    const auto* summary = all.report_as<EquilibriumSummary>();
    ASSERT_NE(summary, nullptr);
    std::map<Profile, bool> equilibria;
    for (const Equilibrium& e : summary->equilibria) equilibria[e.profile] = true;
    for (const RevisionRule rule : {RevisionRule::best, RevisionRule::better}) {
      StopWatch watch = unlimited();
      const EndDistribution d = end_distribution(game, game.preferred_profile(), rule, 1'000'000, std::nullopt, watch);
      ASSERT_TRUE(d.complete);
      // Every move raises the potential: no cycle, and every sink is one pure NE.
      EXPECT_EQ(d.largest_component, 1);
      EXPECT_TRUE(d.cycles.empty());
      EXPECT_EQ(d.components, d.reachable);
      std::map<Profile, Outcome> memo;
      const Outcome& ref = plain_outcome(game, game.preferred_profile(), rule, memo);
      EXPECT_EQ(static_cast<std::size_t>(d.reachable), memo.size());
      ASSERT_EQ(d.ends.size(), ref.ends.size());
      double total = 0, welfare = 0;
      for (const EndPoint& e : d.ends) {
        total += e.probability;
        EXPECT_TRUE(equilibria.count(e.profile)) << "an end point that enumerate does not list";
        ASSERT_TRUE(ref.ends.count(e.profile));
        EXPECT_NEAR(e.probability, ref.ends.at(e.profile), 1e-12);
        EXPECT_NEAR(e.welfare, evaluate(game, e.profile).welfare, 1e-12);
        welfare += ref.ends.at(e.profile) * evaluate(game, e.profile).welfare;
      }
      EXPECT_NEAR(total, 1.0, 1e-12);
      EXPECT_NEAR(d.expected_welfare, welfare, 1e-9);
      EXPECT_NEAR(d.expected_moves, ref.moves, 1e-9 * (1 + ref.moves));
      EXPECT_NEAR(d.expected_revisions, ref.revisions, 1e-9 * (1 + ref.revisions));
      ++games;
      with_choice += d.ends.size() > 1 ? 1 : 0;
    }
  }
  EXPECT_GT(with_choice, games / 10) << "too few games where random order matters to test anything";
}

TEST(RandomOrder, MatchesOneHundredThousandSimulatedRuns) {
  for (const auto& [n, alpha, seed] : {std::tuple{5, 1500.0, 1}, std::tuple{10, 600.0, 3}}) {
    const Game game = paper_game(n, alpha, static_cast<std::uint64_t>(seed));
    StopWatch watch = unlimited();
    const EndDistribution d =
        end_distribution(game, game.preferred_profile(), RevisionRule::best, 1'000'000, std::nullopt, watch);
    ASSERT_TRUE(d.complete);
    std::map<Profile, std::vector<std::pair<int, int>>> moves;
    std::map<Profile, double> count;
    std::mt19937_64 engine(99);
    const int runs = 100'000;
    SampleMean revisions;
    for (int run = 0; run < runs; ++run) {
      Profile s = game.preferred_profile();
      double steps = 0;
      for (;;) {
        auto it = moves.find(s);
        if (it == moves.end()) it = moves.emplace(s, plain_moves(game, s, RevisionRule::best)).first;
        if (it->second.empty()) break;
        ++steps;
        const int i = static_cast<int>(engine() % static_cast<std::uint64_t>(game.vehicle_count()));
        for (const auto& [v, a] : it->second) {
          if (v == i) {
            s[static_cast<std::size_t>(i)] = a;
            break;
          }
        }
      }
      count[s] += 1;
      revisions.add(steps);
    }
    // Each frequency within its 99.9 % interval (z = 3.29) around the exact probability.
    for (const EndPoint& e : d.ends) {
      const double sd = std::sqrt(e.probability * (1 - e.probability) / runs);
      EXPECT_NEAR(count[e.profile] / runs, e.probability, 3.29 * sd + 1e-12) << "N = " << n;
      count.erase(e.profile);
    }
    EXPECT_TRUE(count.empty()) << "simulated play ended where the chain says it cannot";
    EXPECT_NEAR(revisions.mean(), d.expected_revisions, 3.29 * revisions.standard_error());
  }
}

/// A chain given by hand: width-1 profiles {s}, each with its steps.
class TableProcess : public RevisionProcess {
 public:
  explicit TableProcess(std::map<int, std::vector<std::pair<int, double>>> steps) : steps_(std::move(steps)) {}
  int width() const override { return 1; }
  void steps(std::span<const int> from, StepList& out) override {
    for (const auto& [to, p] : steps_[from[0]]) out.add(std::vector<int>{to}, p);
  }

 private:
  std::map<int, std::vector<std::pair<int, double>>> steps_;
};

TEST(SinkEquilibria, HandBuiltChainWithATransientCycleAndACyclingSink) {
  // S=0 <-> T=1 is a transient cycle; A=2 absorbs; B1=3 <-> B2=4 is a sink of two states.
  // By hand: from T, leaving (3/4) goes to S, A or B1 alike, and S only returns to T, so
  // P(A) = P(B) = 1/2; E[steps] from S: E_S = 2 + E_T, E_T = 4/3 + E_S / 3, so E_T = 3 and
  // E_S = 5; moves M_S = 1 + M_T, M_T = 1 + M_S / 3, so M_T = 2, M_S = 3. In the sink,
  // pi(B1) * 1 = pi(B2) * 1/3, so pi = (1/4, 3/4).
  TableProcess process(
      {{0, {{1, 0.5}}}, {1, {{0, 0.25}, {2, 0.25}, {3, 0.25}}}, {2, {}}, {3, {{4, 1.0}}}, {4, {{3, 1.0 / 3}}}});
  StopWatch watch = unlimited();
  const RevisionChain chain = explore(process, {0}, 100, watch);
  ASSERT_TRUE(chain.complete);
  ASSERT_EQ(chain.states(), 5);
  const Absorption a = absorb(chain);
  EXPECT_EQ(a.components, 3);
  EXPECT_EQ(a.largest_component, 2);
  ASSERT_EQ(a.sinks.size(), 2u);
  const SinkComponent& single = chain.profile(a.sinks[0].states[0])[0] == 2 ? a.sinks[0] : a.sinks[1];
  const SinkComponent& pair = &single == &a.sinks[0] ? a.sinks[1] : a.sinks[0];
  EXPECT_NEAR(single.probability, 0.5, 1e-12);
  EXPECT_NEAR(pair.probability, 0.5, 1e-12);
  ASSERT_EQ(pair.states.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(pair.stationary[k], chain.profile(pair.states[k])[0] == 3 ? 0.25 : 0.75, 1e-12);
  }
  EXPECT_NEAR(a.expected_steps, 5, 1e-12);
  EXPECT_NEAR(a.expected_moves, 3, 1e-12);
}

/// Matching pennies with a third, dominated action of the row player: a two-player table
/// game whose best responses cycle, as a revision process (random player, best response
/// by SPEC's rule, tolerance included).
class PenniesProcess : public RevisionProcess {
 public:
  int width() const override { return 2; }
  static double payoff(int player, int row, int column) {
    if (row == 2) return player == 0 ? -1 : 0;  // the column player is indifferent there
    const double match = row == column ? 1 : -1;
    return player == 0 ? match : -match;
  }
  void steps(std::span<const int> from, StepList& out) override {
    for (int player = 0; player < 2; ++player) {
      const int actions = player == 0 ? 3 : 2;
      auto value = [&](int a) { return player == 0 ? payoff(0, a, from[1]) : payoff(1, from[0], a); };
      const double now = value(from[static_cast<std::size_t>(player)]);
      double best = now;
      for (int a = 0; a < actions; ++a) best = std::max(best, value(a));
      if (best - now <= kTolerance) continue;
      for (int a = 0; a < actions; ++a) {
        if (value(a) >= best - kTolerance) {
          out.add_move(from, player, a, 0.5);
          break;
        }
      }
    }
  }
};

TEST(SinkEquilibria, MatchingPenniesCyclesUniformlyAfterOneMove) {
  // From (2, 0) only the row player moves (to 0): two steps, one move, on average. Then
  // every profile of the 4-cycle has exactly one mover, each step moves with 1/2: the
  // walk inside is uniform.
  PenniesProcess process;
  StopWatch watch = unlimited();
  const RevisionChain chain = explore(process, {2, 0}, 100, watch);
  ASSERT_EQ(chain.states(), 5);
  const Absorption a = absorb(chain);
  ASSERT_EQ(a.sinks.size(), 1u);
  EXPECT_EQ(a.sinks[0].states.size(), 4u);
  EXPECT_EQ(a.largest_component, 4);
  EXPECT_NEAR(a.sinks[0].probability, 1, 1e-12);
  for (const double p : a.sinks[0].stationary) EXPECT_NEAR(p, 0.25, 1e-12);
  EXPECT_NEAR(a.expected_steps, 2, 1e-12);
  EXPECT_NEAR(a.expected_moves, 1, 1e-12);
}

/// Vehicle 0 switches between the ends of its window at every step: play never rests.
class FlipProcess : public RevisionProcess {
 public:
  explicit FlipProcess(const Game& game) : game_(game) {}
  int width() const override { return game_.vehicle_count(); }
  void steps(std::span<const int> from, StepList& out) override {
    const int other = from[0] == game_.first_slot(0) ? game_.last_slot(0) : game_.first_slot(0);
    out.add_move(from, 0, other, 0.25);
  }

 private:
  const Game& game_;
};

TEST(SinkEquilibria, ACyclingSinkOfAGameIsReportedWithItsExpectedWelfare) {
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":1000}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,100]},
                {"id":"B","destination":"v2","preferred":100,"window":[0,100]}]})");
  FlipProcess process(game);
  StopWatch watch = unlimited();
  const EndDistribution d =
      end_distribution(game, process, game.preferred_profile(), RevisionRule::best, 100, std::nullopt, watch);
  ASSERT_TRUE(d.complete);
  EXPECT_EQ(d.reachable, 2);
  EXPECT_TRUE(d.ends.empty());
  ASSERT_EQ(d.cycles.size(), 1u);
  EXPECT_EQ(d.largest_component, 2);
  const CyclingSink& c = d.cycles[0];
  EXPECT_NEAR(c.probability, 1, 1e-12);
  ASSERT_EQ(c.profiles.size(), 2u);
  const double w = 0.5 * (evaluate(game, c.profiles[0]).welfare + evaluate(game, c.profiles[1]).welfare);
  EXPECT_NEAR(c.stationary[0], 0.5, 1e-12);
  EXPECT_NEAR(c.welfare, w, 1e-12);
  EXPECT_NEAR(d.expected_welfare, w, 1e-12);
  EXPECT_NEAR(d.expected_revisions, 0, 1e-12);  // the start is inside the sink already
}

TEST(StepList, StoresNoMoreThanItsCapAndCountsWhatItWasAskedFor) {
  StepList steps(10);  // 40 bytes a profile
  steps.cap_bytes(100);
  const std::vector<int> from(10, 0);
  for (int i = 0; i < 3; ++i) steps.add_move(from, i, 1, 1.0 / 3);
  EXPECT_EQ(steps.size(), 2u);
  EXPECT_TRUE(steps.over());
  EXPECT_EQ(steps.wanted_bytes(), 120u);
  EXPECT_EQ(steps.profile(1)[1], 1);
  steps.clear();
  steps.add_move(from, 0, 1, 1.0);
  EXPECT_FALSE(steps.over());
  EXPECT_EQ(steps.size(), 1u);
}

TEST(RandomOrder, AWideGameStopsForMemoryBeforeItsFirstStateOutgrowsTheLimit) {
  // 20,000 trucks: the first state's steps hold one 20,000-slot profile per mover, 1.6 GB
  // at full size. With the limit 200 MiB above what the process holds, the list must stop
  // at its cap and the solve report memory-limit, not allocate past the limit first.
  const Game game = testing::paper_game(20000, 100 * 86400, 1);
  Options options;
  options.limits.memory_bytes = resident_bytes() + (std::size_t{200} << 20);
  const Result r = find_solver("random-order")->solve(game, options);
  EXPECT_EQ(r.stop, StopReason::memory_limit) << r.message;
  // The process's peak resident size (VmHWM): what was allocated and freed again counts.
  std::ifstream status("/proc/self/status");
  std::size_t peak_kib = 0;
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmHWM:", 0) == 0) peak_kib = std::stoul(line.substr(6));
  }
  ASSERT_GT(peak_kib, 0u);
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer keeps freed blocks resident in its quarantine (256 MiB by default).
  const std::size_t slack = std::size_t{320} << 20;
#else
  const std::size_t slack = std::size_t{64} << 20;
#endif
  EXPECT_LT(peak_kib * 1024, options.limits.memory_bytes + slack);
}

TEST(RandomOrder, StateLimitIsReportedNotGuessed) {
  const Game game = paper_game(10, 600, 3);
  StopWatch watch = unlimited();
  const EndDistribution whole =
      end_distribution(game, game.preferred_profile(), RevisionRule::best, 1'000'000, std::nullopt, watch);
  ASSERT_TRUE(whole.complete);
  ASSERT_GT(whole.reachable, 10);
  const EndDistribution d =
      end_distribution(game, game.preferred_profile(), RevisionRule::best, whole.reachable - 1, std::nullopt, watch);
  EXPECT_FALSE(d.complete);
  EXPECT_EQ(d.stop, StopReason::size_cap);
  EXPECT_EQ(d.reachable, whole.reachable - 1);
  EXPECT_TRUE(d.ends.empty());
  EXPECT_NE(d.message.find("max-states"), std::string::npos);
}

/// Phi and W of every profile number of `d`, from scratch.
std::vector<double> potentials(const Game& game, const LogitDynamics& d) {
  std::vector<double> out;
  for (std::int64_t k = 0; k < d.profiles; ++k) out.push_back(evaluate(game, d.profile(k)).potential);
  return out;
}

TEST(LogitResponse, StationaryDistributionIsTheGibbsMeasureOfThePotential) {
  Rng rng(77);
  int checked = 0;
  LogitSettings lu_kept;
  lu_kept.method = LogitMethod::lu;
  lu_kept.keep_stationary = true;
  for (int trial = 0; trial < 60; ++trial) {
    const Game game(random_small_instance(rng, 5, 6));
    if (testing::profile_count(game) > 3000) continue;
    StopWatch watch = unlimited();
    const LogitDynamics d = logit_dynamics(game, game.preferred_profile(), {0.0, 0.2, 1.0}, lu_kept, watch);
    ASSERT_EQ(d.stop, StopReason::none) << d.message;
    const std::vector<double> phi = potentials(game, d);
    const double top = *std::max_element(phi.begin(), phi.end());
    for (const LogitPoint& p : d.points) {
      if (p.beta <= 0.2) {
        EXPECT_TRUE(p.stationary_accurate) << "beta " << p.beta << " rcond " << p.stationary_rcond;
      }
      if (!p.stationary_accurate) continue;
      double z = 0;
      for (const double f : phi) z += std::exp(p.beta * (f - top));
      double total = 0;
      for (std::size_t k = 0; k < phi.size(); ++k) {
        EXPECT_NEAR(p.stationary[k], std::exp(p.beta * (phi[k] - top)) / z, 1e-10);
        total += p.stationary[k];
      }
      EXPECT_NEAR(total, 1, 1e-12);
      EXPECT_LE(p.closed_form_gap, 1e-10);
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

TEST(LogitResponse, TheThreeSolutionMethodsAgreeWhereEachIsTrusted) {
  Rng rng(31);
  LogitSettings lu, reduction, gradients;
  lu.method = LogitMethod::lu;
  reduction.method = gradients.method = LogitMethod::reversible;
  gradients.reduction_states = 0;  // conjugate gradients on every chain
  lu.keep_stationary = reduction.keep_stationary = true;
  int compared_lu = 0, compared_cg = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Game game = trial < 40 ? Game(random_small_instance(rng, 5, 6))
                                 : paper_game(3 + trial % 4, 300.0 * (trial % 6), static_cast<std::uint64_t>(trial));
    if (testing::profile_count(game) > 800) continue;
    StopWatch watch = unlimited();
    const std::vector<double> betas{0.3, 1.0, 2.0, 6.0};
    const LogitDynamics a = logit_dynamics(game, game.preferred_profile(), betas, lu, watch);
    const LogitDynamics b = logit_dynamics(game, game.preferred_profile(), betas, reduction, watch);
    const LogitDynamics c = logit_dynamics(game, game.preferred_profile(), betas, gradients, watch);
    ASSERT_EQ(a.points.size(), betas.size());
    ASSERT_EQ(b.points.size(), betas.size());
    ASSERT_EQ(c.points.size(), betas.size());
    for (std::size_t k = 0; k < betas.size(); ++k) {
      const LogitPoint &x = a.points[k], &y = b.points[k], &z = c.points[k];
      EXPECT_EQ(y.method, LogitMethod::reversible);
      // The vehicle game is a potential game: its logit chain is reversible, and state
      // reduction is trusted at any beta.
      EXPECT_TRUE(y.stationary_accurate) << "balance gap " << y.balance_gap;
      EXPECT_TRUE(y.hitting_accurate);
      if (x.stationary_accurate) {
        for (std::size_t s = 0; s < x.stationary.size(); ++s) {
          EXPECT_NEAR(x.stationary[s], y.stationary[s], 1e-10) << "rcond " << x.stationary_rcond;
        }
      }
      if (y.hitting_solver == HittingSolver::none) continue;  // the start is a maximiser
      EXPECT_EQ(y.hitting_solver, HittingSolver::reduction);
      EXPECT_EQ(z.hitting_solver, HittingSolver::conjugate_gradients);
      if (x.hitting_accurate) {
        EXPECT_NEAR(x.hitting_time, y.hitting_time, 1e-7 * y.hitting_time)
            << "beta " << betas[k] << " rcond " << x.hitting_rcond;
        ++compared_lu;
      }
      if (z.hitting_accurate) {
        EXPECT_NEAR(z.hitting_time, y.hitting_time, 1e-6 * y.hitting_time) << "beta " << betas[k];
        ++compared_cg;
      }
    }
  }
  EXPECT_GT(compared_lu, 40);
  EXPECT_GT(compared_cg, 40);
}

TEST(LogitResponse, HittingTimeMatchesSimulation) {
  const Game game = paper_game(4, 600, 5);
  const double beta = 0.5;
  StopWatch watch = unlimited();
  const LogitDynamics d = logit_dynamics(game, game.preferred_profile(), {beta}, LogitSettings{}, watch);
  ASSERT_EQ(d.points.size(), 1u);
  ASSERT_TRUE(d.points[0].hitting_accurate);
  const std::vector<double> phi = potentials(game, d);
  const double top = *std::max_element(phi.begin(), phi.end());
  // Choice probabilities of each (profile, vehicle), from the plain values.
  std::map<std::pair<Profile, int>, std::vector<double>> choice;
  std::map<Profile, double> potential_of;
  std::mt19937_64 engine(5);
  std::uniform_real_distribution<double> unit(0, 1);
  SampleMean hitting;
  for (int run = 0; run < 100'000; ++run) {
    Profile s = game.preferred_profile();
    double steps = 0;
    for (;;) {
      auto known = potential_of.find(s);
      if (known == potential_of.end()) known = potential_of.emplace(s, evaluate(game, s).potential).first;
      if (known->second >= top - kTolerance) break;
      ++steps;
      const int i = static_cast<int>(engine() % static_cast<std::uint64_t>(game.vehicle_count()));
      auto it = choice.find({s, i});
      if (it == choice.end()) {
        std::vector<double> w;
        double z = 0;
        for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
          w.push_back(std::exp(beta * plain_value(game, s, i, a, Objective::utility)));
          z += w.back();
        }
        for (double& x : w) x /= z;
        it = choice.emplace(std::pair{s, i}, w).first;
      }
      double r = unit(engine);
      std::size_t a = 0;
      while (a + 1 < it->second.size() && r >= it->second[a]) r -= it->second[a++];
      s[static_cast<std::size_t>(i)] = game.first_slot(i) + static_cast<int>(a);
    }
    hitting.add(steps);
  }
  EXPECT_GT(d.points[0].hitting_time, 1);
  EXPECT_NEAR(hitting.mean(), d.points[0].hitting_time, 3.29 * hitting.standard_error());
}

TEST(LogitResponse, RefusesAProfileSpaceAboveTheLimit) {
  const Game game = paper_game(10, 1500, 7);
  StopWatch watch = unlimited();
  const LogitDynamics d = logit_dynamics(game, game.preferred_profile(), {1.0}, LogitSettings{1000}, watch);
  EXPECT_EQ(d.stop, StopReason::size_cap);
  EXPECT_TRUE(d.points.empty());
  EXPECT_NE(d.message.find("(max-profiles)"), std::string::npos);
}

}  // namespace
}  // namespace platoon
