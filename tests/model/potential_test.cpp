// Theorem 1 with the (fix) of SPEC §1: Phi changes exactly as the mover's utility does.
#include <gtest/gtest.h>

#include <cmath>

#include "model/evaluation.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

/// Phi computed with a caller-supplied edge term r, from scratch.
double potential_with(const Game& game, const Profile& s, double (*r)(const Game&, int)) {
  const Evaluation ev = evaluate(game, s);
  double phi = -ev.deviation_cost;
  for (int slot = 0; slot < game.slot_count(); ++slot) {
    for (int e = 0; e < game.network().edge_count(); ++e) {
      int n = 0;
      for (int i = 0; i < game.vehicle_count(); ++i) {
        if (s[static_cast<std::size_t>(i)] == slot && game.network().on_path(e, game.vehicle(i).destination)) ++n;
      }
      if (n > 0) phi += r(game, n) * game.edge_length(e);
    }
  }
  return phi;
}

double fixed_r(const Game& game, int n) { return game.potential_term(n); }
double printed_r(const Game& game, int n) { return n * game.saving(n); }  // the paper's typo

TEST(Potential, ChangesExactlyAsTheMoversUtilityOnAThousandRandomGames) {
  Rng rng(20261214);
  int checked = 0;
  for (int g = 0; g < 1000; ++g) {
    const Game game(testing::random_small_instance(rng));
    Profile s = testing::decode_profile(
        game, static_cast<long long>(rng.below(static_cast<std::uint64_t>(testing::profile_count(game)))));
    const Evaluation base = evaluate(game, s);
    EXPECT_NEAR(base.potential, potential_with(game, s, fixed_r), 1e-9);
    for (int i = 0; i < game.vehicle_count(); ++i) {
      for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
        Profile moved = s;
        moved[static_cast<std::size_t>(i)] = t;
        const Evaluation after = evaluate(game, moved);
        const double du = after.utilities[static_cast<std::size_t>(i)] - base.utilities[static_cast<std::size_t>(i)];
        ASSERT_NEAR(after.potential - base.potential, du, 1e-9) << "game " << g << " vehicle " << i << " slot " << t;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST(Potential, ThePapersPrintedTermBreaksThePotentialProperty) {
  Rng rng(7);
  int violations = 0;
  for (int g = 0; g < 200; ++g) {
    const Game game(testing::random_small_instance(rng));
    const Profile s = game.preferred_profile();
    const Evaluation base = evaluate(game, s);
    const double phi = potential_with(game, s, printed_r);
    for (int i = 0; i < game.vehicle_count(); ++i) {
      for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
        Profile moved = s;
        moved[static_cast<std::size_t>(i)] = t;
        const double du =
            evaluate(game, moved).utilities[static_cast<std::size_t>(i)] - base.utilities[static_cast<std::size_t>(i)];
        if (std::abs(potential_with(game, moved, printed_r) - phi - du) > 1e-9) ++violations;
      }
    }
  }
  EXPECT_GT(violations, 0) << "r(n) = n f(n) must not pass as a potential";
}

TEST(Potential, TermIsTheRunningSumOfSavings) {
  const Game game(testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"a","edges":[{"from":"a","to":"b","length":1}]},
    "saving":{"model":"table","values":[0.5,0.25,1.0]},"deviation":{"model":"linear","kt":0},
    "vehicles":[{"id":"1","destination":"b","preferred":0,"window":[0,0]},
                {"id":"2","destination":"b","preferred":0,"window":[0,0]},
                {"id":"3","destination":"b","preferred":0,"window":[0,0]},
                {"id":"4","destination":"b","preferred":0,"window":[0,0]}]})"));
  EXPECT_DOUBLE_EQ(game.potential_term(1), 0.5);
  EXPECT_DOUBLE_EQ(game.potential_term(2), 0.75);
  EXPECT_DOUBLE_EQ(game.potential_term(3), 1.75);
  EXPECT_DOUBLE_EQ(game.potential_term(4), 2.75);  // f(4) = values[min(4,3)-1] = 1.0
}

}  // namespace
}  // namespace platoon
