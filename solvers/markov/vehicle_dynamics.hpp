#pragma once
/// The vehicle game's revision dynamics as Markov chains, solved exactly: random-order best
/// and better response (where play ends, with what probability, after how long), and
/// Blume's logit-response dynamics (stationary distribution and hitting times).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "solvers/markov/revision_chain.hpp"

namespace platoon {

/// How a revising vehicle chooses.
enum class RevisionRule {
  /// A uniformly random vehicle revises and takes its best response by SPEC §2's rule
  /// (tolerance, earliest near-best slot), or stays.
  best,
  /// A uniformly random improving (vehicle, slot) pair is taken.
  better,
};
/// "best", "better".
std::string to_string(RevisionRule rule);

/// The vehicle game's rule as a revision process (a GameState moved to each profile asked).
std::unique_ptr<RevisionProcess> revision_process(const Game& game, RevisionRule rule);

/// One profile where play can end, with the figures of SPEC §1.
struct EndPoint {
  Profile profile;
  double probability = 0;
  double welfare = 0;
  double potential = 0;
};

/// A sink of more than one profile: play cycles inside it for ever (never in a potential
/// game; the fleet game has them).
struct CyclingSink {
  std::vector<Profile> profiles;
  std::vector<double> stationary;  ///< the walk's stationary distribution inside, same order
  double probability = 0;          ///< of ending up here
  double welfare = 0;              ///< expected W and Phi under `stationary`
  double potential = 0;
};

/// Where random-order play from `start` ends.
struct EndDistribution {
  RevisionRule rule = RevisionRule::best;
  Profile start;
  std::int64_t reachable = 0;  ///< profiles reachable from the start (all of them when complete)
  bool complete = false;       ///< false: the state limit or a stop cut the exploration short
  StopReason stop = StopReason::none;
  std::string message;
  int components = 0;               ///< strongly connected components of the step graph
  int largest_component = 0;        ///< 1: every move raises the potential, the graph is acyclic
  std::vector<EndPoint> ends;       ///< every sink of one profile (a pure NE), by profile order of discovery
  std::vector<CyclingSink> cycles;  ///< sinks of more than one profile (none in a potential game)
  double expected_welfare = 0;      ///< at the end
  double expected_potential = 0;
  double expected_moves = 0;
  double expected_revisions = 0;  ///< steps of the chain: revisions under `best`, moves under `better`
  /// P(play ends at a potential maximiser), when the maximum of Phi is known.
  std::optional<double> potential_max_probability;
  std::optional<double> potential_max;  ///< max Phi over all profiles, when proven
  /// The end with the largest probability (the earliest found among equal ones).
  const EndPoint* most_likely() const;
};

/// Explores the chain from `start` (at most `max_states` profiles) and absorbs it. When
/// `potential_max` is given, also the probability of ending at a maximiser of Phi.
EndDistribution end_distribution(const Game& game, const Profile& start, RevisionRule rule, std::int64_t max_states,
                                 std::optional<double> potential_max, StopWatch& watch);
/// The same for any revision process over the game's profiles (players other than single
/// vehicles revise by their own rule); `rule` is only reported.
EndDistribution end_distribution(const Game& game, RevisionProcess& process, const Profile& start, RevisionRule rule,
                                 std::int64_t max_states, std::optional<double> potential_max, StopWatch& watch);

/// How the logit-response chain is solved.
enum class LogitMethod {
  automatic,  ///< reversible, and lu where detailed balance fails
  /// UMFPACK: the stationary distribution from (I - P)^T pi = 0 with sum pi = 1, the hitting
  /// times from (I - Q) h = 1. Needs nothing of the chain; its fill grows fast with the
  /// profile space (a product of complete graphs): 3,125 profiles (5 vehicles x 5
  /// slots) take seconds, 67,500 would need 66 GB.
  lu,
  /// Detailed balance: pi along a spanning tree, certified on every edge (a chain without
  /// it is not reversible and gets no figures); hitting times by conjugate gradients on the
  /// symmetrised system. Memory linear in the transitions.
  reversible,
};

/// How a hitting time was computed.
enum class HittingSolver {
  none,       ///< the start is a maximiser
  lu,         ///< UMFPACK (method lu)
  reduction,  ///< state reduction, dense, up to kReductionStates non-maximisers: exact to rounding at any beta
  conjugate_gradients,  ///< beyond that: with an estimate of its error
};
/// "none", "lu", "state-reduction", "conjugate-gradients".
std::string to_string(HittingSolver solver);
/// Most non-maximisers whose hitting times the reversible method reduces exactly (a dense
/// m x m table: 50 MB, a few seconds).
inline constexpr std::size_t kReductionStates = 2'500;
/// "auto", "lu", "reversible".
std::string to_string(LogitMethod method);
/// Conjugate gradients (the reversible method's hitting times past kReductionStates) stop at this relative residual, or
/// give up after this many steps.
inline constexpr double kConjugateGradientTolerance = 1e-14;
/// Largest estimated relative error of a hitting time that is reported.
inline constexpr double kMaxHittingError = 1e-6;
inline constexpr std::int64_t kMaxConjugateGradientSteps = 200'000;

/// Blume's logit-response dynamics at noise beta: a uniformly random vehicle revises and
/// takes slot a with probability proportional to exp(beta u_i(a, s_-i)).
struct LogitPoint {
  double beta = 0;
  double expected_welfare = 0;  ///< under the stationary distribution
  double expected_potential = 0;
  double maximiser_probability = 0;  ///< stationary mass on the potential maximisers
  double hitting_time = 0;           ///< expected steps from the start to a potential maximiser
  /// max over profiles of |pi(s) - exp(beta Phi(s)) / Z|: the chain against the closed form
  /// of an exact potential game.
  double closed_form_gap = 0;
  /// UMFPACK's reciprocal condition estimates of the two solves (1 when none was needed).
  double stationary_rcond = 1, hitting_rcond = 1;
  /// Whether the figures of each solve can be trusted to about 1e-6: the condition estimate
  /// is at least kMinRcond and the answer has the right sign. At large beta the chain's
  /// time scales part by more than double precision resolves.
  bool stationary_accurate = true, hitting_accurate = true;
  LogitMethod method = LogitMethod::lu;  ///< the one used
  HittingSolver hitting_solver = HittingSolver::none;
  double balance_gap = 0;       ///< reversible: worst |log detailed-balance ratio|
  std::int64_t iterations = 0;  ///< reversible: conjugate gradient steps
  double hitting_residual = 0;  ///< reversible: their final relative residual
  /// reversible: the hitting time's estimated relative error (condition estimate of the
  /// steps x residual x how small the start's entry is against the whole solution)
  double hitting_error = 0;
  std::vector<double> stationary;  ///< by profile number (kept only when asked)
};

/// Below this reciprocal condition estimate an LU solve's figures are not reported. UMFPACK's
/// estimate (smallest over largest pivot) is optimistic: in the tests an estimate of 4e-8
/// went with errors of 1e-4.
inline constexpr double kMinRcond = 1e-5;

struct LogitDynamics {
  std::int64_t profiles = 0;     ///< every profile of the game (the chain's states)
  std::int64_t transitions = 0;  ///< non-zero entries of the transition matrix
  Profile start;
  double potential_max = 0;
  std::vector<std::int64_t> maximisers;  ///< profile numbers within kTolerance of max Phi
  std::vector<LogitPoint> points;        ///< one per beta solved, in the order asked
  StopReason stop = StopReason::none;    ///< a limit stopped it before every beta was solved
  std::string message;
  /// Profile number k: vehicle 0's slot varies fastest, each over its own window.
  Profile profile(std::int64_t k) const;
  std::vector<int> first_slots, action_counts;
};

/// The profile space of `game`, or nullopt when it exceeds `max_profiles`.
std::optional<std::int64_t> profile_count(const Game& game, std::int64_t max_profiles);

/// Builds the chain over all profiles and solves it at each beta with UMFPACK. Stops (with
/// the betas solved so far; `stop` and `message` say why) when the profile space exceeds
/// `max_profiles` (size_cap), when the utility table or a factorisation would pass the
/// watch's memory limit (memory_limit, by UMFPACK's own estimate before it allocates), or
/// when the watch says stop. InvalidInput naming `beta` when a chain is numerically
/// reducible (its smallest probabilities underflow).
struct LogitSettings {
  std::int64_t max_profiles = 10'000'000;
  LogitMethod method = LogitMethod::automatic;
  bool keep_stationary = false;  ///< keep each beta's pi in its point
  /// reversible: most non-maximisers for state reduction (conjugate gradients beyond)
  std::size_t reduction_states = kReductionStates;
};
LogitDynamics logit_dynamics(const Game& game, const Profile& start, const std::vector<double>& betas,
                             const LogitSettings& settings, StopWatch& watch);

}  // namespace platoon
