#include "model/road_tree.hpp"

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/depth_first_search.hpp>
#include <cmath>
#include <sstream>

#include "model/errors.hpp"

namespace platoon {
namespace {

using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::bidirectionalS, boost::no_property,
                                    boost::property<boost::edge_index_t, int>>;

std::string edge_path(const std::string& where, std::size_t k) { return where + ".edges[" + std::to_string(k) + "]"; }

/// Records discovery order and subtree intervals, which answer "is this edge on the way
/// to that node" in O(1) for every solver.
class IntervalVisitor : public boost::default_dfs_visitor {
 public:
  IntervalVisitor(std::vector<int>& enter, std::vector<int>& leave, int& clock)
      : enter_(enter), leave_(leave), clock_(clock) {}
  void discover_vertex(Graph::vertex_descriptor v, const Graph&) { enter_[v] = clock_++; }
  void finish_vertex(Graph::vertex_descriptor v, const Graph&) { leave_[v] = clock_; }

 private:
  std::vector<int>& enter_;
  std::vector<int>& leave_;
  int& clock_;
};

}  // namespace

RoadTree RoadTree::build(const std::string& origin, const std::vector<RoadSegment>& edges, const std::string& where) {
  RoadTree tree;
  auto intern = [&tree](const std::string& name) {
    auto [it, inserted] = tree.index_.try_emplace(name, static_cast<int>(tree.names_.size()));
    if (inserted) tree.names_.push_back(name);
    return it->second;
  };
  if (origin.empty()) throw InvalidInput(where + ".origin", "must be a non-empty node name");
  intern(origin);
  tree.segments_ = edges;
  tree.head_.resize(edges.size());
  std::vector<int>& tail = tree.tail_;
  tail.resize(edges.size());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const RoadSegment& seg = edges[k];
    if (seg.from.empty()) throw InvalidInput(edge_path(where, k) + ".from", "must be a non-empty node name");
    if (seg.to.empty()) throw InvalidInput(edge_path(where, k) + ".to", "must be a non-empty node name");
    if (!std::isfinite(seg.length) || seg.length <= 0.0) {
      std::ostringstream msg;
      msg << "length must be finite and > 0, got " << seg.length;
      throw InvalidInput(edge_path(where, k) + ".length", msg.str());
    }
    tail[k] = intern(seg.from);
    tree.head_[k] = intern(seg.to);
    if (tail[k] == tree.head_[k]) {
      throw InvalidInput(edge_path(where, k), "a loop from " + seg.from + " to itself");
    }
  }

  const int n = tree.node_count();
  Graph graph(n);
  tree.parent_edge_.assign(n, -1);
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const int to = tree.head_[k];
    if (to == tree.root()) {
      throw InvalidInput(edge_path(where, k), "an edge into the origin " + origin + " (the tree is rooted there)");
    }
    if (tree.parent_edge_[to] >= 0) {
      throw InvalidInput(edge_path(where, k), "node " + edges[k].to + " has a second parent (the first is edges[" +
                                                  std::to_string(tree.parent_edge_[to]) + "])");
    }
    tree.parent_edge_[to] = static_cast<int>(k);
    boost::add_edge(tail[k], to, static_cast<int>(k), graph);
  }

  tree.enter_.assign(n, -1);
  tree.leave_.assign(n, -1);
  int clock = 0;
  std::vector<boost::default_color_type> colors(n, boost::white_color);
  boost::depth_first_visit(graph, tree.root(), IntervalVisitor(tree.enter_, tree.leave_, clock),
                           boost::make_iterator_property_map(colors.begin(), boost::get(boost::vertex_index, graph)));
  for (int v = 0; v < n; ++v) {
    if (tree.enter_[v] < 0) {
      // Every node has one parent, so an unreachable node lies on a cycle.
      throw InvalidInput(
          edge_path(where, static_cast<std::size_t>(tree.parent_edge_[v])),
          "node " + tree.names_[v] + " is not reachable from the origin " + origin + " (its edges form a cycle)");
    }
  }

  // Parents precede children in discovery order, so one pass in that order fills depths.
  std::vector<int> order(n);
  for (int v = 0; v < n; ++v) order[tree.enter_[v]] = v;
  tree.depth_.assign(n, 0);
  tree.path_length_.assign(n, 0.0);
  tree.root_branch_.assign(n, -1);
  for (int v : order) {
    const int e = tree.parent_edge_[v];
    if (e < 0) continue;
    const int parent = tail[e];
    tree.depth_[v] = tree.depth_[parent] + 1;
    tree.path_length_[v] = tree.path_length_[parent] + tree.segments_[e].length;
    if (parent == tree.root()) {
      tree.root_branch_[v] = static_cast<int>(tree.root_edges_.size());
      tree.root_edges_.push_back(e);
    } else {
      tree.root_branch_[v] = tree.root_branch_[parent];
    }
  }
  return tree;
}

int RoadTree::find_node(const std::string& name) const {
  auto it = index_.find(name);
  return it == index_.end() ? -1 : it->second;
}

std::vector<int> RoadTree::path_to(int node) const {
  std::vector<int> edges(static_cast<std::size_t>(depth_[node]));
  for (int v = node, k = depth_[node] - 1; k >= 0; --k) {
    const int e = parent_edge_[v];
    edges[static_cast<std::size_t>(k)] = e;
    v = tail_[static_cast<std::size_t>(e)];
  }
  return edges;
}

}  // namespace platoon
