// The network game's instance file: the example, the round trip, every refusal by its path,
// and no crash on any prefix of a file.
#include "model/network_instance.hpp"

#include <gtest/gtest.h>

#include "model/errors.hpp"
#include "solvers/network/network_dynamics.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

const std::string kCorridor = std::string(PLATOON_SOURCE_DIR) + "/instances/network/corridor.json";

TEST(NetworkInstance, TheCorridorReadsAsWrittenAndRoundTrips) {
  const NetworkInstance instance = load_network_instance(kCorridor);
  EXPECT_EQ(instance.name, "corridor");
  ASSERT_EQ(instance.network.node_count(), 5);
  EXPECT_TRUE(instance.network.is_hub(0));
  EXPECT_FALSE(instance.network.is_hub(3));
  ASSERT_EQ(instance.trucks.size(), 6u);
  // Truck 1's shortest route h1 h2 h3 x h4 (225 km) beats h1 h2 x h4 (245 km); truck 4 is
  // given the other one.
  EXPECT_EQ(instance.trucks[0].route, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(instance.trucks[3].route, (std::vector<int>{4, 3}));
  EXPECT_EQ(instance.trucks[3].max_wait, 0);
  EXPECT_EQ(instance.trucks[5].fleet, "F1");
  EXPECT_EQ(instance.waiting_cost, 0.005);
  const std::string text = network_instance_to_json(instance);
  const NetworkInstance again = parse_network_instance(text, "x");
  EXPECT_EQ(network_instance_to_json(again), text);
  // It is a game whose Algorithm 1 ends at an NE.
  const NetworkGame game(instance);
  const NetworkDynamics dynamics = network_sweep_dynamics(game);
  EXPECT_TRUE(dynamics.converged);
  EXPECT_TRUE(is_network_equilibrium(game, dynamics.profile));
}

/// The corridor with `from` replaced by `to` (once), parsed; the error's path, or "" when it parses.
std::string refusal(const std::string& from, const std::string& to) {
  std::string text = testing::slurp(kCorridor);
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  try {
    parse_network_instance(text, "x");
  } catch (const InvalidInput& e) {
    return e.path();
  }
  return "";
}

TEST(NetworkInstance, RefusesEachBadFieldByItsPath) {
  EXPECT_EQ(refusal("platoon-network/1", "platoon-instance/1"), "format");
  EXPECT_EQ(refusal("{\"id\": \"x\"}", "{\"id\": \"h1\"}"), "network.nodes[3].id");  // taken
  EXPECT_EQ(refusal("{\"id\": \"x\"}", "{\"id\": \"x\", \"hub\": 1}"), "network.nodes[3].hub");
  EXPECT_EQ(refusal("\"to\": \"h2\"", "\"to\": \"h9\""), "network.edges[0].to");
  EXPECT_EQ(refusal("\"length\": 60000", "\"length\": -1"), "network.edges[0].length");
  EXPECT_EQ(refusal("\"travel_time\": 2400", "\"travel_time\": 0"), "network.edges[0].travel_time");
  EXPECT_EQ(refusal("\"travel_time\": 2400", "\"travel_time\": 2400, \"speed\": 3"), "network.edges[0].speed");
  EXPECT_EQ(refusal("\"cost\": 0.005", "\"cost\": -1"), "waiting.cost");
  EXPECT_EQ(refusal("\"id\": \"2\"", "\"id\": \"1\""), "trucks[1].id");
  EXPECT_EQ(refusal("\"origin\": \"h1\", \"destination\": \"h4\"", "\"origin\": \"h4\", \"destination\": \"h4\""),
            "trucks[0].destination");
  EXPECT_EQ(refusal("\"origin\": \"h1\", \"destination\": \"h4\"", "\"origin\": \"h4\", \"destination\": \"h1\""),
            "trucks[0]");                                                                   // no route back
  EXPECT_EQ(refusal("[\"h2\", \"x\", \"h4\"]", "[\"h2\", \"h4\"]"), "trucks[3].route[1]");  // no edge h2 -> h4
  EXPECT_EQ(refusal("[\"h2\", \"x\", \"h4\"]", "[\"h2\", \"x\"]"), "trucks[3].route");
  EXPECT_EQ(refusal("\"window\": [-300, 300]", "\"window\": [100, 300]"), "trucks[0].window");
  EXPECT_EQ(refusal("\"max_wait\": 600", "\"max_wait\": -5"), "trucks[0].max_wait");
  EXPECT_EQ(refusal("\"preferred\": 0,", "\"preferred\": 0, \"color\": 1,"), "trucks[0].color");
  // A tie between two shortest routes must be broken by a route.
  EXPECT_EQ(refusal("\"length\": 140000", "\"length\": 120000"), "trucks[0]");
  EXPECT_EQ(refusal("\"kt\": 0.015", "\"kt\": 1e9"), "trucks[0]");  // beyond the exact range
  EXPECT_EQ(refusal("\"id\": \"1\"", "\"id\": \"1\""), "");         // the file itself parses
}

TEST(NetworkInstance, EveryPrefixOfTheFileIsRefusedCleanly) {
  // Cut anywhere before its closing brace the file is refused with InvalidInput (any other
  // exception fails the test); with the brace it parses.
  const std::string text = testing::slurp(kCorridor);
  const std::size_t end = text.rfind('}');
  for (std::size_t n = 0; n < text.size(); ++n) {
    bool refused = false;
    try {
      parse_network_instance(text.substr(0, n), "x");
    } catch (const InvalidInput&) {
      refused = true;
    }
    ASSERT_EQ(refused, n <= end) << n;
  }
}

}  // namespace
}  // namespace platoon
