// The incremental state against evaluation from scratch and the plain best response.
#include <gtest/gtest.h>

#include "model/errors.hpp"
#include "model/game_state.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

class GameStateStorage : public ::testing::TestWithParam<Storage> {};

TEST_P(GameStateStorage, ValuesAndBestResponsesMatchThePlainReference) {
  Rng rng(99);
  int moved = 0;
  for (int g = 0; g < 400; ++g) {
    const Game game(testing::random_small_instance(rng, 8, 8));
    Profile s = testing::decode_profile(
        game, static_cast<long long>(rng.below(static_cast<std::uint64_t>(testing::profile_count(game)))));
    GameState state(game, s, GetParam());
    for (int step = 0; step < 20; ++step) {
      const Evaluation ev = evaluate(game, state.profile());
      for (int i = 0; i < game.vehicle_count(); ++i) {
        ASSERT_NEAR(state.utility(i), ev.utilities[static_cast<std::size_t>(i)], 1e-9);
        for (Objective obj : {Objective::utility, Objective::welfare}) {
          for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
            ASSERT_NEAR(state.value(i, t, obj), plain_value(game, state.profile(), i, t, obj), 1e-9);
          }
          const BestResponse fast = state.best_response(i, obj);
          const Improvement plain = plain_best_response(game, state.profile(), i, obj);
          ASSERT_EQ(fast.slot, plain.slot) << "game " << g << " vehicle " << i;
        }
      }
      // Move a random vehicle somewhere and check that counts follow.
      const int i = static_cast<int>(rng.below(static_cast<std::uint64_t>(game.vehicle_count())));
      const int t = game.first_slot(i) + static_cast<int>(rng.below(static_cast<std::uint64_t>(game.action_count(i))));
      moved += t != state.slot_of(i);
      state.move(i, t);
      for (int e = 0; e < game.network().edge_count(); ++e) {
        for (int slot = 0; slot < game.slot_count(); ++slot) {
          int n = 0;
          for (int j = 0; j < game.vehicle_count(); ++j) {
            n += state.slot_of(j) == slot && game.network().on_path(e, game.vehicle(j).destination);
          }
          ASSERT_EQ(state.count(slot, e), n);
        }
      }
    }
  }
  // The random moves must have changed the profile often (2,793 of the 8,000 did when this
  // was written), or the count checks saw little.
  EXPECT_GT(moved, 2000);
}

INSTANTIATE_TEST_SUITE_P(BothPaths, GameStateStorage, ::testing::Values(Storage::dense, Storage::sparse));

TEST(GameState, RejectsAProfileOutsideTheActionSets) {
  Rng rng(3);
  const Game game(testing::random_small_instance(rng));
  Profile s = game.preferred_profile();
  s[0] = game.last_slot(0) + 1;
  try {
    GameState state(game, s);
    ADD_FAILURE() << "a slot outside the window was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.path(), "departures." + game.vehicle(0).id);
    EXPECT_NE(e.reason().find("is not an action of this vehicle"), std::string::npos) << e.reason();
  }
}

TEST(GameState, ImprovementsAreEmptyExactlyAtEquilibria) {
  Rng rng(11);
  for (int g = 0; g < 200; ++g) {
    const Game game(testing::random_small_instance(rng, 5, 5));
    for (long long code = 0; code < testing::profile_count(game) && code < 64; ++code) {
      const Profile s = testing::decode_profile(game, code);
      const Evaluation ev = evaluate(game, s);
      bool is_ne = true;
      for (int i = 0; i < game.vehicle_count() && is_ne; ++i) {
        for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
          if (plain_value(game, s, i, t, Objective::utility) > ev.utilities[static_cast<std::size_t>(i)] + kTolerance)
            is_ne = false;
        }
      }
      EXPECT_EQ(improvements(game, s).empty(), is_ne);
    }
  }
}

}  // namespace
}  // namespace platoon
