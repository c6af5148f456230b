#pragma once
/// A road network of general topology (a directed graph, Boost.Graph), some of whose nodes
/// are hubs where trucks may wait: the network game's roads (docs/explanation/network-game.md).

#include <boost/graph/adjacency_list.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace platoon {

/// One directed road segment.
struct NetworkEdge {
  int from = -1, to = -1;
  double length = 0;       ///< metres, finite and > 0
  double travel_time = 0;  ///< seconds, finite and > 0
};

class RoadNetwork {
 public:
  /// Adds a node; throws InvalidInput at `where` when the name is empty or taken.
  int add_node(const std::string& name, bool hub, const std::string& where = "network.nodes");
  /// Adds an edge between existing nodes; throws InvalidInput at `where` when a node is
  /// unknown, the edge is a loop, or its length or travel time is not finite and positive.
  int add_edge(const std::string& from, const std::string& to, double length, double travel_time,
               const std::string& where = "network.edges");

  int node_count() const { return static_cast<int>(names_.size()); }
  int edge_count() const { return static_cast<int>(edges_.size()); }
  std::optional<int> find_node(const std::string& name) const;
  const std::string& node_name(int node) const { return names_[static_cast<std::size_t>(node)]; }
  bool is_hub(int node) const { return hubs_[static_cast<std::size_t>(node)]; }
  const NetworkEdge& edge(int e) const { return edges_[static_cast<std::size_t>(e)]; }

  /// The edges of the route through `nodes` in order; between two consecutive nodes the
  /// shortest edge (the first in the list of those as short). Throws InvalidInput at
  /// `where` when two consecutive nodes have no edge or a node repeats.
  std::vector<int> route_through(const std::vector<int>& nodes, const std::string& where) const;
  /// The edges of the shortest route by length from `from` to `to` (Dijkstra). Throws
  /// InvalidInput at `where` when there is none, or when two routes tie within 1e-9 m:
  /// the route is then to be given, so that no tie-break decides the game.
  std::vector<int> shortest_route(int from, int to, const std::string& where) const;

 private:
  struct Arc {
    int index;      ///< into edges_
    double length;  ///< Dijkstra's weight
  };
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS, boost::no_property, Arc>;
  Graph graph_;
  std::vector<std::string> names_;
  std::vector<bool> hubs_;
  std::unordered_map<std::string, int> index_;
  std::vector<NetworkEdge> edges_;
};

}  // namespace platoon
