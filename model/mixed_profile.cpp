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
  // A vehicle's logit choice sees only the differences between its slots' payoffs, and in
  // an exact potential game the permutations (of vehicles, and of each one's slots) that
  // keep every such difference are those that keep Phi. Payoffs themselves can differ
  // where the differences agree (a function of the others' play added), so the refinement
  // reads Phi's decomposition over the uniform mix, which any such permutation keeps: its
  // main effects, Phi_i(a) = u_i(a) - the mean over i's slots, and its pair interactions,
  // C_ij(a, b) = the slope d^2 E[Phi] / dp_i(a) dp_j(b) (nonzero only at one slot where
  // they share an edge) centred over both vehicles' slots. Rounded values are grouped
  // where they lie within 1e-9 of the largest payoff or value. Vehicles of one slot have
  // nothing to choose and need not be told apart.
  const auto n = slot_index(size_);
  std::vector<double> u, slopes;
  expected_utilities(uniform(), u, &slopes);
  std::vector<int> owner(n);
  for (int i = 0; i < players(); ++i) {
    for (int a = 0; a < action_count(i); ++a) owner[slot_index(offset(i) + a)] = i;
  }
  // Every value to be grouped: the main effects first, then each met pair's C, row by row.
  std::vector<double> values(n);
  for (int i = 0; i < players(); ++i) {
    double mean = 0;
    for (int a = 0; a < action_count(i); ++a) mean += u[slot_index(offset(i) + a)];
    mean /= action_count(i);
    for (int a = 0; a < action_count(i); ++a) values[slot_index(offset(i) + a)] = u[slot_index(offset(i) + a)] - mean;
  }
  // The met pairs of vehicles (i < j), each with its slopes by slot.
  std::map<std::pair<int, int>, std::vector<std::pair<int, double>>> met_at;
  for (std::size_t q = 0; q < pairs_.size(); ++q) {
    const int i = owner[slot_index(pairs_[q].first)], j = owner[slot_index(pairs_[q].second)];
    met_at[{i, j}].emplace_back(pairs_[q].first - offset(i) + first_slot(i), slopes[q]);
  }
  struct Met {
    int i, j;
    std::size_t at;  ///< C_ij(a, b) is values[at + a * |S_j| + b] (a, b positions in the windows)
  };
  std::vector<Met> mets;
  for (const auto& [players_met, slots] : met_at) {
    const auto [i, j] = players_met;
    const auto si = slot_index(action_count(i)), sj = slot_index(action_count(j));
    std::vector<double> d_i(si, 0.0), d_j(sj, 0.0);  // the slope at each shared slot
    double total = 0;
    for (const auto& [slot, slope] : slots) {
      d_i[slot_index(slot - first_slot(i))] += slope;
      d_j[slot_index(slot - first_slot(j))] += slope;
      total += slope;
    }
    mets.push_back({i, j, values.size()});
    const double mean = total / static_cast<double>(si * sj);
    for (std::size_t a = 0; a < si; ++a) {
      for (std::size_t b = 0; b < sj; ++b) {
        const bool same = first_slot(i) + static_cast<int>(a) == first_slot(j) + static_cast<int>(b);
        values.push_back((same ? d_i[a] : 0.0) - d_i[a] / static_cast<double>(sj) - d_j[b] / static_cast<double>(si) +
                         mean);
      }
    }
  }
  // Groups: sorted, a new one wherever the gap exceeds the tolerance (values within it
  // always share a group, so a permutation that keeps Phi keeps the groups). The last
  // value is a zero: a pair whose C lies in its group interacts through Phi no more than
  // two vehicles that never meet (an interaction with a vehicle of one slot, say, is a
  // main effect), and is no link.
  values.push_back(0.0);
  double largest = 0;  // of the payoffs too: centred values may all be rounding
  for (double v : u) largest = std::max(largest, std::abs(v));
  for (double v : values) largest = std::max(largest, std::abs(v));
  const double tolerance = 1e-9 * std::max(largest, 1e-300);
  std::vector<std::size_t> order(values.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<int> group(values.size());
  int groups = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && values[order[k]] - values[order[k - 1]] > tolerance) ++groups;
    group[order[k]] = groups;
  }
  // Per (vehicle, slot), its met pairs: (the other, the first C entry, stride to the next
  // of the other's slots, stride between this vehicle's slots).
  struct Link {
    int other;
    std::size_t first, along, across;
  };
  std::vector<std::vector<Link>> links(static_cast<std::size_t>(players()));
  const int zero = group.back();
  for (const Met& m : mets) {
    const auto sj = slot_index(action_count(m.j));
    const auto entries = slot_index(action_count(m.i)) * sj;
    bool linked = false;
    for (std::size_t e = 0; e < entries && !linked; ++e) linked = group[m.at + e] != zero;
    if (!linked) continue;
    links[slot_index(m.i)].push_back({m.j, m.at, 1, sj});
    links[slot_index(m.j)].push_back({m.i, m.at, sj, 1});
  }
  // Colour refinement: each round a (vehicle, slot) adds to its colour its vehicle's
  // colour and, for each vehicle it meets, that one's colour with the multiset of
  // (C group, colour) over the other's slots.
  std::vector<std::vector<int>> keys(n);
  for (std::size_t k = 0; k < n; ++k) keys[k] = {action_count(owner[k]), group[k]};
  int classes = 0;
  std::vector<int> colour = ranks_of(keys, classes);
  for (;;) {
    keys.assign(static_cast<std::size_t>(players()), {});
    for (int i = 0; i < players(); ++i) {
      auto& key = keys[slot_index(i)];
      for (int a = 0; a < action_count(i); ++a) key.push_back(colour[slot_index(offset(i) + a)]);
      std::sort(key.begin(), key.end());
    }
    int player_classes = 0;
    const std::vector<int> player_colour = ranks_of(keys, player_classes);
    keys.assign(n, {});
    for (std::size_t k = 0; k < n; ++k) {
      const int i = owner[k];
      const auto a = k - slot_index(offset(i));
      std::vector<std::vector<int>> blocks;
      for (const Link& link : links[slot_index(i)]) {
        std::vector<std::pair<int, int>> row;
        row.reserve(slot_index(action_count(link.other)));
        for (int b = 0; b < action_count(link.other); ++b) {
          row.emplace_back(group[link.first + a * link.across + slot_index(b) * link.along],
                           colour[slot_index(offset(link.other) + b)]);
        }
        std::sort(row.begin(), row.end());
        std::vector<int> block{action_count(link.other), player_colour[slot_index(link.other)]};
        for (const auto& [g, c] : row) {
          block.push_back(g);
          block.push_back(c);
        }
        blocks.push_back(std::move(block));
      }
      std::sort(blocks.begin(), blocks.end());
      auto& key = keys[k];
      key.push_back(colour[k]);
      key.push_back(player_colour[slot_index(i)]);
      for (const auto& block : blocks) key.insert(key.end(), block.begin(), block.end());
    }
    int refined = 0;
    colour = ranks_of(keys, refined);
    // The old colour leads the key, so classes only split; no split, none later either.
    if (refined == classes) break;
    classes = refined;
  }
  // Told apart: every (vehicle, slot) of a vehicle with a choice has a colour of its own.
  std::vector<int> members(static_cast<std::size_t>(classes), 0);
  for (std::size_t k = 0; k < n; ++k) ++members[slot_index(colour[k])];
  for (std::size_t k = 0; k < n; ++k) {
    if (action_count(owner[k]) > 1 && members[slot_index(colour[k])] > 1) return false;
  }
  return true;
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
