#include "model/road_network.hpp"

#include <algorithm>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <cmath>
#include <limits>

#include "model/errors.hpp"

namespace platoon {

int RoadNetwork::add_node(const std::string& name, bool hub, const std::string& where) {
  if (name.empty()) throw InvalidInput(where, "a node needs a non-empty name");
  if (index_.count(name) != 0) throw InvalidInput(where, "node \"" + name + "\" appears twice");
  const int node = static_cast<int>(boost::add_vertex(graph_));
  names_.push_back(name);
  hubs_.push_back(hub);
  index_.emplace(name, node);
  return node;
}

int RoadNetwork::add_edge(const std::string& from, const std::string& to, double length, double travel_time,
                          const std::string& where) {
  const std::optional<int> a = find_node(from);
  const std::optional<int> b = find_node(to);
  if (!a) throw InvalidInput(where + ".from", "no node \"" + from + "\"");
  if (!b) throw InvalidInput(where + ".to", "no node \"" + to + "\"");
  if (*a == *b) throw InvalidInput(where, "an edge from \"" + from + "\" to itself");
  if (!std::isfinite(length) || length <= 0) throw InvalidInput(where + ".length", "must be finite and > 0");
  if (!std::isfinite(travel_time) || travel_time <= 0)
    throw InvalidInput(where + ".travel_time", "must be finite and > 0");
  const int e = static_cast<int>(edges_.size());
  edges_.push_back({*a, *b, length, travel_time});
  boost::add_edge(static_cast<std::size_t>(*a), static_cast<std::size_t>(*b), Arc{e, length}, graph_);
  return e;
}

std::optional<int> RoadNetwork::find_node(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

std::vector<int> RoadNetwork::route_through(const std::vector<int>& nodes, const std::string& where) const {
  if (nodes.size() < 2) throw InvalidInput(where, "a route needs at least two nodes");
  std::vector<bool> seen(names_.size(), false);
  std::vector<int> route;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (seen[static_cast<std::size_t>(nodes[k])])
      throw InvalidInput(where + "[" + std::to_string(k) + "]", "node \"" + node_name(nodes[k]) + "\" repeats");
    seen[static_cast<std::size_t>(nodes[k])] = true;
    if (k == 0) continue;
    int best = -1;
    for (const auto arc :
         boost::make_iterator_range(boost::out_edges(static_cast<std::size_t>(nodes[k - 1]), graph_))) {
      if (static_cast<int>(boost::target(arc, graph_)) != nodes[k]) continue;
      const int e = graph_[arc].index;
      if (best < 0 || edges_[static_cast<std::size_t>(e)].length < edges_[static_cast<std::size_t>(best)].length ||
          (edges_[static_cast<std::size_t>(e)].length == edges_[static_cast<std::size_t>(best)].length && e < best)) {
        best = e;
      }
    }
    if (best < 0) {
      throw InvalidInput(where + "[" + std::to_string(k) + "]",
                         "no edge from \"" + node_name(nodes[k - 1]) + "\" to \"" + node_name(nodes[k]) + "\"");
    }
    route.push_back(best);
  }
  return route;
}

std::vector<int> RoadNetwork::shortest_route(int from, int to, const std::string& where) const {
  if (from == to) throw InvalidInput(where, "origin and destination are the same node");
  std::vector<double> distance(names_.size(), std::numeric_limits<double>::infinity());
  boost::dijkstra_shortest_paths(
      graph_, static_cast<std::size_t>(from),
      boost::weight_map(boost::get(&Arc::length, graph_))
          .distance_map(boost::make_iterator_property_map(distance.begin(), boost::get(boost::vertex_index, graph_)))
          .distance_inf(std::numeric_limits<double>::infinity()));
  if (!std::isfinite(distance[static_cast<std::size_t>(to)]))
    throw InvalidInput(where, "no route from \"" + node_name(from) + "\" to \"" + node_name(to) + "\"");
  // Back from `to` over the edges that keep the distance: one at each node, or two routes
  // tie (they part before some node and meet again there).
  std::vector<int> route;
  for (int at = to; at != from;) {
    int into = -1;
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const NetworkEdge& edge = edges_[e];
      if (edge.to != at || !std::isfinite(distance[static_cast<std::size_t>(edge.from)])) continue;
      const double via = distance[static_cast<std::size_t>(edge.from)] + edge.length;
      if (std::abs(via - distance[static_cast<std::size_t>(at)]) >
          1e-9 * std::max(1.0, distance[static_cast<std::size_t>(at)]))
        continue;
      if (into >= 0) {
        throw InvalidInput(where, "two shortest routes from \"" + node_name(from) + "\" to \"" + node_name(to) +
                                      "\" (through \"" + node_name(edges_[static_cast<std::size_t>(into)].from) +
                                      "\" and \"" + node_name(edge.from) + "\"): give the route");
      }
      into = static_cast<int>(e);
    }
    if (into < 0 || route.size() >= edges_.size()) throw InvalidInput(where, "no shortest route found");  // not reached
    route.push_back(into);
    at = edges_[static_cast<std::size_t>(into)].from;
  }
  std::reverse(route.begin(), route.end());
  return route;
}

}  // namespace platoon
