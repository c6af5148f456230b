#pragma once
/// A revision process (who may move where, with what probability per step) explored from
/// a start profile into a finite Markov chain, and the chain's absorption analysis: its
/// strongly connected components, the sink components where play ends, the probability of
/// ending in each and the expected number of steps and moves before that. Knows no game:
/// the vehicle game's rules (revision_rules.hpp), a fleet game or a hand-built table all
/// describe themselves through RevisionProcess.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "model/game.hpp"
#include "solvers/solver.hpp"

namespace platoon {

/// The profiles one step can reach from a profile, other than staying, each with its
/// probability; staying has the rest. Profiles are stored flat, `width` slots each.
class StepList {
 public:
  explicit StepList(int width) : width_(width) {}
  void clear() {
    slots_.clear();
    probabilities_.clear();
    wanted_ = 0;
  }
  /// Stores at most `bytes` of profiles: a state of many movers in a game of many vehicles
  /// would otherwise copy the whole profile once per mover (60,000 trucks: 15 GB) before
  /// any limit is looked at. Past it the list keeps counting what it was asked to hold.
  void cap_bytes(std::size_t bytes) { cap_ = bytes; }
  /// True when a step was refused for the cap (the list is then incomplete).
  bool over() const { return wanted_ > cap_; }
  /// The bytes the steps asked for, stored or not.
  std::size_t wanted_bytes() const { return wanted_; }
  /// Adds the profile `from` with vehicle i moved to `slot`.
  void add_move(std::span<const int> from, int i, int slot, double probability);
  /// Adds any profile (fleet moves change several slots at once).
  void add(std::span<const int> to, double probability);
  std::size_t size() const { return probabilities_.size(); }
  std::span<const int> profile(std::size_t k) const {
    return {slots_.data() + k * static_cast<std::size_t>(width_), static_cast<std::size_t>(width_)};
  }
  double probability(std::size_t k) const { return probabilities_[k]; }

 private:
  /// Whether one more profile fits under the cap (counting it either way).
  bool room() {
    wanted_ += static_cast<std::size_t>(width_) * sizeof(int);
    return wanted_ <= cap_;
  }

  int width_;
  std::vector<int> slots_;
  std::vector<double> probabilities_;
  std::size_t cap_ = static_cast<std::size_t>(-1);
  std::size_t wanted_ = 0;
};

/// A rule of revision: from a profile, the steps out of it. Must give every profile the same
/// steps each time it is asked (the chain is time-homogeneous).
class RevisionProcess {
 public:
  virtual ~RevisionProcess() = default;
  /// Slots per profile (one per vehicle).
  virtual int width() const = 0;
  virtual void steps(std::span<const int> from, StepList& out) = 0;
};

/// The reachable part of a revision process: states in discovery order (state 0 is the
/// start), the steps between different states in compressed rows, and each state's
/// probability of leaving (the sum of its steps; staying has the rest, and 1 - stay would
/// lose a small leaving probability to rounding).
struct RevisionChain {
  int width = 0;
  std::vector<int> slots;               ///< state s's profile at [s * width, (s + 1) * width)
  std::vector<std::int64_t> row_start;  ///< states + 1 offsets into target / probability
  std::vector<int> target;
  std::vector<double> probability;
  std::vector<double> leave;
  /// False when the state limit or a stop of the watch cut the exploration short.
  bool complete = true;
  StopReason stop = StopReason::none;

  /// States expanded (all of them when complete).
  int states() const { return static_cast<int>(leave.size()); }
  /// States found, expanded or not: more than states() when the exploration was cut short.
  std::int64_t stored() const {
    return width > 0 ? static_cast<std::int64_t>(slots.size() / static_cast<std::size_t>(width)) : states();
  }
  std::span<const int> profile(int s) const {
    return {slots.data() + static_cast<std::size_t>(s) * static_cast<std::size_t>(width),
            static_cast<std::size_t>(width)};
  }
  Profile profile_copy(int s) const {
    const std::span<const int> p = profile(s);
    return {p.begin(), p.end()};
  }
};

/// Breadth-first exploration from `start`. Stops (complete false, stop size_cap) once more
/// than `max_states` states are found, or when `watch` says stop (one node per state).
RevisionChain explore(RevisionProcess& process, const Profile& start, std::int64_t max_states, StopWatch& watch);

/// A sink component of the chain: a set of states play never leaves once inside.
struct SinkComponent {
  std::vector<int> states;         ///< ascending state numbers
  std::vector<double> stationary;  ///< the chain's stationary distribution inside, same order
  double probability = 0;          ///< of ending here from the start
};

/// Where play from state 0 ends, and how long it takes.
struct Absorption {
  std::vector<SinkComponent> sinks;  ///< in order of their first state
  int components = 0;                ///< strongly connected components of the step graph
  int largest_component = 0;         ///< states in the largest one (1 when the graph is acyclic)
  double expected_steps = 0;         ///< steps (staying included) until a sink is entered
  double expected_moves = 0;         ///< steps that change the profile, until then
};

/// Absorption analysis of a complete chain: the step graph's strongly connected components
/// (Boost.Graph), then mass pushed forward from the start through the components in
/// topological order. A component of one state is passed in closed form; a larger one
/// (only where revisions can cycle) by a sparse solve of its expected visits, and a sink of
/// more than one state by a sparse solve of its stationary distribution (UMFPACK).
Absorption absorb(const RevisionChain& chain);

}  // namespace platoon
