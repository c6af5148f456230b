// Extreme but legal magnitudes: times up to 1e9 s with ties, lengths 1 m to 1e7 m, rates
// 1e-12 to 1e3. Slots must group ties exactly and the fast paths must agree with the
// from-scratch reference.
#include <gtest/gtest.h>

#include <cmath>

#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

double log_uniform(Rng& rng, double lo, double hi) { return std::exp(rng.uniform(std::log(lo), std::log(hi))); }

Instance extreme_instance(Rng& rng) {
  Instance inst = testing::random_small_instance(rng, 7, 7);
  std::vector<RoadSegment> segments;
  for (int e = 0; e < inst.network.edge_count(); ++e) {
    RoadSegment seg = inst.network.segment(e);
    seg.length = log_uniform(rng, 1.0, 1e7);
    segments.push_back(seg);
  }
  inst.network = RoadTree::build(inst.network.node_name(0), segments);
  const double kp = log_uniform(rng, 1e-12, 1e3);
  const double kt = log_uniform(rng, 1e-12, 1e3);
  inst.saving = std::make_shared<FollowerSaving>(kp);
  inst.deviation = std::make_shared<LinearDeviation>(kt);
  const double base = std::floor(rng.uniform(0, 1e9));
  for (Vehicle& v : inst.vehicles) {
    // A few distinct times near 1e9, repeated, with windows that reach across them.
    v.preferred = base + 0.25 * static_cast<double>(rng.below(4));
    v.earliest = v.preferred - 1.0;
    v.latest = v.preferred + 1.0;
  }
  return inst;
}

TEST(Numerics, TiesGroupExactlyAndFastPathsAgreeAtExtremeMagnitudes) {
  Rng rng(1e9);
  for (int g = 0; g < 300; ++g) {
    const Instance inst = extreme_instance(rng);
    const Game game(inst);
    for (int i = 0; i < game.vehicle_count(); ++i) {
      EXPECT_EQ(game.slot_time(game.preferred_slot(i)), inst.vehicles[static_cast<std::size_t>(i)].preferred);
      EXPECT_EQ(game.find_slot(inst.vehicles[static_cast<std::size_t>(i)].preferred), game.preferred_slot(i));
    }
    Options plain;
    plain.values.set("incremental", false);
    const Result a = find_solver("best-response")->solve(game, Options{}, Hooks{});
    const Result b = find_solver("best-response")->solve(game, plain, Hooks{});
    EXPECT_EQ(a.profile, b.profile) << "game " << g;
    EXPECT_TRUE(improvements(game, a.profile).empty()) << "game " << g;
  }
}

}  // namespace
}  // namespace platoon
