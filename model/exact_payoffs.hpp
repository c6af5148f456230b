#pragma once
/// The game's payoffs as exact rationals of the instance's decimal numbers, for tools
/// that decide equilibria exactly (Gambit): in doubles 0.005 * 600 and 2.5e-5 * 120000
/// differ in the last place, as rationals both are 3.

#include <boost/multiprecision/cpp_int.hpp>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "model/game.hpp"

namespace platoon {

using Rational = boost::multiprecision::cpp_rational;

/// The decimal a double was read from, exactly: its shortest text that reads back as the
/// same double (1e-3 is 1/1000, not the binary fraction nearest to it). For every number
/// written with at most 15 significant digits that is the file's own decimal.
Rational decimal_value(double x);

/// "a/b" in lowest terms, or "a" when b = 1: the form Gambit's .nfg reader takes.
std::string rational_text(const Rational& r);

/// Every vehicle's utility terms, tabulated once as rationals: u_i(s) is the sum over
/// its path's edges e of saving(e, n_e(s)) less deviation(i, s_i). Supports the models
/// of saving_model.hpp and deviation_cost.hpp; a new model adds its exact form in
/// exact_payoffs.cpp (until then the constructor names it in an InvalidInput).
class ExactPayoffs {
 public:
  explicit ExactPayoffs(const Game& game);
  /// d(e) f(n) for 1 <= n <= N, exactly.
  const Rational& saving(int edge, int n) const {
    return saving_[static_cast<std::size_t>(edge) * row_ + static_cast<std::size_t>(n)];
  }
  /// beta_i at slot, exactly (the slot's time and the preferred time as decimals).
  const Rational& deviation(int i, int slot) const {
    return deviation_[static_cast<std::size_t>(i)]
                     [static_cast<std::size_t>(slot - first_slot_[static_cast<std::size_t>(i)])];
  }

 private:
  std::size_t row_ = 0;
  std::vector<Rational> saving_;
  std::vector<std::vector<Rational>> deviation_;
  std::vector<int> first_slot_;
};

/// Vehicle i's value of `slot` with the others at `profile`, exactly: u_i for
/// Objective::utility, its marginal welfare (SPEC's h for W) for Objective::welfare.
Rational exact_value(const Game& game, const ExactPayoffs& exact, const Profile& profile, int i, int slot,
                     Objective objective);

/// What the vehicles `group` leaving together at `slot` add to W (`welfare`) or else to
/// Phi, exactly: per edge with n of them on it n f(n) d(e) for W, (f(1) + ... + f(n)) d(e)
/// for Phi, less their deviation costs. A profile's W and Phi are the sums over its slots.
Rational exact_group_value(const Game& game, const ExactPayoffs& exact, std::span<const int> group, int slot,
                           bool welfare);
/// W (`welfare`) or Phi of `vehicles` leaving at `slots` (the same order), the others
/// left out, exactly: the sum of exact_group_value over the slots they take.
Rational exact_objective(const Game& game, const ExactPayoffs& exact, std::span<const int> vehicles,
                         std::span<const int> slots, bool welfare);

/// What the arithmetic `exact` of a solver did: `decisions` made, `fallbacks` among them
/// that the doubles could not settle (within 1e-9) and rationals did, and `dropped`
/// answers that were right only within the tolerance.
struct ExactDecisions {
  std::int64_t decisions = 0;
  std::int64_t fallbacks = 0;
  std::int64_t dropped = 0;
};

}  // namespace platoon
