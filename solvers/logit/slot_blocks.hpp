#pragma once
/// The logit equations' Jacobian solved through its structure. In the log-probabilities y
/// the rows of the slot equations couple only entries of one slot (a vehicle's utility of
/// slot s depends on the others' probabilities of s alone), so that part is block diagonal,
/// one dense block per slot; the normalisers c and lambda couple the blocks. Eliminating
/// y block by block (dense LU, LAPACK) leaves a system in c and lambda alone: one unknown
/// per vehicle, solved by dense LU when small and by UMFPACK otherwise. On dense games this
/// does the work UMFPACK's general sparse LU spends most of its time assembling.

#include <cstddef>
#include <utility>
#include <vector>

#include "model/mixed_profile.hpp"
#include "solvers/markov/sparse_lu.hpp"

namespace platoon {

/// Calls visit(row, column, value) for every entry of the Jacobian of H(y, c, lambda)
/// (logit_path.cpp) at probabilities p with the slopes MixedGame::expected_utilities
/// gives: rows 0..n-1 the slot equations, n + i player i's normaliser, columns y then c
/// then, when `u` is given, lambda (column n + players, entries -u). The one statement of
/// the entries, for the matrix UMFPACK factorises and the residual check alike.
template <class Visit>
void for_each_jacobian_entry(const MixedGame& mixed, const std::vector<int>& owner, double lambda,
                             const std::vector<double>& p, const std::vector<double>& slopes,
                             const std::vector<double>* u, Visit&& visit) {
  const int n = mixed.size();
  const int lambda_column = n + mixed.players();
  for (int k = 0; k < n; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    visit(k, k, 1.0);
    visit(k, n + owner[kk], 1.0);
    if (u != nullptr) visit(k, lambda_column, -(*u)[kk]);
    visit(n + owner[kk], k, p[kk]);
  }
  const std::vector<SlotPair>& pairs = mixed.slot_pairs();
  for (std::size_t e = 0; e < pairs.size(); ++e) {
    const SlotPair pair = pairs[e];
    visit(pair.first, pair.second, -lambda * slopes[e] * p[static_cast<std::size_t>(pair.second)]);
    visit(pair.second, pair.first, -lambda * slopes[e] * p[static_cast<std::size_t>(pair.first)]);
  }
}

/// The Jacobian of H(y, c, lambda) (logit_path.cpp): rows y_k - lambda u_k + c_owner(k)
/// (k over the flat slots) and sum_k exp(y_k) - 1 (per player), unknowns y, c and, when
/// bordered, lambda, with one more row t. Not shared between threads.
class SlotBlockSolver {
 public:
  SlotBlockSolver(const MixedGame& mixed, const std::vector<int>& owner);

  /// Factorises the slot blocks I - lambda (slope p) at the point (p, slopes as
  /// MixedGame::expected_utilities gives them). False when a block is singular: the
  /// caller solves the whole system another way.
  bool factor(double lambda, const std::vector<double>& p, const std::vector<double>& slopes);

  /// Solves J x = b at the factorised point: square (u and t null; x and b of length
  /// n + players) or bordered with the lambda column -u and the row t (length n +
  /// players + 1). False when the reduced system is singular or the answer's componentwise
  /// backward error is above 1e-12 (a nearly singular block): the caller solves another
  /// way. Throws SparseTooLarge as SparseMatrix::solve.
  bool solve(const std::vector<double>* u, const std::vector<double>* t, const std::vector<double>& b,
             std::vector<double>& x, std::size_t max_bytes);

  /// Solves that fell back (singular or inaccurate), for the tests.
  int declined() const { return declined_; }

  /// How the reduced system in (c, lambda) is solved: `automatic` picks dense LU up to
  /// 200 unknowns, banded LU where the players in time order meet only near neighbours
  /// (a chain), UMFPACK otherwise; the others force one way (the tests compare them).
  enum class Reduced { automatic, dense, banded, sparse };
  void set_reduced(Reduced way) { forced_ = way; }
  /// The half bandwidth of the reduced system with the players in order of first slot.
  int bandwidth() const { return band_; }
  /// Banded answers the check refused (a nearly singular S), solved again by LU.
  int band_declined() const { return band_declined_; }
  /// The sign of the determinant of the whole system (bordered or square) at the last
  /// solve that succeeded: +1 or -1, 0 where it is not known (UMFPACK could not tell).
  int determinant_sign() const { return determinant_sign_; }

 private:
  struct Block {
    std::vector<int> members;     ///< flat indices k, ascending
    std::vector<int> pairs;       ///< indices into MixedGame::slot_pairs() within this block
    std::vector<double> inverse;  ///< the factorised block's inverse, column-major
  };
  const MixedGame& mixed_;
  const std::vector<int>& owner_;
  int n_, players_;
  std::vector<Block> blocks_;
  std::vector<int> position_;  ///< per flat k, its place in its block
  double lambda_ = 0;
  const std::vector<double>* p_ = nullptr;
  const std::vector<double>* slopes_ = nullptr;
  /// The reduced system [S g; h^T delta] (g, h, delta only when bordered) and its right
  /// side f, phi: S on its pattern, the rest dense.
  struct ReducedSystem {
    std::vector<double> s;  ///< per entry of reduced_pattern_
    std::vector<double> g, h, rhs;
    double delta = 0;
  };
  bool solve_dense(bool bordered, std::vector<double>& cl);
  bool solve_banded(bool bordered, std::vector<double>& cl);
  bool solve_sparse(bool bordered, std::vector<double>& cl, std::size_t max_bytes);
  /// x from the reduced answer, then each row's backward error against the whole system.
  bool back_substitute(const std::vector<double>* u, const std::vector<double>* t, const std::vector<double>& b,
                       const std::vector<double>& z, const std::vector<double>& w, const std::vector<double>& cl,
                       std::vector<double>& x) const;

  std::vector<std::pair<int, int>> reduced_pattern_;  ///< S's structural entries (row, column), sorted
  std::vector<std::vector<int>> block_entries_;       ///< per block, [c k + a]: S's entry of (owner a, owner c)
  std::vector<int> band_order_;                       ///< per player, its place by first slot
  int band_ = 0;
  ReducedSystem reduced_;
  std::vector<double> dense_, band_storage_;
  std::vector<int> pivots_;
  SymbolicCache square_analysis_, bordered_analysis_;
  Reduced forced_ = Reduced::automatic;
  int declined_ = 0, band_declined_ = 0;
  int block_sign_ = 1;        ///< sign of the product of the slot blocks' determinants
  int reduced_sign_ = 0;      ///< sign of the reduced system's determinant, by the last way
  int determinant_sign_ = 0;  ///< the whole system's, at the last solve that succeeded
  /// det J = det B det(Schur complement in (c, lambda)); the reduced system's players' rows
  /// are that complement's negated (E^T D B^-1 E for 0 - E^T D B^-1 E), hence (-1)^players.
  int whole_sign() const { return block_sign_ * (players_ % 2 == 1 ? -1 : 1) * reduced_sign_; }
};

}  // namespace platoon
