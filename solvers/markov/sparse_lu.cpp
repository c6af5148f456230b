#include "solvers/markov/sparse_lu.hpp"

#include <suitesparse/umfpack.h>

#include <malloc.h>

#include <algorithm>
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

/// UMFPACK allocates and frees its factors' workspace at every factorisation. glibc
/// returns such blocks to the kernel as they are freed (mmap above 128 KiB, heap trimming
/// above 128 KiB free at the top), so a path of thousands of small factorisations spent
/// four fifths of its time in page faults and TLB flushes (measured: 2.9 s against 0.45 s
/// for the 20-vehicle branch). Keeping up to 64 MiB of freed heap and serving blocks below
/// 32 MiB from it ends that; larger blocks still go back at once.
void keep_freed_memory() {
  static const bool done = [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
    mallopt(M_TOP_PAD, 16 << 20);
    return true;
  }();
  (void)done;
}

}  // namespace

SymbolicCache::~SymbolicCache() {
  if (symbolic_ != nullptr) umfpack_dl_free_symbolic(&symbolic_);
}

std::vector<double> SparseMatrix::solve(const std::vector<double>& b, std::size_t max_bytes, double* rcond,
                                        SymbolicCache* cache, int* determinant_sign) const {
  keep_freed_memory();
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
  // triplet_to_col leaves room for the duplicates it summed: the pattern is ap's extent.
  ai.resize(static_cast<std::size_t>(ap.back()));

  double control[UMFPACK_CONTROL];
  double info[UMFPACK_INFO];
  umfpack_dl_defaults(control);
  std::unique_ptr<void, SymbolicDeleter> owned;
  void* symbolic = nullptr;
  double peak = 0;
  const auto same_pattern = [&] {
    return cache->symbolic_ != nullptr &&
           std::equal(ap.begin(), ap.end(), cache->columns_.begin(), cache->columns_.end()) &&
           std::equal(ai.begin(), ai.end(), cache->rows_.begin(), cache->rows_.end());
  };
  if (cache != nullptr && same_pattern()) {
    symbolic = cache->symbolic_;
    peak = cache->peak_bytes_;
  } else {
    void* raw = nullptr;
    status = umfpack_dl_symbolic(n, n, ap.data(), ai.data(), ax.data(), &raw, control, info);
    owned.reset(raw);
    if (status != UMFPACK_OK)
      throw std::runtime_error(umfpack_failure("symbolic analysis", static_cast<double>(status)));
    symbolic = raw;
    peak = info[UMFPACK_PEAK_MEMORY_ESTIMATE] * info[UMFPACK_SIZE_OF_UNIT];
    if (cache != nullptr) {
      if (cache->symbolic_ != nullptr) umfpack_dl_free_symbolic(&cache->symbolic_);
      cache->symbolic_ = owned.release();
      cache->columns_.assign(ap.begin(), ap.end());
      cache->rows_.assign(ai.begin(), ai.end());
      cache->peak_bytes_ = peak;
      ++cache->analyses_;
    }
  }
  // The factorisation's fill is known before it is allocated: refuse rather than page.
  if (peak > static_cast<double>(max_bytes)) {
    throw SparseTooLarge("the sparse LU of " + std::to_string(n) + " unknowns would need about " +
                         std::to_string(static_cast<long long>(peak / (1 << 20))) + " MiB (limit " +
                         std::to_string(max_bytes >> 20) + " MiB)");
  }
  void* raw = nullptr;
  status = umfpack_dl_numeric(ap.data(), ai.data(), ax.data(), symbolic, &raw, control, info);
  std::unique_ptr<void, NumericDeleter> numeric(raw);
  if (status == UMFPACK_WARNING_singular_matrix) throw std::runtime_error("UMFPACK: the matrix is singular");
  if (status == UMFPACK_ERROR_out_of_memory) throw SparseTooLarge("UMFPACK ran out of memory in the factorisation");
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("factorisation", static_cast<double>(status)));
  if (rcond != nullptr) *rcond = info[UMFPACK_RCOND];
  if (determinant_sign != nullptr) {
    double mantissa = 0, exponent = 0;
    const Index got = umfpack_dl_get_determinant(&mantissa, &exponent, numeric.get(), info);
    *determinant_sign = got == UMFPACK_OK && mantissa != 0 ? (mantissa > 0 ? 1 : -1) : 0;
  }
  std::vector<double> x(static_cast<std::size_t>(n));
  status =
      umfpack_dl_solve(UMFPACK_A, ap.data(), ai.data(), ax.data(), x.data(), b.data(), numeric.get(), control, info);
  if (status != UMFPACK_OK) throw std::runtime_error(umfpack_failure("solve", static_cast<double>(status)));
  return x;
}

}  // namespace platoon
