#include "solvers/markov/sparse_lu.hpp"

#include <suitesparse/umfpack.h>

#include <memory>

namespace platoon {
namespace {

using Index = SuiteSparse_long;

std::string umfpack_failure(const char* step, double status) {
  return std::string("UMFPACK ") + step + " failed (status " + std::to_string(static_cast<int>(status)) + ")";
}

struct SymbolicDeleter {
  void operator()(void* p) const { umfpack_dl_free_symbolic(&p); }
};
struct NumericDeleter {
  void operator()(void* p) const { umfpack_dl_free_numeric(&p); }
};

}  // namespace

std::vector<double> SparseMatrix::solve(const std::vector<double>& b, std::size_t max_bytes, double* rcond) const {
  const Index n = n_;
  const auto nz = static_cast<Index>(values_.size());
  std::vector<Index> ti(rows_.begin(), rows_.end()), tj(columns_.begin(), columns_.end());
  std::vector<Index> ap(static_cast<std::size_t>(n) + 1), ai(values_.size());
  std::vector<double> ax(values_.size());
  Index status = umfpack_dl_triplet_to_col(n, n, nz, ti.data(), tj.data(), values_.data(), ap.data(), ai.data(),
                                           ax.data(), nullptr);
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("triplet_to_col", static_cast<double>(status)));
  ti = {};
  tj = {};

  double control[UMFPACK_CONTROL];
  double info[UMFPACK_INFO];
  umfpack_dl_defaults(control);
  void* raw = nullptr;
  status = umfpack_dl_symbolic(n, n, ap.data(), ai.data(), ax.data(), &raw, control, info);
  std::unique_ptr<void, SymbolicDeleter> symbolic(raw);
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("symbolic analysis", static_cast<double>(status)));
  // The factorisation's fill is known before it is allocated: refuse rather than page.
  const double peak = info[UMFPACK_PEAK_MEMORY_ESTIMATE] * info[UMFPACK_SIZE_OF_UNIT];
  if (peak > static_cast<double>(max_bytes)) {
    throw SparseTooLarge("the sparse LU of " + std::to_string(n) + " unknowns would need about " +
                         std::to_string(static_cast<long long>(peak / (1 << 20))) + " MiB (limit " +
                         std::to_string(max_bytes >> 20) + " MiB)");
  }
  raw = nullptr;
  status = umfpack_dl_numeric(ap.data(), ai.data(), ax.data(), symbolic.get(), &raw, control, info);
  std::unique_ptr<void, NumericDeleter> numeric(raw);
  if (status == UMFPACK_WARNING_singular_matrix) throw std::runtime_error("UMFPACK: the matrix is singular");
  if (status == UMFPACK_ERROR_out_of_memory) throw SparseTooLarge("UMFPACK ran out of memory in the factorisation");
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("factorisation", static_cast<double>(status)));
  if (rcond != nullptr) *rcond = info[UMFPACK_RCOND];
  std::vector<double> x(static_cast<std::size_t>(n));
  status =
      umfpack_dl_solve(UMFPACK_A, ap.data(), ai.data(), ax.data(), x.data(), b.data(), numeric.get(), control, info);
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("solve", static_cast<double>(status)));
  return x;
}

}  // namespace platoon
