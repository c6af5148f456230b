#pragma once
/// The road network: a directed tree rooted at the common origin.

#include <string>
#include <unordered_map>
#include <vector>

namespace platoon {

/// One road segment as written in an instance file.
struct RoadSegment {
  std::string from;
  std::string to;
  double length = 0.0;  ///< metres, finite and > 0
};

/// A directed tree of road segments rooted at the origin. Edges keep the index they had
/// in the input list; since every node but the root has exactly one parent, an edge is
/// also identified by its head node.
class RoadTree {
 public:
  /// Builds and checks the tree. Throws InvalidInput naming `edges[k]` (relative to the
  /// caller's prefix `where`) when the list is not a tree rooted at `origin`.
  static RoadTree build(const std::string& origin, const std::vector<RoadSegment>& edges,
                        const std::string& where = "network");

  int node_count() const { return static_cast<int>(names_.size()); }
  int edge_count() const { return static_cast<int>(segments_.size()); }
  int root() const { return 0; }
  /// Node index of `name`, or -1 when the tree has no such node.
  int find_node(const std::string& name) const;
  const std::string& node_name(int node) const { return names_[node]; }
  const RoadSegment& segment(int edge) const { return segments_[edge]; }
  double length(int edge) const { return segments_[edge].length; }
  int head(int edge) const { return head_[edge]; }
  int tail(int edge) const { return tail_[edge]; }
  /// Edge into `node`; -1 for the root.
  int parent_edge(int node) const { return parent_edge_[node]; }
  /// Edges from the root to `node`, root side first (computed, O(depth)).
  std::vector<int> path_to(int node) const;
  int depth(int node) const { return depth_[node]; }
  double path_length(int node) const { return path_length_[node]; }
  /// Whether a vehicle bound for `destination` traverses `edge`.
  bool on_path(int edge, int destination) const {
    const int v = head_[edge];
    return enter_[v] <= enter_[destination] && enter_[destination] < leave_[v];
  }
  /// Edges leaving the root, in input order; `root_branch(node)` is the position, in that
  /// list, of the first edge on the way to `node` (-1 for the root).
  const std::vector<int>& root_edges() const { return root_edges_; }
  int root_branch(int node) const { return root_branch_[node]; }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, int> index_;
  std::vector<RoadSegment> segments_;
  std::vector<int> head_;
  std::vector<int> tail_;
  std::vector<int> parent_edge_;
  std::vector<int> depth_;
  std::vector<double> path_length_;
  std::vector<int> enter_;
  std::vector<int> leave_;
  std::vector<int> root_edges_;
  std::vector<int> root_branch_;
};

}  // namespace platoon
