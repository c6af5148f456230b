#include "model/mixed_profile.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>
#include <utility>

namespace platoon {
namespace {

/// A flat index (int, as MixedGame hands them out) as a vector subscript.
std::size_t slot_index(int k) { return static_cast<std::size_t>(k); }

/// The distribution of a count, times one more independent Bernoulli(q) member.
void add_member(std::vector<double>& d, double q) {
  d.push_back(0);
  for (std::size_t m = d.size() - 1; m > 0; --m) d[m] = (1 - q) * d[m] + q * d[m - 1];
  d[0] *= 1 - q;
}

/// The distribution `d` without one of its Bernoulli(q) members (d = out * [1 - q, q]).
/// Solved from the end whose divisor is the larger of q and 1 - q, so that each step
/// multiplies the error by at most 1: stable for any q.
void remove_member(const std::vector<double>& d, double q, std::vector<double>& out) {
  const std::size_t k = d.size() - 1;  // members left
  out.resize(k);
  if (k == 0) return;
  // Multiplications by the reciprocal: this loop is the mixed game's innermost.
  if (q <= 0.5) {
    const double inverse = 1 / (1 - q);
    out[0] = d[0] * inverse;
    for (std::size_t m = 1; m < k; ++m) out[m] = (d[m] - q * out[m - 1]) * inverse;
  } else {
    const double inverse = 1 / q;
    out[k - 1] = d[k] * inverse;
    for (std::size_t m = k - 1; m > 0; --m) out[m - 1] = (d[m] - (1 - q) * out[m]) * inverse;
  }
}

/// Ranks of `keys` (equal keys, equal ranks; 0..classes-1 in the keys' order).
template <class Key>
std::vector<int> ranks_of(const std::vector<Key>& keys, int& classes) {
  std::vector<std::size_t> order(keys.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<int> rank(keys.size());
  classes = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && keys[order[k - 1]] < keys[order[k]]) ++classes;
    rank[order[k]] = classes;
  }
  if (!keys.empty()) ++classes;
  return rank;
}

}  // namespace

namespace {
std::vector<int> every_vehicle(const Game& game) {
  std::vector<int> all(static_cast<std::size_t>(game.vehicle_count()));
  for (int i = 0; i < game.vehicle_count(); ++i) all[static_cast<std::size_t>(i)] = i;
  return all;
}
}  // namespace

MixedGame::MixedGame(const Game& game) : MixedGame(game, every_vehicle(game)) {}

MixedGame::MixedGame(const Game& game, std::vector<int> vehicles) : game_(&game), vehicles_(std::move(vehicles)) {
  const int n = players();
  offset_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    offset_[static_cast<std::size_t>(i)] = size_;
    size_ += action_count(i);
    for (int s = first_slot(i); s <= last_slot(i); ++s) deviation_.push_back(game.deviation(vehicle(i), s));
  }
  // saving(m + 1) - saving(m) as a table for the hot loops (saving(m) is one already).
  saving_step_.assign(static_cast<std::size_t>(n) + 2, 0.0);
  for (int m = 1; m < n; ++m) {
    saving_step_[static_cast<std::size_t>(m)] = game.saving(m + 1) - game.saving(m);
  }
  // One cell per (edge, slot) that some player may take, with its members in order.
  std::unordered_map<long long, int> cell_of;
  const long long slots = game.slot_count();
  for (int i = 0; i < n; ++i) {
    const auto path = game.path(vehicle(i));
    const auto lengths = game.path_lengths(vehicle(i));
    for (int s = first_slot(i); s <= last_slot(i); ++s) {
      for (std::size_t k = 0; k < path.size(); ++k) {
        const long long key = static_cast<long long>(path[k]) * slots + s;
        auto [it, fresh] = cell_of.emplace(key, static_cast<int>(cells_.size()));
        if (fresh) cells_.push_back({s, lengths[k], {}, {}, {}});
        cells_[static_cast<std::size_t>(it->second)].members.push_back(i);
      }
    }
  }
  // Edges whose users at a slot are the same players (on a tree, a run of edges that no
  // one at that slot leaves between) give the same count: one cell with their lengths
  // summed, which on the paper's network halves the cells the hot loops visit.
  std::map<std::pair<int, std::vector<int>>, std::size_t> same_users;
  std::vector<Cell> merged;
  for (Cell& cell : cells_) {
    auto [it, fresh] = same_users.emplace(std::make_pair(cell.slot, cell.members), merged.size());
    if (fresh) {
      merged.push_back(std::move(cell));
    } else {
      merged[it->second].length += cell.length;
    }
  }
  cells_ = std::move(merged);
  // The pairs that meet in some cell, each once however many edges they share.
  std::unordered_map<long long, int> pair_of;
  for (Cell& cell : cells_) {
    for (int i : cell.members) cell.flat.push_back(index(i, cell.slot));
    const std::size_t k = cell.members.size();
    cell.pairs.reserve(k * (k - 1) / 2);
    for (std::size_t a = 0; a < k; ++a) {
      for (std::size_t b = a + 1; b < k; ++b) {
        const int first = index(cell.members[a], cell.slot), second = index(cell.members[b], cell.slot);
        const long long key = static_cast<long long>(first) * size_ + second;
        auto [it, fresh] = pair_of.emplace(key, static_cast<int>(pairs_.size()));
        if (fresh) pairs_.push_back({first, second});
        cell.pairs.push_back(it->second);
      }
    }
  }
}

std::vector<double> MixedGame::uniform() const {
  std::vector<double> p(static_cast<std::size_t>(size_));
  for (int i = 0; i < players(); ++i) {
    const int k = action_count(i);
    for (int a = 0; a < k; ++a) p[slot_index(offset(i) + a)] = 1.0 / k;
  }
  return p;
}

std::vector<double> MixedGame::pure(const Profile& profile) const {
  std::vector<double> p(static_cast<std::size_t>(size_), 0.0);
  for (int i = 0; i < players(); ++i) p[static_cast<std::size_t>(index(i, profile[vehicle(i)]))] = 1;
  return p;
}

void MixedGame::expected_utilities(const std::vector<double>& p, std::vector<double>& utilities,
                                   std::vector<double>* slopes) const {
  utilities.assign(static_cast<std::size_t>(size_), 0.0);
  if (slopes != nullptr) slopes->assign(pairs_.size(), 0.0);
  const Game& g = *game_;
  std::vector<double> all, without_two, weight, row;
  for (const Cell& cell : cells_) {
    const std::size_t k = cell.members.size();
    all.assign(1, 1.0);
    for (int k : cell.flat) add_member(all, p[static_cast<std::size_t>(k)]);
    weight.resize(k);
    for (std::size_t a = 0; a < k; ++a) {
      const auto flat = static_cast<std::size_t>(cell.flat[a]);
      remove_member(all, p[flat], row);  // the count of the others, without a (0..k-1)
      // a's saving per metre on this edge: f(1 + the others there).
      double value = 0, step = 0;
      // The last term of `step` (all k there) is the one the partial fractions cancel: left out.
      for (std::size_t m = 0; m + 1 < k; ++m) {
        value += row[m] * g.saving(static_cast<int>(m) + 1);
        step += row[m] * saving_step_[m + 1];
      }
      value += row[k - 1] * g.saving(static_cast<int>(k));
      utilities[flat] += cell.length * value;
      weight[a] = step;
    }
    if (slopes == nullptr) continue;
    // The slope of pair (a, b) is E[f(2 + X) - f(1 + X)], X the count without both. Since
    // the count without a is (without both) * [1 - p_b, p_b], the partial fractions of
    // 1 / ((1 - p_a + p_a z)(1 - p_b + p_b z)) give it from the two single removals:
    // (p_a w_a - p_b w_b) / (p_a - p_b), O(1) per pair. Where p_a and p_b are close that
    // difference cancels, and the pair is removed directly instead (O(k)).
    std::size_t next = 0;
    for (std::size_t a = 0; a < k; ++a) {
      const double pa = p[static_cast<std::size_t>(cell.flat[a])];
      for (std::size_t b = a + 1; b < k; ++b) {
        const double pb = p[static_cast<std::size_t>(cell.flat[b])];
        double slope = 0;
        if (std::abs(pa - pb) > 1e-3 * std::max(pa, pb)) {
          slope = (pa * weight[a] - pb * weight[b]) / (pa - pb);
        } else {
          remove_member(all, pa, row);
          remove_member(row, pb, without_two);
          for (std::size_t m = 0; m < without_two.size(); ++m) slope += without_two[m] * saving_step_[m + 1];
        }
        (*slopes)[static_cast<std::size_t>(cell.pairs[next++])] += cell.length * slope;
      }
    }
  }
  for (std::size_t k = 0; k < deviation_.size(); ++k) utilities[k] -= deviation_[k];
}

bool MixedGame::without_symmetry() const {
  // What the payoffs themselves show, so that a permutation that keeps them keeps this:
  // a (player, slot) alone earns a = f(1) d(path) - beta; with one other there it earns
  // (f(2) - f(1)) times the length of their shared edges more. Where f(2) = f(1) but
  // larger platoons differ, that pairwise length is not shown: nothing is proven.
  const Game& g = *game_;
  bool interacting = false;
  for (int m = 2; m <= players(); ++m) interacting = interacting || g.saving(m) != g.saving(1);
  if (interacting && g.saving(2) == g.saving(1)) return false;
  const auto n = static_cast<std::size_t>(size_);
  const RoadTree& tree = g.network();
  const auto shared_length = [&](int a, int b) {
    while (tree.depth(a) > tree.depth(b)) a = tree.tail(tree.parent_edge(a));
    while (tree.depth(b) > tree.depth(a)) b = tree.tail(tree.parent_edge(b));
    while (a != b) {
      a = tree.tail(tree.parent_edge(a));
      b = tree.tail(tree.parent_edge(b));
    }
    return tree.path_length(a);
  };
  std::vector<int> owner(n);
  std::vector<double> alone(n);
  for (int i = 0; i < players(); ++i) {
    for (int a = 0; a < action_count(i); ++a) {
      const std::size_t k = slot_index(offset(i) + a);
      owner[k] = i;
      alone[k] = g.saving(1) * g.path_length(vehicle(i)) - deviation_[k];
    }
  }
  // The pairs that meet, each with its shared length's rank, from both ends.
  std::vector<double> lengths;
  if (interacting) {
    for (const SlotPair& pair : pairs_) {
      lengths.push_back(shared_length(g.vehicle(vehicle(owner[slot_index(pair.first)])).destination,
                                      g.vehicle(vehicle(owner[slot_index(pair.second)])).destination));
    }
  }
  int length_classes = 0;
  const std::vector<int> length_rank = ranks_of(lengths, length_classes);
  std::vector<std::vector<std::pair<int, int>>> met(n);  // (length rank, the other)
  for (std::size_t q = 0; q < lengths.size(); ++q) {
    met[slot_index(pairs_[q].first)].emplace_back(length_rank[q], pairs_[q].second);
    met[slot_index(pairs_[q].second)].emplace_back(length_rank[q], pairs_[q].first);
  }
  // Colour refinement: each round a (player, slot) adds to its colour its player's
  // colours and the colours of those it meets, with the lengths.
  int classes = 0;
  std::vector<int> colour = ranks_of(alone, classes);
  std::vector<std::vector<int>> keys;
  for (;;) {
    keys.assign(static_cast<std::size_t>(players()), {});
    for (int i = 0; i < players(); ++i) {
      auto& key = keys[static_cast<std::size_t>(i)];
      for (int a = 0; a < action_count(i); ++a) key.push_back(colour[slot_index(offset(i) + a)]);
      std::sort(key.begin(), key.end());
    }
    int player_classes = 0;
    const std::vector<int> player_colour = ranks_of(keys, player_classes);
    keys.assign(n, {});
    for (std::size_t k = 0; k < n; ++k) {
      auto& key = keys[k];
      key.push_back(colour[k]);
      key.push_back(player_colour[slot_index(owner[k])]);
      std::vector<std::pair<int, int>> others;
      for (const auto& [length, other] : met[k]) others.emplace_back(length, colour[slot_index(other)]);
      std::sort(others.begin(), others.end());
      for (const auto& [length, other] : others) {
        key.push_back(length);
        key.push_back(other);
      }
    }
    int refined = 0;
    colour = ranks_of(keys, refined);
    // The old colour leads the key, so classes only split; no split, none later either.
    if (refined == classes) break;
    classes = refined;
  }
  return static_cast<std::size_t>(classes) == n;
}

MixedFigures MixedGame::expected_figures(const std::vector<double>& p) const {
  const Game& g = *game_;
  MixedFigures out;
  std::vector<double> all;
  for (const Cell& cell : cells_) {
    all.assign(1, 1.0);
    for (int k : cell.flat) add_member(all, p[static_cast<std::size_t>(k)]);
    double fuel = 0, potential = 0;
    for (std::size_t m = 1; m < all.size(); ++m) {
      fuel += all[m] * g.welfare_term(static_cast<int>(m));
      potential += all[m] * g.potential_term(static_cast<int>(m));
    }
    out.fuel_saving += cell.length * fuel;
    out.potential += cell.length * potential;
  }
  for (std::size_t k = 0; k < deviation_.size(); ++k) out.deviation_cost += p[k] * deviation_[k];
  out.welfare = out.fuel_saving - out.deviation_cost;
  out.potential -= out.deviation_cost;
  return out;
}

}  // namespace platoon
