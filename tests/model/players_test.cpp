// Who decides which vehicles: one player each by default, fleets from the instance.
#include <gtest/gtest.h>

#include "model/players.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

Game fleet_game() {
  return testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"o","edges":[{"from":"o","to":"a","length":1000}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"1","destination":"a","preferred":0,"window":[0,10],"fleet":"red"},
                {"id":"2","destination":"a","preferred":5,"window":[0,10]},
                {"id":"red","destination":"a","preferred":7,"window":[0,10]},
                {"id":"4","destination":"a","preferred":9,"window":[0,10],"fleet":"red"},
                {"id":"5","destination":"a","preferred":1,"window":[0,10],"fleet":"blue"}]})");
}

TEST(Players, OnePerVehicleIsTheIdentity) {
  const Game game = fleet_game();
  const Players p = Players::one_per_vehicle(game);
  ASSERT_EQ(p.count(), 5);
  EXPECT_TRUE(p.one_vehicle_each());
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(p.player_of(i), i);
    EXPECT_EQ(p.members(i), std::vector<int>{i});
    EXPECT_EQ(p.name(i), game.vehicle(i).id);
  }
}

TEST(Players, FleetsGroupByOwnerInOrderOfTheirFirstVehicle) {
  const Game game = fleet_game();
  const Players p = Players::by_fleet(game);
  ASSERT_EQ(p.count(), 4);
  EXPECT_FALSE(p.one_vehicle_each());
  EXPECT_EQ(p.name(0), "red");
  EXPECT_EQ(p.members(0), (std::vector<int>{0, 3}));
  // A vehicle without a fleet is its own player, even when its id equals a fleet's name.
  EXPECT_EQ(p.members(1), std::vector<int>{1});
  EXPECT_EQ(p.members(2), std::vector<int>{2});
  EXPECT_EQ(p.name(2), "red");
  EXPECT_EQ(p.name(3), "blue");
  for (int q = 0; q < p.count(); ++q) {
    for (int i : p.members(q)) EXPECT_EQ(p.player_of(i), q);
  }
}

}  // namespace
}  // namespace platoon
