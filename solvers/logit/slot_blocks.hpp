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
  std::vector<double> reduced_;                       ///< the reduced system, dense, column-major
  std::vector<std::pair<int, int>> reduced_pattern_;  ///< its structural entries among the players
  SymbolicCache square_analysis_, bordered_analysis_;
  int declined_ = 0;
};

}  // namespace platoon
