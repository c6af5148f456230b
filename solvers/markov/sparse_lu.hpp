#pragma once
/// Square sparse linear systems, solved by SuiteSparse UMFPACK (a sparse LU with fill-
/// reducing ordering). The one place the Markov chain code meets UMFPACK.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace platoon {

/// A system too large for the memory it may use: UMFPACK's own estimate of its peak, read
/// after the symbolic analysis, before the factorisation allocates it.
class SparseTooLarge : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// UMFPACK's symbolic analysis (the fill-reducing ordering) of the last pattern solved
/// with it: a sequence of systems with one pattern and new values (Newton's, along a
/// path) analyses it once. Not shared between threads.
class SymbolicCache {
 public:
  SymbolicCache() = default;
  SymbolicCache(const SymbolicCache&) = delete;
  SymbolicCache& operator=(const SymbolicCache&) = delete;
  ~SymbolicCache();
  int analyses() const { return analyses_; }

 private:
  friend class SparseMatrix;
  std::vector<std::int64_t> columns_, rows_;  ///< the pattern analysed, compressed columns
  void* symbolic_ = nullptr;
  double peak_bytes_ = 0;
  int analyses_ = 0;
};

/// A square matrix as (row, column, value) entries; duplicates are summed.
class SparseMatrix {
 public:
  explicit SparseMatrix(std::int64_t n) : n_(n) {}
  void add(std::int64_t row, std::int64_t column, double value) {
    rows_.push_back(row);
    columns_.push_back(column);
    values_.push_back(value);
  }
  std::int64_t size() const { return n_; }
  std::size_t entries() const { return values_.size(); }
  /// Solves A x = b. Throws SparseTooLarge when UMFPACK estimates more than `max_bytes`,
  /// std::runtime_error when the matrix is singular or UMFPACK fails otherwise. `rcond`,
  /// when given, receives UMFPACK's estimate of the reciprocal condition number (smallest
  /// over largest pivot magnitude): near 1e-16, the answer has no correct digit left.
  /// With `cache`, the analysis is reused when the pattern is the cached one.
  /// With `determinant_sign`, the sign of det A (+1 or -1; 0 where UMFPACK cannot tell).
  std::vector<double> solve(const std::vector<double>& b, std::size_t max_bytes, double* rcond = nullptr,
                            SymbolicCache* cache = nullptr, int* determinant_sign = nullptr) const;

 private:
  std::int64_t n_;
  std::vector<std::int64_t> rows_, columns_;
  std::vector<double> values_;
};

}  // namespace platoon
