#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
#include "model/subgames.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/exact/exact.hpp"
#include "solvers/exact/lagrangian.hpp"
#include "solvers/exact/local_moves.hpp"
#include "solvers/exact/state_table.hpp"

namespace platoon {
namespace {

/// The best way to reach one set of members still waiting after a slot.
template <class Mask>
struct Reached {
  double value;
  Mask previous;  // waiting set after the slot before
  Mask chosen;    // members leaving at this slot
};

/// From how many undecided free members on the exact priced cut is tried in a choice.
constexpr std::size_t kExactCutFrom = 6;
/// Subgradient steps for the relaxation's prices, once per sub-game.
constexpr int kPriceIterations = 300;
/// The incumbent's beam search: states kept per layer; how far below the best value plus
/// bound of the layer before a transition may fall (a share of it); the transitions it may
/// try per slot of the sub-game before it gives up.
constexpr std::size_t kBeamWidth = 50;
constexpr double kBeamSlack = 0.002;
constexpr std::int64_t kBeamNodesPerSlot = 10000;
/// And the transitions one slot of the beam may take (a layer holds at most that many
/// states before it is cut): where a beam keeps its 50 states they cost at most 8,808 on
/// the 27 solves measured (hub days, chains, N = 50); on the 10,000-truck day one slot
/// took over 50 million and ran out of 12 GB before the budget above was spent.
constexpr std::int64_t kBeamNodesPerLayer = 1000000;
/// The incumbent's neighbourhood search (reoptimise_neighbourhoods): how many members are
/// set free at once, in rounds of growing size (small ones are cheap and make the large
/// ones' start better), and the transitions one neighbourhood's program may try. Measured
/// on seven hub days (1,000 trucks, ±500 and ±1,800 s), the search run first: with rounds
/// of 10, 20 and 40 every W* and max Phi proven; 20 and 40, or 40 alone, leave one to
/// three unproven in 60 s; a budget of 20,000 leaves one, 200,000 is slower than 100,000.
constexpr std::array<int, 3> kNeighbourhoods{10, 20, 40};
constexpr std::int64_t kNeighbourhoodNodes = 100000;

/// How far apart two sums of the objective may be and still count as equal: the program's
/// sums and a profile's evaluation add the same terms in other orders.
double rounding_margin(double x) { return 1e-9 * std::max(1.0, std::abs(x)); }

/// Arithmetic exact: what the program needs to decide a near-tie in rationals, and the
/// count of its decisions.
struct ExactTies {
  const ExactPayoffs& payoffs;
  bool welfare;  // else Phi
  ExactDecisions& decisions;
};

/// The reachable waiting sets after one slot.
template <class Mask>
using Layer = StateTable<Mask, Reached<Mask>>;

/// What the members not in a slot's group cost a completion at least, kept as the choice
/// goes: least deviation costs (plain bound) and prices (relaxation bound). Pending
/// members count at this slot or later, the rest from the next slot on.
struct Rest {
  double cost;
  double priced;
  double priced_after;  // prices of the pending members and those leaving later
};

template <class Mask>
class SubgameProgram {
 public:
  using Reached = platoon::Reached<Mask>;
  using Layer = platoon::Layer<Mask>;

  SubgameProgram(const Game& game, const BasicSubgame<Mask>& sub, const std::vector<double>& marginal, StopWatch& watch,
                 std::size_t& stored, double pricing_from)
      : game_(game),
        sub_(sub),
        h_(marginal),
        watch_(watch),
        stored_(stored),
        pricing_from_(pricing_from),
        counts_(static_cast<std::size_t>(sub.edge_count), 0) {
    prepare_edge_ceiling();
  }

  /// The objective of the sub-game when member k leaves at slots[k].
  double value_of(const std::vector<int>& slots) {
    // Members in slot order, one group at a time: the local search calls this often.
    std::vector<int> order(slots.size());
    for (std::size_t m = 0; m < order.size(); ++m) order[m] = static_cast<int>(m);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return slots[static_cast<std::size_t>(a)] < slots[static_cast<std::size_t>(b)]; });
    double total = 0;
    for (std::size_t begin = 0; begin < order.size();) {
      std::size_t end = begin;
      const int slot = slots[static_cast<std::size_t>(order[begin])];
      slot_index_ = slot - sub_.first_slot;
      while (end < order.size() && slots[static_cast<std::size_t>(order[end])] == slot) total += join(order[end++]);
      for (std::size_t j = begin; j < end; ++j) leave(order[j]);
      begin = end;
    }
    return total;
  }

  /// Solves the sub-game: `best` comes in as a known profile of the members and leaves as
  /// the best found, `value` its objective. False when a limit stopped the search (the
  /// watch says which; `where` says at which slot); `best` is then the best known and
  /// bound() still holds.
  bool run(std::vector<int>& best, double& value, std::string& where) {
    double floor = incumbent(best);
    // Where the program is large, a far better incumbent than one-member moves find
    // first, which the exact pass then needs to beat (a chain of hundreds prunes little
    // against a poor one). The same program kept to its most promising states (a beam)
    // finds it at once on most chains, and the exact pass is tried on it under a budget;
    // where the beam gives up (dense windows) or that pass does not end, neighbourhoods
    // solved exactly give the incumbent for the pass that decides.
    const bool large = priced_ && !nested_;
    if (large && exact_pass_) {
      if (!beam_search(best, floor)) return incumbent_stopped(where);
      if (!beam_gave_up_) {
        node_budget_ = watch_.nodes() + quick_pass_nodes_;
        const bool done = exact_pass(best, floor, value, where);
        node_budget_ = 0;
        if (done || watch_.reason() != StopReason::none) return done;
      }
    }
    if (large && !reoptimise_neighbourhoods(best, floor)) return incumbent_stopped(where);
    if (!exact_pass_) return false;
    return exact_pass(best, floor, value, where);
  }

  /// The program itself, every state kept that may still beat `floor`: true when it ended
  /// (`best` and `value` are then the optimum), false when a limit or the node budget
  /// stopped it.
  bool exact_pass(std::vector<int>& best, double floor, double& value, std::string& where) {
    value = floor;
    const double margin = rounding_margin(floor);
    start_ = Layer{};
    layers_.assign(static_cast<std::size_t>(sub_.slot_span()), Layer{});
    exact_merges_ = ties_ != nullptr;
    std::size_t kept = 0;
    for (int k = 0; k < sub_.slot_span(); ++k) {
      if (!expand_slot(k, floor - margin)) {
        if (watch_.reason() == StopReason::none) {
          stored_ -= kept;  // a pass stopped by its budget is run again: its states count once
          return false;
        }
        where = " (at slot " + std::to_string(k + 1) + " of " + std::to_string(sub_.slot_span()) +
                " of a sub-game of " + std::to_string(sub_.size()) + " vehicles";
        where += watch_.reason() == StopReason::memory_limit ? ", " + std::to_string(stored_) + " states kept)" : ")";
        return false;
      }
      kept += layers_[static_cast<std::size_t>(k)].size();
      stored_ += layers_[static_cast<std::size_t>(k)].size();
    }
    // Every window has closed by the last slot, so the only final state is "nobody waits";
    // if bounding dropped every path to it, the incumbent was optimal.
    const Reached* final = layers_.back().find(Mask{});
    exact_merges_ = false;
    if (final == nullptr) return true;
    if (ties_ != nullptr && std::abs(final->value - floor) <= margin) {
      ++ties_->decisions.decisions;
      ++ties_->decisions.fallbacks;
      std::vector<int> found = best;
      trace_back(found);
      if (exact_value_of(found) < exact_value_of(best)) return true;
    } else if (final->value < floor) {
      return true;
    }
    value = final->value;
    trace_back(best);
    return true;
  }

  /// The program with every layer cut to the kBeamWidth states of the best value plus
  /// bound: a heuristic. Raises `floor` and `best` when its profile, improved by local
  /// moves, beats them. False when a limit stopped it.
  bool beam_search(std::vector<int>& best, double& floor) {
    exact_merges_ = false;  // a heuristic: its merges need not be exact
    const double margin = rounding_margin(floor);
    start_ = Layer{};
    layers_.assign(static_cast<std::size_t>(sub_.slot_span()), Layer{});
    // Dense windows make even a narrow beam costly: past its budget of transitions the
    // exact pass starts from what the local moves found.
    const std::int64_t budget = watch_.nodes() + kBeamNodesPerSlot * sub_.slot_span();
    double promise = 1e308;  // the best value plus bound of the layer before
    for (int k = 0; k < sub_.slot_span(); ++k) {
      node_budget_ = std::min(budget, watch_.nodes() + kBeamNodesPerLayer);
      const double slack = kBeamSlack * std::max(1.0, std::abs(promise));
      const bool expanded =
          expand_slot(k, promise < 1e307 ? std::max(floor - margin, promise - slack) : floor - margin);
      if (!expanded || watch_.nodes() > node_budget_) {
        beam_gave_up_ = watch_.reason() == StopReason::none;
        node_budget_ = 0;
        return expanded || watch_.reason() == StopReason::none;
      }
      if (k + 1 < sub_.slot_span()) promise = keep_most_promising(k);
      if (watch_.should_stop()) return false;
    }
    node_budget_ = 0;
    const Reached* final = layers_.back().find(Mask{});
    if (final == nullptr) return true;
    std::vector<int> found = best;
    trace_back(found);
    const double v = improve(found);
    if (v > floor) {
      floor = v;
      best = std::move(found);
    }
    return true;
  }

  /// Large-neighbourhood search: members consecutive by window start (kNeighbourhoods of
  /// them) are set free, everyone else held at their slots in `best`, and that neighbourhood is solved
  /// exactly by this program (members held at slots outside the free windows are left out:
  /// they share no slot with the free ones). Where windows are wide a platoon's best shape
  /// needs many members to move at once, which neither one-member moves nor a beam cut to
  /// 50 states find (the ±1,800 s hub day: best response's NE 4.6 % below W*). Raises
  /// `floor` and `best`; false when a limit stopped it.
  bool reoptimise_neighbourhoods(std::vector<int>& best, double& floor) {
    const int n = sub_.size();
    // A neighbourhood is solved again only when a slot its windows hold has changed hands
    // since it was last solved: `touched` holds, per slot, the last solve that moved a
    // member from or to it.
    std::vector<int> touched(static_cast<std::size_t>(sub_.slot_span()), -1);
    int solves = 0;
    for (int size : kNeighbourhoods) {
      // A neighbourhood of everyone is the exact pass itself.
      if (n <= size || !below_bound(floor)) break;
      std::vector<std::pair<int, int>> members;  // by_start ranges
      for (int begin = 0; begin == 0 || begin + size / 2 < n; begin += size / 2)
        members.emplace_back(begin, std::min(n, begin + size));
      std::vector<int> solved_at(members.size(), -1);
      for (bool again = true; again && below_bound(floor);) {
        again = false;
        for (std::size_t j = 0; j < members.size(); ++j) {
          if (watch_.should_stop()) return false;
          const auto [lo, hi] = window_span(members[j].first, members[j].second);
          if (solved_at[j] >= 0 && *std::max_element(touched.begin() + lo, touched.begin() + hi + 1) <= solved_at[j])
            continue;
          solved_at[j] = ++solves;
          const double gain = reoptimise(best, members[j].first, members[j].second, lo, hi, solves, touched);
          if (gain > 0) {
            floor += gain;
            again = true;
          }
        }
      }
    }
    floor = value_of(best);
    return !watch_.should_stop();
  }

  /// Whether `floor` is still below the relaxation's bound (beyond rounding).
  bool below_bound(double floor) const { return floor < bound() - rounding_margin(floor); }

  /// The slot indices the windows of members by_start[begin..end) cover, first and last.
  std::pair<int, int> window_span(int begin, int end) const {
    int lo = sub_.slot_span();
    int hi = -1;
    for (int j = begin; j < end; ++j) {
      const int m = sub_.by_start[static_cast<std::size_t>(j)];
      lo = std::min(lo, sub_.window_start(m));
      hi = std::max(hi, sub_.window_end(m));
    }
    return {lo, hi};
  }

  /// One neighbourhood of reoptimise_neighbourhoods: members by_start[begin..end) free in
  /// the slot indices [lo, hi]. Returns what its exact solution gains over `best` (and
  /// writes it there, marking the slots that changed hands with `solve`, when positive).
  double reoptimise(std::vector<int>& best, int begin, int end, int lo, int hi, int solve, std::vector<int>& touched) {
    std::vector<char> free(static_cast<std::size_t>(sub_.size()), 0);
    for (int j = begin; j < end; ++j) free[static_cast<std::size_t>(sub_.by_start[static_cast<std::size_t>(j)])] = 1;
    std::vector<int> local;  // members of sub_ in the neighbourhood's game, ascending
    std::vector<int> vehicles;
    std::vector<SlotRange> windows;
    std::vector<int> slots;
    for (int m = 0; m < sub_.size(); ++m) {
      const int slot = best[static_cast<std::size_t>(m)];
      const bool inside = lo <= slot - sub_.first_slot && slot - sub_.first_slot <= hi;
      if (!free[static_cast<std::size_t>(m)] && !inside) continue;
      local.push_back(m);
      vehicles.push_back(sub_.vehicles[static_cast<std::size_t>(m)]);
      windows.push_back(free[static_cast<std::size_t>(m)]
                            ? SlotRange{sub_.first_slot + sub_.window_start(m), sub_.first_slot + sub_.window_end(m)}
                            : SlotRange{slot, slot});
      slots.push_back(slot);
    }
    if (frontier_width(windows).width > kMaxFrontier) return 0;
    const Subgame neighbourhood = make_subgame(game_, vehicles, true, windows);
    std::size_t stored = 0;
    SubgameProgram<std::uint64_t> program(game_, neighbourhood, h_, watch_, stored, pricing_from_);
    program.nested_ = true;
    program.node_budget_ = watch_.nodes() + kNeighbourhoodNodes;
    const double before = program.value_of(slots);
    double value = before;
    std::string where;
    // A neighbourhood's program stopped by its budget keeps the incumbent it had.
    const bool solved = program.run(slots, value, where);
    if (!solved) value = program.value_of(slots);
    if (value <= before + rounding_margin(before)) return 0;
    for (std::size_t j = 0; j < local.size(); ++j) {
      int& slot = best[static_cast<std::size_t>(local[j])];
      if (slot == slots[j]) continue;
      touched[static_cast<std::size_t>(slot - sub_.first_slot)] = solve;
      touched[static_cast<std::size_t>(slots[j] - sub_.first_slot)] = solve;
      slot = slots[j];
    }
    return value - before;
  }

  /// Cuts layer k to the kBeamWidth states whose value plus bound on the rest is highest.
  double keep_most_promising(int k) {
    Layer& layer = layers_[static_cast<std::size_t>(k)];
    std::vector<std::pair<double, Mask>> scored;
    scored.reserve(layer.size());
    std::uint64_t visited = 0;
    // Scoring a layer of millions of states takes seconds: limits are looked at here too
    // (what is scored by then is cut as usual, and the caller stops).
    layer.for_each([&](const Mask& waiting, const Reached& r) {
      if ((++visited & 255) == 0 && watch_.should_stop()) return false;
      const Mask remaining = waiting | sub_.starts[static_cast<std::size_t>(k) + 1];
      scored.emplace_back(r.value + std::min(ceiling(k + 1, remaining), relaxation_->bound(k + 1, remaining)), waiting);
      return true;
    });
    double best = -1e308;
    for (const auto& [score, waiting] : scored) best = std::max(best, score);
    if (scored.size() <= kBeamWidth) return best;
    std::nth_element(scored.begin(), scored.begin() + static_cast<std::ptrdiff_t>(kBeamWidth), scored.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    Layer kept;
    for (std::size_t j = 0; j < kBeamWidth; ++j) kept.try_emplace(scored[j].second, *layer.find(scored[j].second));
    layer = std::move(kept);
    return best;
  }

  /// About how many transitions the program has without bounds: 2^(members in the window)
  /// per slot.
  double transitions_estimate() const {
    double total = 0;
    for (const Mask& present : sub_.in_window) total += std::ldexp(1.0, lane_count(present));
    return total;
  }

  /// run()'s answer where a limit stopped the search for an incumbent.
  bool incumbent_stopped(std::string& where) const {
    where = " (while looking for an incumbent in a sub-game of " + std::to_string(sub_.size()) + " vehicles)";
    return false;
  }

  /// DpSettings::exact_pass and quick_pass_nodes; `ties` with arithmetic exact.
  void configure(const DpSettings& settings, ExactTies* ties) {
    exact_pass_ = settings.exact_pass;
    quick_pass_nodes_ = settings.quick_pass_nodes;
    ties_ = ties;
  }

  /// The objective of the sub-game when member k leaves at slots[k], exactly.
  Rational exact_value_of(const std::vector<int>& slots) const {
    return exact_objective(game_, ties_->payoffs, sub_.vehicles, slots, ties_->welfare);
  }

  /// A proven upper bound on the sub-game's objective (once run() has started).
  double bound() const { return relaxation_ ? relaxation_->total_bound() : 1e308; }

 private:
  /// The relaxation bounds the states; its relaxed solutions, repaired into profiles and
  /// improved by moving one member at a time, give the incumbent the bound is held to.
  /// Returns its value; `best` becomes it.
  double incumbent(std::vector<int>& best) {
    double floor = value_of(best);
    relaxation_.emplace(sub_, platoon_term_, watch_);
    // Where the program is small, pricing would cost more than it saves (the bound of
    // unpriced members is left infinite, so the plain bounds decide).
    priced_ = transitions_estimate() > pricing_from_;
    if (priced_) reprice(best, floor);
    return improve(best);
  }

  /// Subgradient steps on the prices toward `floor`, each relaxed solution repaired into
  /// a profile, improved by local moves, that raises `floor` and `best` when it beats them
  /// (a higher floor also makes the steps aim closer; on 100 trucks in alpha 1,500, seed 1,
  /// the floor is then max Phi before any search).
  void reprice(std::vector<int>& best, double& floor) {
    relaxation_->optimise(floor, kPriceIterations, [&](const std::vector<int>& slot_of) {
      std::vector<int> repaired(slot_of.size());
      for (std::size_t m = 0; m < slot_of.size(); ++m) {
        // A member no slot chose keeps its preferred slot (or, where its window was
        // narrowed to a neighbourhood's, the nearest it has).
        const int k = static_cast<int>(m);
        const int preferred = std::clamp(game_.preferred_slot(sub_.vehicles[m]) - sub_.first_slot, sub_.window_start(k),
                                         sub_.window_end(k));
        repaired[m] = sub_.first_slot + (slot_of[m] >= 0 ? slot_of[m] : preferred);
      }
      const double v = improve(repaired);
      if (v > floor) {
        floor = v;
        best = std::move(repaired);
      }
      return v;
    });
  }

  /// Fills layer k from layer k - 1: every state that may still reach `floor` tries every
  /// choice of who leaves at slot k. False when a limit stopped it.
  bool expand_slot(int k, double floor) {
    if (k == 0) start_.try_emplace(Mask{}, Reached{0.0, Mask{}, Mask{}});
    auto& layer = layers_[static_cast<std::size_t>(k)];
    const Layer& before = k == 0 ? start_ : layers_[static_cast<std::size_t>(k) - 1];
    slot_index_ = k;
    const double later_cost = sub_.later_cost(k);
    const double later_price = relaxation_->later_price(k);
    floor_ = floor;
    layer_ = &layer;
    std::uint64_t visited = 0;
    return before.for_each([&](const Mask& waiting, const Reached& reached) {
      // Bounding many states in a row takes time too: limits are looked at here as well.
      if ((++visited & 255) == 0 && watch_.should_stop()) return false;
      // Branch and bound on the program's states: drop one that cannot reach the incumbent.
      const Mask remaining = waiting | sub_.starts[static_cast<std::size_t>(k)];
      if (reached.value + std::min(ceiling(k, remaining), relaxation_->bound(k, remaining)) < floor) return true;
      return expand_state(k, waiting, reached.value, Rest{later_cost, later_price, later_price});
    });
  }

  /// Every choice of who leaves at slot k from the state `waiting` reached with `value`.
  bool expand_state(int k, const Mask& waiting, double value, Rest rest) {
    const Mask available = waiting | sub_.starts[static_cast<std::size_t>(k)];
    const Mask must = available & sub_.ends[static_cast<std::size_t>(k)];
    free_.clear();
    free_member_.clear();
    for (int lane : lanes_of(available & ~must)) {
      free_.push_back(lane);
      free_member_.push_back(sub_.member_at(k, lane));
    }
    pending_.assign(free_.size() + 1, Mask{});
    for (std::size_t j = free_.size(); j-- > 0;) pending_[j] = pending_[j + 1] | lane_bit<Mask>(free_[j]);
    origin_ = waiting;
    base_ = value;
    double group = 0;
    for (int lane : lanes_of(must)) group += join(sub_.member_at(k, lane));
    for (int m : free_member_) {
      rest.cost += sub_.least_cost(m, k);
      rest.priced += priced_join(m);
      rest.priced_after += relaxation_->price(m);
    }
    const bool ok = choose(0, must, available & ~must, group, rest);
    for (int lane : lanes_of(must)) leave(sub_.member_at(k, lane));
    return ok;
  }

  /// The best profile from the final state back through the layers.
  void trace_back(std::vector<int>& best) const {
    Mask waiting{};
    for (int k = sub_.slot_span() - 1; k >= 0; --k) {
      const Reached& r = *layers_[static_cast<std::size_t>(k)].find(waiting);
      for (int lane : lanes_of(r.chosen)) best[static_cast<std::size_t>(sub_.member_at(k, lane))] = sub_.first_slot + k;
      waiting = r.previous;
    }
  }

  /// improve_by_local_moves, then the objective by the program's own sum.
  double improve(std::vector<int>& slots) {
    improve_by_local_moves(sub_, h_, platoon_term_, slots, watch_);
    return value_of(slots);
  }

  /// Whether the transition from origin_ with `chosen` leaving, worth `value`, beats the
  /// way `reached` was reached. Doubles decide unless the two are within rounding; with
  /// arithmetic exact, rationals decide then.
  bool beats(double value, const Mask& chosen, const Reached& reached) const {
    if (!exact_merges_) return value > reached.value;
    ++ties_->decisions.decisions;
    if (std::abs(value - reached.value) > rounding_margin(std::max(std::abs(value), std::abs(reached.value))))
      return value > reached.value;
    ++ties_->decisions.fallbacks;
    return exact_gap(origin_, chosen, reached.previous, reached.chosen) > 0;
  }

  /// The exact objective of the path through state `a` of the layer before with
  /// `a_chosen` leaving at the current slot, less that of the path through `b`: only the
  /// slots after the two best paths meet differ (a state's best path is fixed once its
  /// layer is full).
  Rational exact_gap(Mask a, const Mask& a_chosen, Mask b, const Mask& b_chosen) const {
    Rational gap = exact_group(slot_index_, a_chosen) - exact_group(slot_index_, b_chosen);
    for (int j = slot_index_ - 1; j >= 0 && !(a == b); --j) {
      const Layer& layer = layers_[static_cast<std::size_t>(j)];
      const Reached& ra = *layer.find(a);
      const Reached& rb = *layer.find(b);
      gap += exact_group(j, ra.chosen) - exact_group(j, rb.chosen);
      a = ra.previous;
      b = rb.previous;
    }
    return gap;
  }

  /// What the members on `chosen` leaving at slot index k add, exactly.
  Rational exact_group(int k, const Mask& chosen) const {
    std::vector<int> group;
    for (int lane : lanes_of(chosen)) group.push_back(sub_.vehicles[static_cast<std::size_t>(sub_.member_at(k, lane))]);
    return exact_group_value(game_, ties_->payoffs, group, sub_.first_slot + k, ties_->welfare);
  }

  /// Adds member k to the group leaving at slot_index_, returning what that adds.
  [[gnu::always_inline]] double join(int k) {
    const auto& path = sub_.paths[static_cast<std::size_t>(k)];
    const auto& lengths = sub_.lengths[static_cast<std::size_t>(k)];
    double gain = -sub_.deviation(k, slot_index_);
    for (std::size_t j = 0; j < path.size(); ++j) {
      int& n = counts_[static_cast<std::size_t>(path[j])];
      gain += h_[static_cast<std::size_t>(n)] * lengths[j];
      ++n;
    }
    return gain;
  }
  void leave(int k) {
    for (int e : sub_.paths[static_cast<std::size_t>(k)]) --counts_[static_cast<std::size_t>(e)];
  }

  /// Each subset of the free members joins the group or waits; every leaf is one transition.
  double least_cost(int m, int k) const { return sub_.least_cost(m, k); }
  double priced_join(int m) const { return std::max(-sub_.deviation(m, slot_index_), relaxation_->price(m)); }

  bool choose(std::size_t next, const Mask& chosen, const Mask& waiting, double group, Rest rest) {
    if (next == free_.size()) {
      if (watch_.count_node() || (node_budget_ > 0 && watch_.nodes() > node_budget_)) return false;
      const double value = base_ + group;
      // Growing briefly holds the old table and the new one: ask before it grows. A growth
      // of millions of states takes seconds: not after the deadline, nor across it.
      if (layer_->full() && (watch_.would_exceed_memory(layer_->bytes_after_growth()) || watch_.should_stop() ||
                             watch_.would_exceed_time(layer_->seconds_to_grow())))
        return false;
      auto [reached, fresh] = layer_->try_emplace(waiting, Reached{value, origin_, chosen});
      // Ties keep the first transition found, so the result does not depend on the table.
      if (!fresh && beats(value, chosen, *reached)) *reached = Reached{value, origin_, chosen};
      return true;
    }
    // Cuts can run long without reaching a leaf: limits are looked at here too.
    if ((++cuts_ & 255) == 0 && watch_.should_stop()) return false;
    if (next > 0 && partial_ceiling(next, waiting, group, rest) < floor_) return true;
    // High in the tree of choices, where a cut saves most, the slot's problem is solved
    // exactly over the pending members with the group so far forced in.
    if (priced_ && free_.size() - next >= kExactCutFrom &&
        base_ + group + relaxation_->forced_increment(slot_index_, pending_[next], counts_) + rest.priced_after +
                relaxation_->slots_from(slot_index_ + 1) <
            floor_) {
      return true;
    }
    const int k = free_member_[next];
    const Mask bit = lane_bit<Mask>(free_[next]);
    // Members whose windows have not closed may wait: leave k for later first.
    const Rest waits{rest.cost + least_cost(k, slot_index_ + 1) - least_cost(k, slot_index_),
                     rest.priced + relaxation_->price(k) - priced_join(k), rest.priced_after};
    if (!choose(next + 1, chosen, waiting, group, waits)) return false;
    const Rest joins{rest.cost - least_cost(k, slot_index_), rest.priced - priced_join(k),
                     rest.priced_after - relaxation_->price(k)};
    const double gain = join(k);
    const bool ok = choose(next + 1, chosen | bit, waiting & ~bit, group + gain, joins);
    leave(k);
    return ok;
  }

  /// An upper bound on what `remaining` can still add from slot index k on: the n remaining
  /// users of an edge earn at most edge_ceiling_[n] per metre of it in total, however they
  /// split into platoons, and each pays at least its least deviation cost from k on.
  double ceiling(int k, const Mask& remaining) const {
    double total = -sub_.later_cost(k);
    for (int e = 0; e < sub_.edge_count; ++e) {
      const int users = lane_count(sub_.users_at(k, e) & remaining) + sub_.later_users(k, e);
      total += edge_ceiling_[static_cast<std::size_t>(users)] * sub_.edge_lengths[static_cast<std::size_t>(e)];
    }
    for (int lane : lanes_of(remaining)) total -= sub_.least_cost(sub_.member_at(k, lane), k);
    return total;
  }

  /// An upper bound on every completion of a partial choice at the current slot: the
  /// free members from `next` on either join the group (whose counts are counts_) or wait.
  /// Plain: per edge, a of the p pending users join and the rest, with those waiting and
  /// those not started, form later platoons worth at most edge_ceiling_; the worst split is
  /// taken. Priced: members that leave later are worth their price plus the later slots'
  /// M_t, and the group gains at most what all pending users joining could add per edge.
  [[gnu::always_inline]] double partial_ceiling(std::size_t next, const Mask& waiting, double group,
                                                const Rest& rest) const {
    const Mask& pending = pending_[next];
    const Mask after = waiting & ~pending;
    const bool nondecreasing = game_.saving_nondecreasing();
    double plain = 0;
    double priced = 0;
    for (int e = 0; e < sub_.edge_count; ++e) {
      const Mask users = sub_.users_at(slot_index_, e);
      const int c = counts_[static_cast<std::size_t>(e)];
      const int p = lane_count(users & pending);
      const int w = lane_count(users & after) + sub_.later_users(slot_index_, e);
      const double length = sub_.edge_lengths[static_cast<std::size_t>(e)];
      const auto added = [&](int a) {
        return platoon_term_[static_cast<std::size_t>(c) + static_cast<std::size_t>(a)] -
               platoon_term_[static_cast<std::size_t>(c)];
      };
      double split = -1e308;
      double gain = 0;
      // With a non-decreasing table both terms are convex in a (an end of the range is best)
      // and the group's term grows with a.
      for (int a = 0; a <= p; a += nondecreasing && p > 1 ? p : 1) {
        split = std::max(split, added(a) + edge_ceiling_[static_cast<std::size_t>(w + p - a)]);
        gain = std::max(gain, added(a));
      }
      plain += split * length;
      priced += gain * length;
    }
    const double known = base_ + group;
    return std::min(known + plain - rest.cost, known + priced + rest.priced + relaxation_->slots_from(slot_index_ + 1));
  }

  /// edge_ceiling_[n] bounds the sum of the objective's edge term over any split of n users
  /// into platoons. Any table: each member's share is at most max f(1..n) (n f(n) and r(n)
  /// both share out that way). A non-decreasing table makes both n f(n) and r(n)
  /// superadditive, so one platoon of all n is the most.
  void prepare_edge_ceiling() {
    const int n = sub_.size();
    edge_ceiling_.assign(static_cast<std::size_t>(n) + 1, 0.0);
    platoon_term_.assign(static_cast<std::size_t>(n) + 1, 0.0);
    for (int k = 1; k <= n; ++k) {
      const std::size_t at = static_cast<std::size_t>(k);
      platoon_term_[at] = platoon_term_[at - 1] + h_[at - 1];
      edge_ceiling_[at] =
          game_.saving_nondecreasing() ? platoon_term_[at] : static_cast<double>(k) * game_.best_share(k);
    }
  }

  // A wide sub-game's neighbourhoods are solved by one-word programs.
  template <class>
  friend class SubgameProgram;

  const Game& game_;
  const BasicSubgame<Mask>& sub_;
  const std::vector<double>& h_;
  StopWatch& watch_;
  std::size_t& stored_;
  const double pricing_from_;
  bool priced_ = false;
  bool nested_ = false;        // a neighbourhood's program: no neighbourhood search of its own
  bool exact_pass_ = true;     // false: run() stops after the neighbourhood search
  bool beam_gave_up_ = false;  // the beam search ran out of its budget
  ExactTies* ties_ = nullptr;  // arithmetic exact (nested programs never: they only find incumbents)
  bool exact_merges_ = false;  // while the exact pass runs with ties_
  std::int64_t quick_pass_nodes_ = kQuickPassNodes;
  std::int64_t node_budget_ = 0;  // while the beam search or a neighbourhood runs: the node count it stops at
  std::uint64_t cuts_ = 0;        // internal nodes of the choices, for the limit checks
  std::vector<int> counts_;
  std::optional<SlotRelaxation<Mask>> relaxation_;
  std::vector<double> edge_ceiling_;  // per number of users, see prepare_edge_ceiling
  std::vector<double> platoon_term_;  // the objective's edge term of one platoon of n
  Layer start_;
  std::vector<Layer> layers_;
  std::vector<int> free_;         // lanes of the free members at the current slot
  std::vector<int> free_member_;  // the same members
  std::vector<Mask> pending_;     // pending_[j]: free_[j..] as a mask
  int slot_index_ = 0;            // the slot being decided, from sub_.first_slot
  double floor_ = 0;              // what a completion must reach to be kept
  Mask origin_{};
  double base_ = 0;
  Layer* layer_ = nullptr;
};

/// What arithmetic `exact` adds to a maximiser's answer: its decisions and the
/// objective at the profile as an exact fraction.
class ExactMaximumReport : public SolverReport {
 public:
  ExactMaximumReport(ExactDecisions decisions, Rational value, bool welfare)
      : decisions_(decisions), value_(std::move(value)), welfare_(welfare) {}
  void write_json(const Game&, nlohmann::ordered_json& solution) const override {
    solution["exact_arithmetic"] = {{"decisions", decisions_.decisions},
                                    {"fallbacks", decisions_.fallbacks},
                                    {welfare_ ? "welfare" : "potential", rational_text(value_)}};
  }
  std::vector<std::string> csv_cells(const Game&) const override { return {}; }
  void write_text(const Game&, std::ostream& out) const override {
    out << "exact arithmetic  " << decisions_.decisions << " comparisons of " << (welfare_ ? "W" : "Phi") << ", "
        << decisions_.fallbacks << " decided in rationals (near-ties of the doubles); " << (welfare_ ? "W" : "Phi")
        << " = " << rational_text(value_) << " exactly\n";
  }

 private:
  ExactDecisions decisions_;
  Rational value_;
  bool welfare_;
};

/// The members' slots in `profile`, in member order, each moved into the member's window
/// where it lies outside (an incumbent needs only be a profile of the narrowed game).
std::vector<int> restrict_to(const Profile& profile, const std::vector<int>& members,
                             const std::vector<SlotRange>& windows) {
  std::vector<int> slots;
  slots.reserve(members.size());
  for (std::size_t k = 0; k < members.size(); ++k)
    slots.push_back(std::clamp(profile[static_cast<std::size_t>(members[k])], windows[k].first, windows[k].last));
  return slots;
}

double objective_of(const Game& game, const Profile& s, ExactObjective objective) {
  const Evaluation ev = evaluate(game, s);
  return objective == ExactObjective::welfare ? ev.welfare : ev.potential;
}

/// The sub-game of `members` solved as far as the limits allow: `best` (the best known on
/// entry) becomes the best found; returns the bound, `solved` says whether it is proven.
template <class Mask>
double solve_subgame(const Game& game, const std::vector<int>& members, const std::vector<double>& marginal,
                     const std::vector<Profile>& known, StopWatch& watch, std::size_t& stored,
                     const std::vector<SlotRange>& windows, const DpSettings& settings, ExactTies* ties,
                     std::vector<int>& best, bool& solved, std::string& where) {
  const BasicSubgame<Mask> sub =
      make_subgame_of<Mask>(game, members, static_cast<int>(members.size()) >= settings.frontier_from, windows);
  SubgameProgram<Mask> program(game, sub, marginal, watch, stored, settings.pricing_from);
  program.configure(settings, ties);
  for (const Profile& profile : known) {
    std::vector<int> slots = restrict_to(profile, members, windows);
    if (program.value_of(slots) > program.value_of(best)) best = std::move(slots);
  }
  double value = 0;
  solved = program.run(best, value, where);
  return solved ? value : std::min(trivial_bound(game, members), program.bound());
}

Result to_result(const Maximum& m, const StopWatch& watch) {
  Result r;
  r.status = m.proven ? Status::optimal : Status::limit_reached;
  r.stop = m.stop;
  r.profile = m.profile;
  r.bound = m.bound;
  r.message = m.message;
  r.report = m.report;
  r.stats.nodes = watch.nodes();
  r.stats.seconds = watch.seconds();
  return r;
}

/// `engine` auto hands W's sub-games of more than this many vehicles to CBC: measured
/// (alpha 1500, seed 1) the program and CBC's envelope model take the same time at 50
/// vehicles (37.3 and 37.6 ms), the program is 1.6x faster at 30, and from 64 on CBC
/// proves W* where the program may not (64 vehicles seed 10, the hub day's long chains).
/// Phi's envelope model grows with the square of a slot's users: auto is W's only.
constexpr std::size_t kAutoMilpAbove = 50;

/// The option `engine` with one choice per engine (and auto first when given), then each
/// engine's own options.
std::vector<OptionSpec> engine_options(const std::vector<MaximiserEngine>& engines, bool with_auto) {
  OptionSpec engine{"engine", "how to maximise:", OptionSpec::Type::choice, engines.front().name, 0, 0, {}};
  if (with_auto) {
    engine.default_value = std::string("auto");
    engine.choices.push_back("auto");
    engine.description +=
        " auto (the engine whose own options are given; otherwise milp for a sub-game of more "
        "than " +
        std::to_string(kAutoMilpAbove) + " vehicles, dp for smaller ones)";
  }
  std::vector<OptionSpec> out;
  for (const MaximiserEngine& e : engines) {
    engine.choices.push_back(e.name);
    engine.description += " " + e.name + " (" + e.description + ")";
  }
  out.push_back(engine);
  for (const MaximiserEngine& e : engines) {
    for (OptionSpec o : e.options) {
      o.description += " [engine " + e.name + " only]";
      out.push_back(std::move(o));
    }
  }
  return out;
}

bool sets_an_option_of(const MaximiserEngine& e, const OptionValues& values) {
  for (const OptionSpec& o : e.options) {
    if (values.has(o.name) && values.all().at(o.name) != o.default_value) return true;
  }
  return false;
}

/// What `engine` auto runs on this game (see kAutoMilpAbove).
const MaximiserEngine& auto_engine(const Game& game, const std::vector<MaximiserEngine>& engines,
                                   const OptionValues& values) {
  const MaximiserEngine* asked = nullptr;
  for (const MaximiserEngine& e : engines) {
    if (!sets_an_option_of(e, values)) continue;
    if (asked != nullptr) {
      throw InvalidInput("engine", "auto was given options of engines " + asked->name + " and " + e.name +
                                       ": choose one with --engine");
    }
    asked = &e;
  }
  if (asked != nullptr) return *asked;
  std::size_t largest = 0;
  for (const std::vector<int>& members : independent_subgames(game)) largest = std::max(largest, members.size());
  for (const MaximiserEngine& e : engines) {
    if (e.name == "milp" && largest > kAutoMilpAbove) return e;
  }
  return engines.front();
}

SolverEntry exact_solver(std::string name, std::string description, ExactObjective objective,
                         const std::vector<MaximiserEngine>& engines) {
  SolverEntry entry;
  entry.name = std::move(name);
  entry.description = std::move(description);
  entry.exact = true;
  entry.maximises = objective == ExactObjective::welfare ? Maximises::welfare : Maximises::potential;
  entry.profile_is_equilibrium = objective == ExactObjective::potential;
  const bool with_auto = objective == ExactObjective::welfare && engines.size() > 1;
  entry.options = engine_options(engines, with_auto);
  entry.entry = [objective, engines](const Game& game, const Options& options, const Hooks& hooks) {
    const std::string& chosen = options.values.get_string("engine");
    const MaximiserEngine* engine = nullptr;
    for (const MaximiserEngine& e : engines) {
      if (e.name == chosen) engine = &e;
    }
    if (chosen == "auto") engine = &auto_engine(game, engines, options.values);
    // An option of another engine would be silently ignored: refuse it by name.
    for (const MaximiserEngine& e : engines) {
      if (&e != engine && sets_an_option_of(e, options.values)) {
        for (const OptionSpec& o : e.options) {
          if (options.values.has(o.name) && options.values.all().at(o.name) != o.default_value) {
            throw InvalidInput(o.name, "is an option of engine " + e.name + ", not of engine " + chosen);
          }
        }
      }
    }
    StopWatch watch(options.limits, hooks.cancel);
    Maximum answer = engine->maximise(game, objective, options.values, watch);
    // The frontier's cap is the program's alone: say where else to go.
    if (answer.stop == StopReason::size_cap) {
      for (const MaximiserEngine& e : engines) {
        if (&e != engine) answer.message += " (--engine " + e.name + " has no such cap)";
      }
    }
    return to_result(answer, watch);
  };
  return entry;
}

}  // namespace

double trivial_bound(const Game& game, const std::vector<int>& members) {
  const double f_max = game.best_share(game.vehicle_count());
  double bound = 0;
  for (int i : members) bound += f_max * game.path_length(i);
  return bound;
}

Maximum maximise(const Game& game, ExactObjective objective, StopWatch& watch, const Profile* hint,
                 const DpSettings& settings) {
  // W and Phi add, per slot, what each member brings to the group already there:
  // (m+1) f(m+1) - m f(m) for W, r(m+1) - r(m) = f(m+1) for Phi.
  const std::vector<double>& marginal =
      game.marginals(objective == ExactObjective::welfare ? Objective::welfare : Objective::utility);
  // Known profiles, sub-game by sub-game the best of them: the incumbent that bounds the
  // program, and the answer for sub-games a limit stops. Best response gives an NE, which
  // for W often beats the cooperative sweep (that one freezes in pairs). They run under
  // the caller's watch, so its limits hold for them too.
  std::vector<Profile> known{sweep_dynamics(game, Objective::utility, watch).profile};
  if (objective == ExactObjective::welfare) known.push_back(sweep_dynamics(game, Objective::welfare, watch).profile);
  if (hint != nullptr) {
    game.check_profile(*hint);
    known.push_back(*hint);
  }
  Maximum out;
  out.profile = game.preferred_profile();
  out.proven = true;
  // A limit that stopped the dynamics stops the search before it starts.
  if (watch.should_stop()) {
    out.stop = watch.reason();
    out.message = watch.message();
  }
  std::size_t stored = 0;
  // Tabulated only when asked for: it refuses models without an exact form (InvalidInput).
  std::optional<ExactPayoffs> payoffs;
  ExactDecisions decisions;
  std::optional<ExactTies> ties;
  if (settings.exact_arithmetic)
    ties.emplace(ExactTies{payoffs.emplace(game), objective == ExactObjective::welfare, decisions});
  const int cap = std::min(settings.lanes_at_most, kMaxProgramFrontier);
  // Every maximiser keeps each vehicle where a move cannot raise the objective: the slots
  // where one certainly would are left out, which splits chains and narrows frontiers.
  // (Until the subgradient's patience was raised, narrowing was kept to where it made
  // the widest frontier a tenth narrower: on 100 trucks in alpha 1500, seed 6, it had
  // changed the prices' path for the worse. Measured again with patience 40 and group
  // moves, always narrowing is as fast or faster on the dense and hub-day sets.)
  const std::vector<SlotRange> windows =
      settings.narrow_windows
          ? admissible_windows(game, objective == ExactObjective::welfare ? Objective::welfare : Objective::utility)
          : action_ranges(game);
  for (const std::vector<int>& members : independent_subgames(game, windows)) {
    const std::vector<SlotRange> member_windows = windows_of(windows, members);
    std::vector<int> best = restrict_to(known.front(), members, member_windows);
    double bound = trivial_bound(game, members);
    bool solved = false;
    const FrontierWidth width = frontier_width(member_windows);
    if (width.width > cap) {
      if (out.stop == StopReason::none) {
        out.stop = StopReason::size_cap;
        out.message = frontier_message(game, members.size(), width, cap);
      }
    } else if (out.stop == StopReason::none) {
      std::string where;
      // The narrowest masks the frontier fits: one word is the fast common case.
      const int lanes = std::max(width.width, settings.lanes_at_least);
      const auto solve = lanes <= 64    ? solve_subgame<std::uint64_t>
                         : lanes <= 128 ? solve_subgame<WideMask<2>>
                                        : solve_subgame<WideMask<4>>;
      bound = solve(game, members, marginal, known, watch, stored, member_windows, settings, ties ? &*ties : nullptr,
                    best, solved, where);
      if (!solved) {
        out.stop = watch.reason();
        out.message = watch.message() + where;
      }
    }
    for (std::size_t k = 0; k < members.size(); ++k) out.profile[static_cast<std::size_t>(members[k])] = best[k];
    out.bound += bound;
    out.proven = out.proven && solved;
  }
  // The value is recomputed from scratch: the program's sum and the evaluation agree to
  // rounding, and the reported figure is the evaluation's.
  out.value = objective_of(game, out.profile, objective);
  if (out.proven) out.bound = std::max(out.bound, out.value);
  if (ties) {
    std::vector<int> everyone(static_cast<std::size_t>(game.vehicle_count()));
    for (std::size_t i = 0; i < everyone.size(); ++i) everyone[i] = static_cast<int>(i);
    out.report = std::make_shared<ExactMaximumReport>(
        decisions, exact_objective(game, *payoffs, everyone, out.profile, ties->welfare), ties->welfare);
  }
  return out;
}

MaximiserEngine dynamic_program_engine() {
  MaximiserEngine engine;
  engine.name = "dp";
  engine.description = "the bounded dynamic program";
  engine.options = {{"pricing-from",
                     "bound sub-games with more unbounded transitions than this by the Lagrangian relaxation too",
                     OptionSpec::Type::real,
                     kPricingFrom,
                     0,
                     1e300,
                     {}},
                    {"frontier-from",
                     "sub-games of at least this many vehicles are searched with lanes reused as windows close "
                     "(always above 64 vehicles; the answer is the same)",
                     OptionSpec::Type::integer,
                     static_cast<std::int64_t>(kMaxSubgameVehicles + 1),
                     0,
                     1e9,
                     {}},
                    {"arithmetic",
                     "tolerance: comparisons of the objective in doubles; exact: those within 1e-9 decided in "
                     "rationals of the file's decimals, so the profile maximises exactly (counted in "
                     "exact_arithmetic, with the exact value)",
                     OptionSpec::Type::choice,
                     std::string("tolerance"),
                     0,
                     0,
                     {"tolerance", "exact"}}};
  engine.maximise = [](const Game& game, ExactObjective objective, const OptionValues& values, StopWatch& watch) {
    DpSettings settings;
    settings.exact_arithmetic = values.get_string("arithmetic") == "exact";
    settings.pricing_from = values.get_real("pricing-from");
    settings.frontier_from = static_cast<int>(values.get_integer("frontier-from"));
    return maximise(game, objective, watch, nullptr, settings);
  };
  return engine;
}

SolverEntry optimum_solver(const std::vector<MaximiserEngine>& engines) {
  return exact_solver("optimum", "the social optimum W*, proven", ExactObjective::welfare, engines);
}

SolverEntry potential_max_solver(const std::vector<MaximiserEngine>& engines) {
  return exact_solver("potential-max", "a profile maximising the potential (an NE), proven", ExactObjective::potential,
                      engines);
}

}  // namespace platoon
