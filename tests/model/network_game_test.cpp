// The network game: its road network, the one-hub case against the one-origin game, and
// the potential property on random networks.
#include "model/network_game.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/network_generator.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/network/network_dynamics.hpp"
#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

/// Uniform on [lo, hi].
int pick(Rng& rng, int lo, int hi) { return lo + static_cast<int>(rng.below(static_cast<std::uint64_t>(hi - lo + 1))); }

PlanProfile as_plans(const Profile& profile) {
  PlanProfile plans;
  for (int s : profile) plans.push_back(TruckPlan{s, {}});
  return plans;
}

/// Every figure of `profile` in the one-origin game equals the network game's with one hub.
void expect_same_figures(const Game& game, const NetworkGame& net, const Profile& profile) {
  const Evaluation one = evaluate(game, profile);
  const NetworkEvaluation many = evaluate(net, as_plans(profile));
  for (int i = 0; i < game.vehicle_count(); ++i) {
    // The same sums in the same order: equal to the bit.
    ASSERT_EQ(one.utilities[static_cast<std::size_t>(i)], many.utilities[static_cast<std::size_t>(i)])
        << "vehicle " << i;
  }
  EXPECT_NEAR(one.welfare, many.welfare, 1e-9);
  EXPECT_NEAR(one.potential, many.potential, 1e-9);
  EXPECT_EQ(improvements(game, profile).empty(), is_network_equilibrium(net, as_plans(profile)));
}

/// The one-hub network game's actions, figures, NE and Algorithm 1 are the one-origin
/// game's; `all_profiles` checks every profile (small games), otherwise `samples` random ones.
void expect_one_hub_is_one_origin(const Instance& instance, bool all_profiles, int samples, std::uint64_t seed) {
  const Game game(instance);
  const NetworkGame net(one_hub_network(instance));
  ASSERT_EQ(net.origin_slots(0), game.slots());
  for (int i = 0; i < game.vehicle_count(); ++i) {
    ASSERT_EQ(net.first_slot(i), game.first_slot(i));
    ASSERT_EQ(net.last_slot(i), game.last_slot(i));
    ASSERT_EQ(net.preferred_slot(i), game.preferred_slot(i));
    ASSERT_EQ(net.plans(i).size(), static_cast<std::size_t>(game.action_count(i)));
  }
  if (all_profiles) {
    const long long count = testing::profile_count(game);
    std::vector<Profile> one_ne;
    double w_star = -1e308, phi_max = -1e308, best = -1e308, worst = 1e308;
    for (long long code = 0; code < count; ++code) {
      const Profile p = testing::decode_profile(game, code);
      expect_same_figures(game, net, p);
      const Evaluation ev = evaluate(game, p);
      w_star = std::max(w_star, ev.welfare);
      phi_max = std::max(phi_max, ev.potential);
      if (improvements(game, p).empty()) {
        one_ne.push_back(p);
        best = std::max(best, ev.welfare);
        worst = std::min(worst, ev.welfare);
      }
    }
    const NetworkEquilibria network_ne = network_equilibria_by_brute_force(net);
    ASSERT_TRUE(network_ne.complete);
    ASSERT_EQ(network_ne.equilibria.size(), one_ne.size());
    EXPECT_NEAR(network_ne.optimum_welfare, w_star, 1e-9);
    EXPECT_NEAR(network_ne.max_potential, phi_max, 1e-9);
    EXPECT_NEAR(network_ne.best_welfare, best, 1e-9);
    EXPECT_NEAR(network_ne.worst_welfare, worst, 1e-9);
    // The potential maximiser is an NE (a potential game).
    EXPECT_TRUE(is_network_equilibrium(net, network_ne.potential_maximiser));
  } else {
    Rng rng(seed);
    for (int k = 0; k < samples; ++k) {
      Profile p(static_cast<std::size_t>(game.vehicle_count()));
      for (int i = 0; i < game.vehicle_count(); ++i)
        p[static_cast<std::size_t>(i)] = pick(rng, game.first_slot(i), game.last_slot(i));
      expect_same_figures(game, net, p);
    }
  }
  StopWatch unlimited(Limits{0, 0, 0}, nullptr);
  const Result dynamics = sweep_dynamics(game, Objective::utility, unlimited);
  const NetworkDynamics network = network_sweep_dynamics(net);
  ASSERT_TRUE(network.converged);
  EXPECT_EQ(network.profile, as_plans(dynamics.profile));
  EXPECT_EQ(network.rounds, dynamics.stats.rounds);
  EXPECT_EQ(network.moves, dynamics.stats.moves);
}

TEST(NetworkGame, OneHubIsTheOneOriginGameOnEveryInstanceFile) {
  int files = 0;
  // Every instance file, the worst-case search's finds included (not their configs, the
  // bare road trees of networks/ nor the network game's files of network/).
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(std::string(PLATOON_SOURCE_DIR) + "/instances")) {
    if (entry.path().extension() != ".json" || entry.path().filename() == "config.json" ||
        entry.path().parent_path().filename() == "networks" || entry.path().parent_path().filename() == "network")
      continue;
    SCOPED_TRACE(entry.path().string());
    const Instance instance = load_instance(entry.path().string());
    const bool small = testing::profile_count(Game(instance)) <= 50000;
    expect_one_hub_is_one_origin(instance, small, 300, 7);
    ++files;
  }
  EXPECT_GE(files, 20);
}

TEST(NetworkGame, OneHubIsTheOneOriginGameOnSmallRandomGames) {
  Rng rng(2024);
  for (int k = 0; k < 300; ++k) {
    SCOPED_TRACE(k);
    expect_one_hub_is_one_origin(testing::random_small_instance(rng, 5, 6), true, 0, 0);
  }
}

TEST(NetworkGame, OneHubIsTheOneOriginGameOnThePaperStudy) {
  // The paper's study: N = 10, alpha 0 to 1500, 100 seeds. Every NE that enumerate lists is
  // a network NE too, and random profiles agree on every figure and on being an NE.
  const SolverEntry& enumerate = require_solver("enumerate", "test");
  for (int alpha = 0; alpha <= 1500; alpha += 100) {
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      GeneratorOptions options;
      options.vehicles = 10;
      options.alpha = alpha;
      options.seed = seed;
      const Instance instance = generate_instance(options);
      SCOPED_TRACE("alpha " + std::to_string(alpha) + " seed " + std::to_string(seed));
      expect_one_hub_is_one_origin(instance, false, 5, seed);
      const Game game(instance);
      const NetworkGame net(one_hub_network(instance));
      const Result r = enumerate.solve(game, Options{});
      const auto* summary = dynamic_cast<const EquilibriumSummary*>(r.report.get());
      ASSERT_NE(summary, nullptr);
      ASSERT_TRUE(summary->listed_all);
      for (const Equilibrium& e : summary->equilibria) ASSERT_TRUE(is_network_equilibrium(net, as_plans(e.profile)));
    }
  }
}

/// A random network: nodes in a plane-like order with edges both ways between near ones,
/// some hubs, trucks between random nodes on their shortest routes (skipped where two tie),
/// windows at the origin, waits at the hubs.
NetworkInstance random_network(Rng& rng) {
  NetworkInstance out;
  out.name = "random";
  const int nodes = pick(rng, 3, 7);
  for (int v = 0; v < nodes; ++v) out.network.add_node("n" + std::to_string(v), rng.below(3) != 0);
  for (int v = 1; v < nodes; ++v) {
    const int u = pick(rng, std::max(0, v - 3), v - 1);
    const double d = std::round(rng.uniform(1000, 20000));
    // Travel times on a coarse grid, so that trucks from different hubs meet.
    const double t = 60.0 * pick(rng, 1, 4);
    out.network.add_edge("n" + std::to_string(u), "n" + std::to_string(v), d, t);
    if (rng.below(2) == 0) out.network.add_edge("n" + std::to_string(v), "n" + std::to_string(u), d, t);
  }
  if (rng.below(2) == 0) {
    out.saving = std::make_shared<FollowerSaving>(5e-5);
  } else {
    std::vector<double> table;
    for (int k = 0; k < 4; ++k) table.push_back(rng.uniform(0, 1e-4));
    out.saving = std::make_shared<TableSaving>(table);
  }
  out.deviation = std::make_shared<LinearDeviation>(rng.uniform(1e-3, 3e-2));
  out.waiting_cost = rng.uniform(0, 2e-2);
  const int trucks = pick(rng, 1, 5);
  for (int attempt = 0; static_cast<int>(out.trucks.size()) < trucks && attempt < 50; ++attempt) {
    const int a = pick(rng, 0, nodes - 1);
    const int b = pick(rng, 0, nodes - 1);
    if (a == b) continue;
    NetworkTruck t;
    t.id = std::to_string(out.trucks.size() + 1);
    t.origin = a;
    t.destination = b;
    try {
      t.route = out.network.shortest_route(a, b, "trucks");
    } catch (const InvalidInput&) {
      continue;  // no route, or two tie
    }
    t.preferred = 60.0 * pick(rng, 0, 10);
    t.earliest = t.preferred - 60.0 * pick(rng, 0, 3);
    t.latest = t.preferred + 60.0 * pick(rng, 0, 3);
    t.max_wait = 60.0 * pick(rng, 0, 6);
    out.trucks.push_back(std::move(t));
  }
  return out;
}

/// visit(game, rng) on `count` random networks with at least one truck, drawn from `seed`.
template <class Visit>
void on_random_networks(std::uint64_t seed, int count, Visit visit) {
  Rng rng(seed);
  for (int drawn = 0; drawn < count;) {
    NetworkInstance instance = random_network(rng);
    if (instance.trucks.empty()) continue;
    const NetworkGame game(std::move(instance));
    ++drawn;
    visit(game, rng);
  }
}

TEST(NetworkGame, IsAnExactPotentialGameOnRandomNetworks) {
  // Phi(s') - Phi(s) = u_i(s') - u_i(s) for every unilateral change, on 1,000 networks.
  int changes = 0, met = 0, waits = 0, paper_broken = 0, enumerated = 0;
  on_random_networks(99, 1000, [&](const NetworkGame& game, Rng& rng) {
    std::vector<std::vector<TruckPlan>> plans;
    PlanProfile profile;
    for (int i = 0; i < game.truck_count(); ++i) {
      plans.push_back(game.plans(i));
      ASSERT_EQ(game.plan_count(i), static_cast<double>(plans.back().size()));
      if (plans.back().size() > static_cast<std::size_t>(game.last_slot(i) - game.first_slot(i) + 1)) ++waits;
      profile.push_back(plans.back()[static_cast<std::size_t>(rng.below(plans.back().size()))]);
    }
    for (int k = 0; k < 5; ++k) {
      const int i = pick(rng, 0, game.truck_count() - 1);
      const auto& own = plans[static_cast<std::size_t>(i)];
      PlanProfile moved = profile;
      moved[static_cast<std::size_t>(i)] = own[static_cast<std::size_t>(rng.below(own.size()))];
      const NetworkEvaluation before = evaluate(game, profile);
      const NetworkEvaluation after = evaluate(game, moved);
      ASSERT_NEAR(after.potential - before.potential,
                  after.utilities[static_cast<std::size_t>(i)] - before.utilities[static_cast<std::size_t>(i)], 1e-9);
      ++changes;
      if (after.fuel_saving > 0) ++met;
      // The paper's printed r(n) = n f(n) makes the potential W itself: not a potential.
      const double paper_change = after.welfare - before.welfare;
      if (std::abs(paper_change - (after.utilities[static_cast<std::size_t>(i)] -
                                   before.utilities[static_cast<std::size_t>(i)])) > 1e-6)
        ++paper_broken;
      profile = std::move(moved);
    }
    // Algorithm 1 ends at an NE (a finite potential game), and so does the potential's
    // maximiser; W* is at least every NE's W.
    const NetworkDynamics dynamics = network_sweep_dynamics(game);
    ASSERT_TRUE(dynamics.converged);
    ASSERT_TRUE(is_network_equilibrium(game, dynamics.profile));
    const NetworkEquilibria all = network_equilibria_by_brute_force(game, 5000);
    if (all.complete) {
      ++enumerated;
      ASSERT_FALSE(all.equilibria.empty());
      EXPECT_TRUE(is_network_equilibrium(game, all.potential_maximiser));
      EXPECT_NE(std::find(all.equilibria.begin(), all.equilibria.end(), dynamics.profile), all.equilibria.end());
      EXPECT_GE(all.optimum_welfare + 1e-9, all.best_welfare);
      EXPECT_GE(all.best_welfare, all.worst_welfare);
      if (all.price_of_anarchy && all.price_of_stability) EXPECT_GE(*all.price_of_anarchy, *all.price_of_stability);
    }
  });
  EXPECT_EQ(changes, 5000);
  EXPECT_GT(met, 200);    // platoons do form: the property is not checked on lone trucks only
  EXPECT_GT(waits, 100);  // and trucks may wait at hubs for others
  EXPECT_GT(paper_broken, 50);
  EXPECT_GT(enumerated, 500);
}

TEST(NetworkGame, TheBestResponseProgramChoosesAsTheBruteForceOnRandomNetworks) {
  // Every truck of 5 random profiles of 1,000 random networks: the same plan, ties and the
  // rule to stay included; and Algorithm 1 by either ends at the same NE.
  int responses = 0, moved = 0, waited = 0;
  on_random_networks(7, 1000, [&](const NetworkGame& game, Rng& rng) {
    std::vector<std::vector<TruckPlan>> plans;
    for (int i = 0; i < game.truck_count(); ++i) plans.push_back(game.plans(i));
    for (int k = 0; k < 5; ++k) {
      PlanProfile profile;
      for (const auto& own : plans) profile.push_back(own[static_cast<std::size_t>(rng.below(own.size()))]);
      const NetworkState state(game, profile);
      for (int i = 0; i < game.truck_count(); ++i) {
        const TruckPlan fast = network_best_response(game, state, i);
        ASSERT_EQ(fast, network_best_response_by_brute_force(game, profile, i)) << "truck " << i;
        ASSERT_NEAR(state.utility(i, fast), network_utility(game, profile, i, fast), 1e-12);
        ++responses;
        if (!(fast == profile[static_cast<std::size_t>(i)])) ++moved;
        // A slot's first plan waits nowhere: any other waits somewhere.
        const auto& own = plans[static_cast<std::size_t>(i)];
        const auto first =
            std::find_if(own.begin(), own.end(), [&](const TruckPlan& p) { return p.origin_slot == fast.origin_slot; });
        if (!(*first == fast)) ++waited;
      }
    }
    // Algorithm 1 with the brute-force response, sweep by sweep, ends where the program's does.
    PlanProfile profile;
    for (int i = 0; i < game.truck_count(); ++i) profile.push_back(game.preferred_plan(i));
    for (bool changed = true; changed;) {
      changed = false;
      for (int i = 0; i < game.truck_count(); ++i) {
        TruckPlan next = network_best_response_by_brute_force(game, profile, i);
        if (next == profile[static_cast<std::size_t>(i)]) continue;
        profile[static_cast<std::size_t>(i)] = std::move(next);
        changed = true;
      }
    }
    ASSERT_EQ(network_sweep_dynamics(game).profile, profile);
  });
  EXPECT_GT(moved, responses / 10);  // the responses are not mostly "stay"
  EXPECT_GT(waited, 20);             // and some wait at a hub (37 of about 15,000 here)
}

TEST(NetworkGame, AlgorithmOneEndsAtAnEquilibriumOnCorridorDays) {
  // Days of 300 trucks on 3 and 6 hubs: the program's Algorithm 1 ends at a profile that
  // the plan-by-plan NE check accepts, with platoons and, on 6 hubs, trucks that wait.
  for (const int hubs : {3, 6}) {
    CorridorOptions options;
    options.hubs = hubs;
    options.trucks = 300;
    options.seed = static_cast<std::uint64_t>(hubs);
    const NetworkGame game(generate_corridor(options));
    const NetworkDynamics dynamics = network_sweep_dynamics(game);
    ASSERT_TRUE(dynamics.converged);
    EXPECT_TRUE(is_network_equilibrium(game, dynamics.profile));
    const NetworkEvaluation ev = evaluate(game, dynamics.profile);
    EXPECT_GT(ev.fuel_saving, 0);
    int waiting = 0;
    for (int i = 0; i < game.truck_count(); ++i) {
      const TruckPlan& plan = dynamics.profile[static_cast<std::size_t>(i)];
      const std::vector<TruckPlan> plans = game.plans(i);
      const auto first = std::find_if(plans.begin(), plans.end(),
                                      [&](const TruckPlan& p) { return p.origin_slot == plan.origin_slot; });
      if (!(*first == plan)) ++waiting;
    }
    // On 3 hubs none waits (17 of 300 on 6): a truck can as well leave its origin at the
    // time another passes it, and waiting pays only further on.
    if (hubs == 6) EXPECT_GT(waiting, 5);
  }
}

/// A corridor a -> b -> c, b a hub: truck 1 from a to c passes b at 600 s; truck 2 starts at
/// b, preferring 660 s. The second edge is 100 km: a platoon of two saves each
/// 5e-5 / 2 * 100000 = 2.5 $ there.
NetworkInstance corridor(double waiting_cost, double kt, double max_wait) {
  NetworkInstance out;
  out.name = "corridor";
  out.network.add_node("a", false);
  out.network.add_node("b", true);
  out.network.add_node("c", false);
  out.network.add_edge("a", "b", 15000, 600);
  out.network.add_edge("b", "c", 100000, 4000);
  out.saving = std::make_shared<FollowerSaving>(5e-5);
  out.deviation = std::make_shared<LinearDeviation>(kt);
  out.waiting_cost = waiting_cost;
  out.trucks.push_back({"1", 0, 2, {0, 1}, 0, 0, 0, max_wait, ""});
  out.trucks.push_back({"2", 1, 2, {1}, 660, 600, 720, 0, ""});
  return out;
}

TEST(NetworkGame, TrucksMeetAtAHubByHand) {
  // Waiting 60 s costs truck 1 60 c; leaving 60 s early costs truck 2 60 kt.
  {
    // c = 0.01 (0.6 $ < 2.5 $), kt = 0.05 (3 $ > 2.5 $): truck 1 waits, truck 2 leaves on time.
    const NetworkGame game(corridor(0.01, 0.05, 120));
    ASSERT_EQ(game.hub_times(1), (std::vector<double>{600}));
    ASSERT_EQ(game.origin_slots(1), (std::vector<double>{600, 660}));
    ASSERT_EQ(game.plans(0).size(), 1u);  // 600 is no later than its arrival: it only leaves on arrival
    const NetworkEquilibria ne = network_equilibria_by_brute_force(game);
    // Truck 1 cannot wait for 660 (not a hub time): it meets truck 2 only if truck 2 leaves at 600.
    ASSERT_EQ(ne.equilibria.size(), 1u);
    EXPECT_EQ(ne.equilibria[0][1].origin_slot, 1);  // 660: 3 $ to leave early is more than 2.5 $
    const NetworkEvaluation ev = evaluate(game, ne.equilibria[0]);
    EXPECT_NEAR(ev.welfare, 0.0, 1e-12);
  }
  {
    // kt = 0.02 (1.2 $ < 2.5 $): truck 2 leaves at 600 with truck 1, each saves 2.5 $.
    const NetworkGame game(corridor(0.01, 0.02, 120));
    const NetworkEquilibria ne = network_equilibria_by_brute_force(game);
    ASSERT_EQ(ne.equilibria.size(), 1u);
    EXPECT_EQ(ne.equilibria[0][1].origin_slot, 0);
    const NetworkEvaluation ev = evaluate(game, ne.equilibria[0]);
    EXPECT_NEAR(ev.utilities[0], 2.5, 1e-12);
    EXPECT_NEAR(ev.utilities[1], 2.5 - 1.2, 1e-12);
    EXPECT_EQ(network_sweep_dynamics(game).profile, ne.equilibria[0]);
  }
}

TEST(NetworkGame, ATruckWaitsAtAHubForOneThatDoesNot) {
  // Truck 2 now starts at a as well but 60 s after truck 1 prefers to: truck 1 may wait at
  // b for it (b's hub times: 600 and 660), paying 60 c.
  NetworkInstance instance = corridor(0.01, 0.05, 120);
  instance.trucks[1] = {"2", 0, 2, {0, 1}, 60, 60, 60, 0, ""};
  const NetworkGame game(instance);
  ASSERT_EQ(game.hub_times(1), (std::vector<double>{600, 660}));
  const std::vector<TruckPlan> plans = game.plans(0);
  ASSERT_EQ(plans.size(), 2u);  // on arrival (600) or at 660
  EXPECT_EQ(plans[1].departures, (std::vector<double>{660}));
  const NetworkEquilibria ne = network_equilibria_by_brute_force(game);
  // Its origin slots are 0 and 60 (truck 2's preferred time): leaving at 60 costs 0.9 $ and
  // meets truck 2 on both edges; waiting at b costs 0.6 $ and meets it on the second edge.
  for (const PlanProfile& p : ne.equilibria) EXPECT_TRUE(is_network_equilibrium(game, p));
  ASSERT_FALSE(ne.equilibria.empty());
  double best = -1e308;
  for (const TruckPlan& plan : plans) best = std::max(best, network_utility(game, ne.equilibria[0], 0, plan));
  EXPECT_NEAR(evaluate(game, ne.equilibria[0]).utilities[0], best, 1e-9);
  // Too short a wait allowed: it can no longer wait for truck 2 at b.
  EXPECT_EQ(NetworkGame(corridor(0.01, 0.05, 30)).plans(0).size(), 1u);
}

TEST(RoadNetwork, RefusesBadEdgesAndTiedRoutesByName) {
  RoadNetwork net;
  net.add_node("a", true);
  net.add_node("b", false);
  net.add_node("c", false);
  EXPECT_THROW(net.add_node("a", false), InvalidInput);
  EXPECT_THROW(net.add_edge("a", "x", 1, 1), InvalidInput);
  EXPECT_THROW(net.add_edge("a", "a", 1, 1), InvalidInput);
  EXPECT_THROW(net.add_edge("a", "b", 0, 1), InvalidInput);
  EXPECT_THROW(net.add_edge("a", "b", 1, -1), InvalidInput);
  net.add_edge("a", "b", 10, 1);
  net.add_edge("b", "c", 10, 1);
  net.add_edge("a", "c", 25, 1);
  EXPECT_EQ(net.shortest_route(0, 2, "t"), (std::vector<int>{0, 1}));
  EXPECT_THROW(net.shortest_route(2, 0, "t"), InvalidInput);  // no way back
  net.add_edge("a", "c", 20, 1);
  try {
    net.shortest_route(0, 2, "trucks[3]");
    FAIL() << "a tie must be refused";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.path(), "trucks[3]");
    EXPECT_NE(std::string(e.what()).find("two shortest routes"), std::string::npos);
  }
  EXPECT_EQ(net.route_through({0, 1, 2}, "t"), (std::vector<int>{0, 1}));
  EXPECT_THROW(net.route_through({2, 1}, "t"), InvalidInput);
  EXPECT_THROW(net.route_through({0, 1, 0}, "t"), InvalidInput);
}

}  // namespace
}  // namespace platoon
