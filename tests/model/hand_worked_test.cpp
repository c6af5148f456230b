// Three tiny instances worked out by hand; the arithmetic is in the comments.
#include <gtest/gtest.h>

#include "model/evaluation.hpp"
#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

Result run(const Game& game, const char* solver) { return find_solver(solver)->solve(game, Options{}, Hooks{}); }

// One edge of 1000 m, f(n) = 0.01 (n-1)/n, beta = 0.1 |s - t|.
// A: t=0, B: t=10, both windows [0, 100]; slots {0, 10}.
// BRD, round 1: A alone at 0 has u = 0; at 10 with B: f(2) 1000 - 0.1*10 = 5 - 1 = 4 > 0,
// so A moves to 10. B at 10 with A: u = 5; at 0 alone: 0 - 1 = -1; stays.
// Round 2 changes nothing: rounds 2, moves 1.
// u_A = 4, u_B = 5, F = 10, D = 1, W = 9, Phi = r(2) 1000 - 1 = (0 + 0.005) 1000 - 1 = 4.
TEST(HandWorked, TwoVehiclesOneEdge) {
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":1000}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,100]},
                {"id":"B","destination":"v2","preferred":10,"window":[0,100]}]})");
  const Result r = run(game, "best-response");
  EXPECT_EQ(r.status, Status::equilibrium);
  EXPECT_EQ(r.profile, (Profile{1, 1}));
  EXPECT_EQ(r.stats.rounds, 2);
  EXPECT_EQ(r.stats.moves, 1);
  const Evaluation ev = evaluate(game, r.profile);
  EXPECT_NEAR(ev.utilities[0], 4.0, 1e-12);
  EXPECT_NEAR(ev.utilities[1], 5.0, 1e-12);
  EXPECT_NEAR(ev.fuel_saving, 10.0, 1e-12);
  EXPECT_NEAR(ev.deviation_cost, 1.0, 1e-12);
  EXPECT_NEAR(ev.welfare, 9.0, 1e-12);
  EXPECT_NEAR(ev.potential, 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(ev.non_platooning_share, 0.0);
  ASSERT_EQ(ev.platoons.size(), 1u);
  EXPECT_EQ(ev.platoons[0].vehicles, (std::vector<int>{0, 1}));
}

// Tree v1-v2 (100), v2-v3 (200), v2-v4 (300); f table [0, 0.02, 0.01] (f(3+) = 0.01, not
// monotone); beta early 0.05, late 0.1.  A->v3 t=0, B->v4 t=10, C->v3 t=20, windows [0,20].
// All at 10: u_A = f(3)100 + f(2)200 - 0.1*10 = 1 + 4 - 1 = 4, u_B = f(3)100 + f(1)300 = 1,
//   u_C = 1 + 4 - 0.05*10 = 4.5; F = 5 + 1 + 5 = 11, D = 1.5, W = 9.5,
//   Phi = r(3)100 + r(2)200 + r(1)300 - D = 3 + 4 + 0 - 1.5 = 5.5.
// BRD from (0,10,20): A: at 10 with B 2 - 1 = 1, at 20 with C 6 - 2 = 4 > 0: moves to 20.
//   B: at 0 alone -0.5, at 20 with A,C f(3)100 - 1 = 0, not > 0: stays. C with A: 6, stays.
//   Round 2: nothing. Profile (20, 10, 20): u = (4, 0, 6), F = 12, D = 2, W = 10,
//   Phi = r(2)100 + r(2)200 - 2 = 2 + 4 - 2 = 4, B alone on its first edge: share 1/3.
// Cooperative: h(m) = g(m+1) - g(m) with g(n) = n f(n): h(0)=0, h(1)=0.04, h(2)=-0.01.
//   A: at 10: 0.04*100 - 1 = 3, at 20: 0.04*300 - 2 = 10: moves to 20. B: at 20: -0.01*100 - 1
//   = -2, at 0: -0.5: stays. C: stays. Same profile, W = 10.
TEST(HandWorked, SplittingPlatoonWithNonMonotoneTable) {
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":100},
      {"from":"v2","to":"v3","length":200},{"from":"v2","to":"v4","length":300}]},
    "saving":{"model":"table","values":[0,0.02,0.01]},
    "deviation":{"model":"asymmetric","early":0.05,"late":0.1},
    "vehicles":[{"id":"A","destination":"v3","preferred":0,"window":[0,20]},
                {"id":"B","destination":"v4","preferred":10,"window":[0,20]},
                {"id":"C","destination":"v3","preferred":20,"window":[0,20]}]})");
  const Evaluation all10 = evaluate(game, Profile{1, 1, 1});
  EXPECT_NEAR(all10.utilities[0], 4.0, 1e-12);
  EXPECT_NEAR(all10.utilities[1], 1.0, 1e-12);
  EXPECT_NEAR(all10.utilities[2], 4.5, 1e-12);
  EXPECT_NEAR(all10.fuel_saving, 11.0, 1e-12);
  EXPECT_NEAR(all10.welfare, 9.5, 1e-12);
  EXPECT_NEAR(all10.potential, 5.5, 1e-12);
  ASSERT_EQ(all10.platoons.size(), 1u);
  ASSERT_EQ(all10.platoons[0].edges.size(), 3u);
  EXPECT_EQ(all10.platoons[0].edges[0].size, 3);  // v1-v2
  EXPECT_EQ(all10.platoons[0].edges[1].size, 2);  // v2-v3
  EXPECT_EQ(all10.platoons[0].edges[2].size, 1);  // v2-v4

  for (const char* solver : {"best-response", "cooperative-local"}) {
    const Result r = run(game, solver);
    EXPECT_EQ(r.profile, (Profile{2, 1, 2})) << solver;
    EXPECT_EQ(r.stats.rounds, 2) << solver;
    EXPECT_EQ(r.stats.moves, 1) << solver;
    const Evaluation ev = evaluate(game, r.profile);
    EXPECT_NEAR(ev.utilities[0], 4.0, 1e-12);
    EXPECT_NEAR(ev.utilities[1], 0.0, 1e-12);
    EXPECT_NEAR(ev.utilities[2], 6.0, 1e-12);
    EXPECT_NEAR(ev.welfare, 10.0, 1e-12);
    EXPECT_NEAR(ev.potential, 4.0, 1e-12);
    EXPECT_NEAR(ev.non_platooning_share, 1.0 / 3.0, 1e-15);
  }
}

// Ties. One edge of 1000 m, f(n) = 0.01 (n-1)/n. A: t=10, window [0,20]; B fixed at 0,
// C fixed at 20. With kt = 0.1 A gains 5 - 1 = 4 at 0 and at 20: a tie, so A takes the
// earliest, 0. u = (4, 5, 0), W = 9, Phi = 5 - 1 = 4, C alone: share 1/3.
// With kt = 0.5 A would gain 5 - 5 = 0, not more than the tolerance: A stays at 10.
TEST(HandWorked, TiesGoToTheEarliestSlotAndZeroGainsDoNotMove) {
  auto instance = [](const char* kt) {
    return testing::game_from_json(std::string(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":1000}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":)") +
                                   kt + R"(},
    "vehicles":[{"id":"A","destination":"v2","preferred":10,"window":[0,20]},
                {"id":"B","destination":"v2","preferred":0,"window":[0,0]},
                {"id":"C","destination":"v2","preferred":20,"window":[20,20]}]})");
  };
  const Game tie = instance("0.1");
  const Result r = run(tie, "best-response");
  EXPECT_EQ(r.profile, (Profile{0, 0, 2}));
  const Evaluation ev = evaluate(tie, r.profile);
  EXPECT_NEAR(ev.utilities[0], 4.0, 1e-12);
  EXPECT_NEAR(ev.utilities[1], 5.0, 1e-12);
  EXPECT_NEAR(ev.utilities[2], 0.0, 1e-12);
  EXPECT_NEAR(ev.potential, 4.0, 1e-12);
  EXPECT_NEAR(ev.non_platooning_share, 1.0 / 3.0, 1e-15);

  const Game flat = instance("0.5");
  const Result stay = run(flat, "best-response");
  EXPECT_EQ(stay.profile, (Profile{1, 0, 2}));
  EXPECT_EQ(stay.stats.moves, 0);
  EXPECT_EQ(stay.stats.rounds, 1);
}

}  // namespace
}  // namespace platoon
