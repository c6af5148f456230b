#include <gtest/gtest.h>

#include "model/errors.hpp"
#include "model/generator.hpp"
#include "model/road_tree.hpp"

namespace platoon {
namespace {

TEST(RoadTree, PaperNetworkPathsAndLengths) {
  const RoadTree tree = RoadTree::build("v1", paper_road_segments());
  EXPECT_EQ(tree.node_count(), 13);
  const int v13 = tree.find_node("v13");
  // v1-v2-v6-v8-v10-v13: 80000 + 80000 + 80000 + 20000 + 24000
  EXPECT_DOUBLE_EQ(tree.path_length(v13), 284000.0);
  EXPECT_EQ(tree.depth(v13), 5);
  const std::vector<int> path = tree.path_to(v13);
  ASSERT_EQ(path.size(), 5u);
  EXPECT_EQ(tree.segment(path.front()).from, "v1");
  EXPECT_EQ(tree.segment(path.back()).to, "v13");
  const int v5 = tree.find_node("v5");
  EXPECT_TRUE(tree.on_path(path[0], v5));   // v1-v2 is shared
  EXPECT_FALSE(tree.on_path(path[1], v5));  // v2-v6 is not
  EXPECT_EQ(tree.root_edges().size(), 1u);
}

void expect_rejected(const std::vector<RoadSegment>& edges, const std::string& path, const std::string& words) {
  try {
    RoadTree::build("a", edges);
    FAIL() << "accepted a bad tree";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.reason()).find(words), std::string::npos) << e.reason();
  }
}

TEST(RoadTree, RejectsWhatIsNotATreeRootedAtTheOrigin) {
  expect_rejected({{"a", "b", 1}, {"b", "c", 1}, {"a", "c", 1}}, "network.edges[2]", "second parent");
  expect_rejected({{"a", "b", 1}, {"c", "d", 1}, {"d", "c", 1}}, "network.edges[2]", "cycle");
  expect_rejected({{"a", "b", 1}, {"b", "a", 1}}, "network.edges[1]", "into the origin");
  expect_rejected({{"a", "b", 0}}, "network.edges[0].length", "> 0");
  expect_rejected({{"a", "b", -5}}, "network.edges[0].length", "> 0");
  expect_rejected({{"a", "b", 1}, {"b", "b", 1}}, "network.edges[1]", "loop");
  expect_rejected({{"a", "", 1}}, "network.edges[0].to", "non-empty");
}

TEST(RoadTree, DeepChainsDoNotRecurse) {
  std::vector<RoadSegment> chain;
  for (int k = 0; k < 200000; ++k) chain.push_back({"n" + std::to_string(k), "n" + std::to_string(k + 1), 1.0});
  const RoadTree tree = RoadTree::build("n0", chain);
  EXPECT_EQ(tree.depth(tree.find_node("n200000")), 200000);
}

}  // namespace
}  // namespace platoon
