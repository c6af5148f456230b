#include "solvers/fleet/fleet_response.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <unordered_map>

#include "solvers/exact/state_table.hpp"

namespace platoon {
namespace {

/// The best way to reach one set of trucks still waiting after a slot.
struct Reached {
  double value;
  std::uint64_t previous;
  std::uint64_t chosen;
};

/// A truck's slots in the program, as indices from the fleet's first slot (inclusive).
struct Range {
  int first, last;
};

/// The fleet's problem with the others fixed. Slot t's group G is worth
/// sum_e m_G(e) f(m_G(e) + o(e, t)) d(e) - sum_{i in G} beta_i(t), o the others' count
/// there; a truck joining m of its fleet-mates on e adds (m+1) f(m+1+o) - m f(m+o) per
/// metre, so a group's worth is the sum of what its trucks add, in any order.
class FleetProgram {
 public:
  FleetProgram(const Game& game, const GameState& state, const std::vector<int>& members)
      : game_(game), members_(members), k_(static_cast<int>(members.size())) {
    first_ = game.first_slot(members.front());
    int last = game.last_slot(members.front());
    for (int i : members) {
      first_ = std::min(first_, game.first_slot(i));
      last = std::max(last, game.last_slot(i));
    }
    span_ = last - first_ + 1;
    std::unordered_map<int, int> local;
    paths_.resize(members.size());
    lengths_.resize(members.size());
    for (std::size_t j = 0; j < members.size(); ++j) {
      const auto path = game.path(members[j]);
      const auto lengths = game.path_lengths(members[j]);
      for (std::size_t q = 0; q < path.size(); ++q) {
        auto [it, fresh] = local.try_emplace(path[q], static_cast<int>(global_edge_.size()));
        if (fresh) {
          global_edge_.push_back(path[q]);
          users_.push_back(0);
        }
        paths_[j].push_back(it->second);
        lengths_[j].push_back(lengths[q]);
        ++users_[static_cast<std::size_t>(it->second)];
      }
    }
    edges_ = static_cast<int>(global_edge_.size());
    // The others' counts: the state's minus the fleet's own trucks where they stand now.
    others_.assign(static_cast<std::size_t>(span_) * static_cast<std::size_t>(edges_), 0);
    for (int t = 0; t < span_; ++t) {
      for (int e = 0; e < edges_; ++e) others_[cell(t, e)] = state.count(first_ + t, global_edge_[static_cast<std::size_t>(e)]);
    }
    for (std::size_t j = 0; j < members.size(); ++j) {
      const int t = state.slot_of(members[j]) - first_;
      for (int e : paths_[j]) --others_[cell(t, e)];
    }
    counts_.assign(static_cast<std::size_t>(edges_), 0);
    prepare_bounds();
  }

  int first_slot() const { return first_; }
  Range window(int j) const {
    return {game_.first_slot(members_[static_cast<std::size_t>(j)]) - first_,
            game_.last_slot(members_[static_cast<std::size_t>(j)]) - first_};
  }

  /// The fleet's utility when member j leaves at slot index slots[j].
  double value_of(const std::vector<int>& slots) {
    std::vector<int> order(slots.size());
    for (std::size_t j = 0; j < order.size(); ++j) order[j] = static_cast<int>(j);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return slots[static_cast<std::size_t>(a)] < slots[static_cast<std::size_t>(b)]; });
    double total = 0;
    for (std::size_t begin = 0; begin < order.size();) {
      std::size_t end = begin;
      const int t = slots[static_cast<std::size_t>(order[begin])];
      while (end < order.size() && slots[static_cast<std::size_t>(order[end])] == t) total += join(order[end++], t);
      for (std::size_t q = begin; q < end; ++q) leave(order[q]);
      begin = end;
    }
    return total;
  }

  enum class Outcome { found, none, stopped };

  /// The best joint action with member j inside ranges[j], among those worth at least
  /// `floor` (the others are pruned): `found` with its slots and value, `none` when no
  /// joint action reaches the floor, `stopped` when the watch said stop.
  Outcome solve(const std::vector<Range>& ranges, double floor, std::vector<int>& slots, double& value,
                StopWatch& watch) {
    floor_ = floor;
    watch_ = &watch;
    starts_.assign(static_cast<std::size_t>(span_), 0);
    ends_.assign(static_cast<std::size_t>(span_), 0);
    for (int j = 0; j < k_; ++j) {
      starts_[static_cast<std::size_t>(ranges[static_cast<std::size_t>(j)].first)] |= bit(j);
      ends_[static_cast<std::size_t>(ranges[static_cast<std::size_t>(j)].last)] |= bit(j);
    }
    layers_.assign(static_cast<std::size_t>(span_), Layer{});
    Layer start;
    start.try_emplace(0, Reached{0.0, 0, 0});
    std::uint64_t later = all();
    for (int t = 0; t < span_; ++t) {
      later &= ~starts_[static_cast<std::size_t>(t)];
      const Layer& before = t == 0 ? start : layers_[static_cast<std::size_t>(t) - 1];
      t_ = t;
      later_bound_ = 0;
      for (std::uint64_t m = later; m != 0; m &= m - 1) later_bound_ += bound(std::countr_zero(m), t + 1);
      layer_ = &layers_[static_cast<std::size_t>(t)];
      const bool ok = before.for_each([&](std::uint64_t waiting, const Reached& reached) {
        if ((++visits_ & 255) == 0 && watch.should_stop()) return false;
        double rest = later_bound_;
        const std::uint64_t present = waiting | starts_[static_cast<std::size_t>(t)];
        for (std::uint64_t m = present; m != 0; m &= m - 1) rest += bound(std::countr_zero(m), t);
        if (reached.value + rest < floor_) return true;
        return expand(waiting, reached.value);
      });
      if (!ok) return Outcome::stopped;
    }
    const Reached* final = layers_.back().find(0);
    if (final == nullptr || final->value < floor_) return Outcome::none;
    value = final->value;
    slots.assign(static_cast<std::size_t>(k_), -1);
    std::uint64_t waiting = 0;
    for (int t = span_ - 1; t >= 0; --t) {
      const Reached& r = *layers_[static_cast<std::size_t>(t)].find(waiting);
      for (std::uint64_t c = r.chosen; c != 0; c &= c - 1) slots[static_cast<std::size_t>(std::countr_zero(c))] = t;
      waiting = r.previous;
    }
    return Outcome::found;
  }

 private:
  using Layer = StateTable<Reached>;
  static std::uint64_t bit(int j) { return std::uint64_t{1} << j; }
  std::uint64_t all() const { return k_ == 64 ? ~std::uint64_t{0} : bit(k_) - 1; }
  std::size_t cell(int t, int e) const {
    return static_cast<std::size_t>(t) * static_cast<std::size_t>(edges_) + static_cast<std::size_t>(e);
  }
  /// What a truck joining m fleet-mates and o others on an edge adds per metre.
  double added(int m, int o) const {
    return (m + 1) * game_.saving(m + 1 + o) - (m > 0 ? m * game_.saving(m + o) : 0.0);
  }
  double beta(int j, int t) const { return game_.deviation(members_[static_cast<std::size_t>(j)], first_ + t); }

  [[gnu::always_inline]] double join(int j, int t) {
    const auto& path = paths_[static_cast<std::size_t>(j)];
    const auto& lengths = lengths_[static_cast<std::size_t>(j)];
    double gain = -beta(j, t);
    for (std::size_t q = 0; q < path.size(); ++q) {
      int& m = counts_[static_cast<std::size_t>(path[q])];
      gain += added(m, others_[cell(t, path[q])]) * lengths[q];
      ++m;
    }
    return gain;
  }
  void leave(int j) {
    for (int e : paths_[static_cast<std::size_t>(j)]) --counts_[static_cast<std::size_t>(e)];
  }

  /// bound_[j][t]: the most member j can add at slot index t or later inside its window:
  /// per edge the most any joiner can add there (whatever number of fleet-mates it joins),
  /// less its deviation. Ranges only narrow windows, so the bound holds for them too.
  void prepare_bounds() {
    bound_.assign(static_cast<std::size_t>(k_) * (static_cast<std::size_t>(span_) + 1), -1e308);
    std::vector<double> best_add(static_cast<std::size_t>(span_) * static_cast<std::size_t>(edges_));
    for (int t = 0; t < span_; ++t) {
      for (int e = 0; e < edges_; ++e) {
        double most = -1e308;
        for (int m = 0; m < users_[static_cast<std::size_t>(e)]; ++m) most = std::max(most, added(m, others_[cell(t, e)]));
        best_add[cell(t, e)] = most;
      }
    }
    for (int j = 0; j < k_; ++j) {
      const Range w = window(j);
      double run = -1e308;
      for (int t = w.last; t >= w.first; --t) {
        double v = -beta(j, t);
        for (std::size_t q = 0; q < paths_[static_cast<std::size_t>(j)].size(); ++q)
          v += best_add[cell(t, paths_[static_cast<std::size_t>(j)][q])] * lengths_[static_cast<std::size_t>(j)][q];
        run = std::max(run, v);
        bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)] = run;
      }
      for (int t = 0; t < w.first; ++t)
        bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)] = run;
    }
  }
  double bound(int j, int t) const {
    return bound_[static_cast<std::size_t>(j) * (static_cast<std::size_t>(span_) + 1) + static_cast<std::size_t>(t)];
  }

  /// Every choice of who leaves at slot t_ from the state `waiting` reached with `value`.
  bool expand(std::uint64_t waiting, double value) {
    const std::uint64_t available = waiting | starts_[static_cast<std::size_t>(t_)];
    const std::uint64_t must = available & ends_[static_cast<std::size_t>(t_)];
    free_.clear();
    double rest = later_bound_;
    for (std::uint64_t r = available & ~must; r != 0; r &= r - 1) {
      free_.push_back(std::countr_zero(r));
      rest += bound(free_.back(), t_);
    }
    origin_ = waiting;
    base_ = value;
    double group = 0;
    for (std::uint64_t m = must; m != 0; m &= m - 1) group += join(std::countr_zero(m), t_);
    const bool ok = choose(0, must, available & ~must, group, rest);
    for (std::uint64_t m = must; m != 0; m &= m - 1) leave(std::countr_zero(m));
    return ok;
  }

  /// Free member free_[next] and those after it wait or join; `rest` bounds what the free
  /// members from `next` on and the later ones can still add.
  bool choose(std::size_t next, std::uint64_t chosen, std::uint64_t waiting, double group, double rest) {
    if (base_ + group + rest < floor_) return true;
    if (next == free_.size()) {
      if ((++visits_ & 255) == 0 && watch_->should_stop()) return false;
      if (layer_->full() && watch_->would_exceed_memory(layer_->bytes_after_growth())) {
        watch_->should_stop();
        return false;
      }
      const double value = base_ + group;
      auto [reached, fresh] = layer_->try_emplace(waiting, Reached{value, origin_, chosen});
      // Ties keep the first transition found, so the result does not depend on the table.
      if (!fresh && value > reached->value) *reached = Reached{value, origin_, chosen};
      return true;
    }
    const int j = free_[next];
    const double now = bound(j, t_);
    if (!choose(next + 1, chosen, waiting, group, rest - now + bound(j, t_ + 1))) return false;
    const double gain = join(j, t_);
    const bool ok = choose(next + 1, chosen | bit(j), waiting & ~bit(j), group + gain, rest - now);
    leave(j);
    return ok;
  }

  const Game& game_;
  const std::vector<int>& members_;
  const int k_;
  int first_ = 0;
  int span_ = 0;
  int edges_ = 0;
  std::vector<int> global_edge_;
  std::vector<int> users_;  // per local edge: fleet members on it
  std::vector<std::vector<int>> paths_;
  std::vector<std::vector<double>> lengths_;
  std::vector<int> others_;  // per slot index and local edge
  std::vector<int> counts_;  // the group being formed, per local edge
  std::vector<double> bound_;
  std::vector<std::uint64_t> starts_, ends_;
  std::vector<Layer> layers_;
  std::vector<int> free_;
  Layer* layer_ = nullptr;
  StopWatch* watch_ = nullptr;
  double floor_ = 0, base_ = 0, later_bound_ = 0;
  std::uint64_t origin_ = 0, visits_ = 0;
  int t_ = 0;
};

}  // namespace

std::string fleet_size_message(const Players& players, int p) {
  return "fleet " + players.name(p) + " has " + std::to_string(players.members(p).size()) +
         " trucks; the exact fleet best response takes at most " + std::to_string(kMaxFleetTrucks);
}

FleetResponder::FleetResponder(const Game& game, Players players) : game_(game), players_(std::move(players)) {}

bool FleetResponder::oversized() const {
  for (int p = 0; p < players_.count(); ++p) {
    if (static_cast<int>(players_.members(p).size()) > kMaxFleetTrucks) return true;
  }
  return false;
}

double FleetResponder::utility(const GameState& state, int p) const {
  double total = 0;
  for (int i : players_.members(p)) total += state.utility(i);
  return total;
}

std::optional<FleetResponse> FleetResponder::respond(const GameState& state, int p, StopWatch& watch) {
  const std::vector<int>& members = players_.members(p);
  FleetResponse out;
  if (members.size() == 1) {
    const BestResponse br = state.best_response(members.front(), Objective::utility);
    out.slots = {br.slot};
    out.value = br.value;
    out.current = br.current;
    out.moved = br.slot != state.slot_of(members.front());
    return out;
  }
  FleetProgram program(game_, state, members);
  const int k = static_cast<int>(members.size());
  std::vector<int> current(members.size());
  for (std::size_t j = 0; j < members.size(); ++j) current[j] = state.slot_of(members[j]) - program.first_slot();
  out.current = program.value_of(current);
  // The incumbent: the current joint action, improved one truck at a time. It prunes the
  // program; when the program finds nothing above it, it is the best.
  std::vector<int> best = current;
  double incumbent = out.current;
  for (bool moved = true; moved;) {
    moved = false;
    for (int j = 0; j < k; ++j) {
      const Range w = program.window(j);
      int& slot = best[static_cast<std::size_t>(j)];
      const int kept = slot;
      for (int t = w.first; t <= w.last; ++t) {
        if (t == kept) continue;
        const int was = slot;
        slot = t;
        const double v = program.value_of(best);
        if (v > incumbent + 1e-12 * std::max(1.0, std::abs(incumbent))) {
          incumbent = v;
        } else {
          slot = was;
        }
      }
      moved = moved || slot != kept;
    }
  }
  std::vector<Range> ranges(members.size());
  for (int j = 0; j < k; ++j) ranges[static_cast<std::size_t>(j)] = program.window(j);
  std::vector<int> found;
  double value = 0;
  ++programs_;
  const auto outcome = program.solve(ranges, incumbent + 1e-12 * std::max(1.0, std::abs(incumbent)), found, value, watch);
  if (outcome == FleetProgram::Outcome::stopped) return std::nullopt;
  if (outcome == FleetProgram::Outcome::found && value > incumbent) {
    best = found;
    incumbent = value;
  }
  if (!(incumbent > out.current + kTolerance)) {
    out.slots.resize(members.size());
    for (std::size_t j = 0; j < members.size(); ++j) out.slots[j] = state.slot_of(members[j]);
    out.value = out.current;
    return out;
  }
  // The tie rule: truck by truck in file order, the earliest slot from which a joint action
  // within the tolerance of the best remains; `best` is always one such action, so only
  // earlier slots need a program.
  const double target = incumbent - kTolerance;
  for (int j = 0; j < k; ++j) {
    Range& r = ranges[static_cast<std::size_t>(j)];
    const int known = best[static_cast<std::size_t>(j)];
    for (int t = r.first; t < known; ++t) {
      const Range kept = r;
      r = {t, t};
      ++programs_;
      const auto o = program.solve(ranges, target, found, value, watch);
      if (o == FleetProgram::Outcome::stopped) return std::nullopt;
      if (o == FleetProgram::Outcome::found) {
        best = found;
        break;
      }
      r = kept;
    }
    r = {best[static_cast<std::size_t>(j)], best[static_cast<std::size_t>(j)]};
  }
  out.slots.resize(members.size());
  for (std::size_t j = 0; j < members.size(); ++j) out.slots[j] = best[j] + program.first_slot();
  out.value = program.value_of(best);
  out.moved = true;
  return out;
}

std::optional<std::vector<int>> fleet_improvements(const Game& game, const Players& players, const Profile& profile,
                                                   StopWatch& watch) {
  GameState state(game, profile);
  FleetResponder responder(game, players);
  std::vector<int> out;
  for (int p = 0; p < players.count(); ++p) {
    const auto r = responder.respond(state, p, watch);
    if (!r) return std::nullopt;
    if (r->moved) out.push_back(p);
  }
  return out;
}

}  // namespace platoon
