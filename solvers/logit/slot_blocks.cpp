#include "solvers/logit/slot_blocks.hpp"

#include <algorithm>
#include <cmath>
#include <map>

extern "C" {
void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);
void dgetri_(const int* n, double* a, const int* lda, const int* ipiv, double* work, const int* lwork, int* info);
void dgetrs_(const char* trans, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t trans_length);
}

namespace platoon {
namespace {

std::size_t at(int k) { return static_cast<std::size_t>(k); }

/// Reduced systems up to this many unknowns are solved dense; larger ones (long chains,
/// whose vehicles meet few others) by UMFPACK.
constexpr int kDenseReduced = 200;
/// Above this many players the dense reduced system would not fit comfortably in memory.
constexpr int kMostPlayers = 4000;
/// The largest componentwise backward error accepted.
constexpr double kBackwardError = 1e-12;

/// Blocks up to this size are inverted here: on a long chain the blocks hold a handful of
/// vehicles each, and LAPACK's calls (dgetrf, then dgetri with its workspace and triangular
/// inverse) cost several times the arithmetic of so small a matrix.
constexpr int kSmallBlock = 16;

/// Inverts the k x k matrix `a` (column-major) in place by Gauss-Jordan elimination with
/// partial pivoting on [A | I]; false on a zero pivot, as dgetrf reports a singular block.
bool invert_small(std::vector<double>& a, int k, std::vector<double>& work) {
  const std::size_t n = at(k), w = 2 * n;
  work.assign(n * w, 0.0);  // row-major [A | I]
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < n; ++c) work[r * w + c] = a[c * n + r];
    work[r * w + n + r] = 1;
  }
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t pivot = c;
    for (std::size_t r = c + 1; r < n; ++r) {
      if (std::abs(work[r * w + c]) > std::abs(work[pivot * w + c])) pivot = r;
    }
    if (!(work[pivot * w + c] != 0)) return false;
    if (pivot != c)
      std::swap_ranges(work.begin() + static_cast<std::ptrdiff_t>(pivot * w),
                       work.begin() + static_cast<std::ptrdiff_t>(pivot * w + w),
                       work.begin() + static_cast<std::ptrdiff_t>(c * w));
    double* row = work.data() + c * w;
    const double inverse = 1 / row[c];
    for (std::size_t j = c; j < w; ++j) row[j] *= inverse;
    for (std::size_t r = 0; r < n; ++r) {
      if (r == c) continue;
      double* other = work.data() + r * w;
      const double factor = other[c];
      if (factor == 0) continue;
      for (std::size_t j = c; j < w; ++j) other[j] -= factor * row[j];
    }
  }
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < n; ++c) a[c * n + r] = work[r * w + n + c];
  }
  return true;
}

}  // namespace

SlotBlockSolver::SlotBlockSolver(const MixedGame& mixed, const std::vector<int>& owner)
    : mixed_(mixed), owner_(owner), n_(mixed.size()), players_(mixed.players()) {
  std::map<int, int> block_of_slot;
  position_.resize(at(n_));
  for (int i = 0; i < players_; ++i) {
    for (int a = 0; a < mixed.action_count(i); ++a) {
      const int slot = mixed.first_slot(i) + a;
      auto [it, fresh] = block_of_slot.emplace(slot, static_cast<int>(blocks_.size()));
      if (fresh) blocks_.emplace_back();
      Block& block = blocks_[at(it->second)];
      const int k = mixed.offset(i) + a;
      position_[at(k)] = static_cast<int>(block.members.size());
      block.members.push_back(k);
    }
  }
  // Both indices of a pair are the same slot's: its block is the first's.
  std::vector<int> block_of_index(at(n_));
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    for (int k : blocks_[b].members) block_of_index[at(k)] = static_cast<int>(b);
  }
  const std::vector<SlotPair>& pairs = mixed.slot_pairs();
  for (std::size_t e = 0; e < pairs.size(); ++e) {
    blocks_[at(block_of_index[at(pairs[e].first)])].pairs.push_back(static_cast<int>(e));
  }
  // The reduced system's pattern: players meeting in some block (and each with itself).
  std::vector<std::pair<int, int>> pattern;
  for (const Block& block : blocks_) {
    for (int a : block.members) {
      for (int c : block.members) pattern.emplace_back(owner[at(a)], owner[at(c)]);
    }
  }
  std::sort(pattern.begin(), pattern.end());
  pattern.erase(std::unique(pattern.begin(), pattern.end()), pattern.end());
  reduced_pattern_ = std::move(pattern);
}

bool SlotBlockSolver::factor(double lambda, const std::vector<double>& p, const std::vector<double>& slopes) {
  lambda_ = lambda;
  p_ = &p;
  slopes_ = &slopes;
  if (players_ > kMostPlayers) return false;
  const std::vector<SlotPair>& pairs = mixed_.slot_pairs();
  std::vector<int> pivots;
  std::vector<double> work;
  for (Block& block : blocks_) {
    const int k = static_cast<int>(block.members.size());
    std::vector<double>& a = block.inverse;
    a.assign(at(k) * at(k), 0.0);
    for (int d = 0; d < k; ++d) a[at(d) * at(k) + at(d)] = 1;
    for (int e : block.pairs) {
      const SlotPair pair = pairs[at(e)];
      const std::size_t f = at(position_[at(pair.first)]), s = at(position_[at(pair.second)]);
      const double slope = slopes[at(e)];
      a[s * at(k) + f] -= lambda * slope * p[at(pair.second)];  // row first, column second
      a[f * at(k) + s] -= lambda * slope * p[at(pair.first)];
    }
    if (k == 1) {
      if (a[0] == 0) return false;
      a[0] = 1 / a[0];
      continue;
    }
    if (k <= kSmallBlock) {
      if (!invert_small(a, k, work)) return false;
      continue;
    }
    pivots.resize(at(k));
    int info = 0;
    dgetrf_(&k, &k, a.data(), &k, pivots.data(), &info);
    if (info != 0) return false;
    const int lwork = 64 * k;
    work.resize(at(lwork));
    dgetri_(&k, a.data(), &k, pivots.data(), work.data(), &lwork, &info);
    if (info != 0) return false;
  }
  return true;
}

bool SlotBlockSolver::solve(const std::vector<double>* u, const std::vector<double>* t, const std::vector<double>& b,
                            std::vector<double>& x, std::size_t max_bytes) {
  if (players_ > kMostPlayers || p_ == nullptr) return false;
  const std::vector<double>& p = *p_;
  const bool bordered = t != nullptr;
  const int r = players_ + (bordered ? 1 : 0);  // the reduced system's unknowns: c, lambda
  const int m = n_ + players_;
  const std::size_t rr = at(r);
  reduced_.assign(rr * rr, 0.0);
  std::vector<double> rhs(rr, 0.0), z(at(n_)), w(bordered ? at(n_) : 0);
  // z = B^-1 b_y and w = B^-1 (-u) block by block, and the reduced system
  // [E^T D B^-1 E, E^T D w; t_c - (B^-T t_y)^T E, t_l - t_y.w] in (c, lambda).
  std::vector<double> zb, wb;  // one block's part of z and w
  for (const Block& block : blocks_) {
    const std::size_t k = block.members.size();
    const std::vector<double>& inv = block.inverse;
    zb.assign(k, 0.0);
    wb.assign(k, 0.0);
    for (std::size_t c = 0; c < k; ++c) {  // column by column: the inverse is column-major
      const double bc = b[at(block.members[c])], gc = bordered ? -(*u)[at(block.members[c])] : 0.0;
      const double* column = inv.data() + c * k;
      for (std::size_t a = 0; a < k; ++a) {
        zb[a] += column[a] * bc;
        wb[a] += column[a] * gc;
      }
    }
    for (std::size_t a = 0; a < k; ++a) {
      z[at(block.members[a])] = zb[a];
      if (bordered) w[at(block.members[a])] = wb[a];
    }
    for (std::size_t c = 0; c < k; ++c) {
      const std::size_t column = at(owner_[at(block.members[c])]);
      double from_t = 0;
      for (std::size_t a = 0; a < k; ++a) {
        const int ka = block.members[a];
        reduced_[column * rr + at(owner_[at(ka)])] += p[at(ka)] * inv[c * k + a];
        if (bordered) from_t += (*t)[at(ka)] * inv[c * k + a];
      }
      if (bordered) reduced_[column * rr + at(players_)] -= from_t;
    }
  }
  for (int k = 0; k < n_; ++k) {
    const std::size_t i = at(owner_[at(k)]);
    rhs[i] += p[at(k)] * z[at(k)];
    if (bordered) {
      reduced_[at(players_) * rr + i] += p[at(k)] * w[at(k)];
      reduced_[at(players_) * rr + at(players_)] -= (*t)[at(k)] * w[at(k)];
      rhs[at(players_)] -= (*t)[at(k)] * z[at(k)];
    }
  }
  for (int i = 0; i < players_; ++i) rhs[at(i)] -= b[at(n_ + i)];
  if (bordered) {
    for (int i = 0; i < players_; ++i) reduced_[at(i) * rr + at(players_)] += (*t)[at(n_ + i)];
    reduced_[at(players_) * rr + at(players_)] += (*t)[at(m)];
    rhs[at(players_)] += b[at(m)];
  }

  std::vector<double> cl;  // c, then lambda
  if (r <= kDenseReduced) {
    std::vector<int> pivots(rr);
    int info = 0;
    dgetrf_(&r, &r, reduced_.data(), &r, pivots.data(), &info);
    if (info != 0) return false;
    const int one = 1;
    const char trans = 'N';
    dgetrs_(&trans, &r, &one, reduced_.data(), &r, pivots.data(), rhs.data(), &r, &info, 1);
    if (info != 0) return false;
    cl = std::move(rhs);
  } else {
    // Every structural entry, zero or not, so that the pattern (and its analysis) stays put.
    SparseMatrix reduced(r);
    for (const auto& [i, j] : reduced_pattern_) reduced.add(i, j, reduced_[at(j) * rr + at(i)]);
    if (bordered) {
      for (int i = 0; i <= players_; ++i) {
        reduced.add(i, players_, reduced_[at(players_) * rr + at(i)]);
        if (i < players_) reduced.add(players_, i, reduced_[at(i) * rr + at(players_)]);
      }
    }
    try {
      cl = reduced.solve(rhs, max_bytes, nullptr, bordered ? &bordered_analysis_ : &square_analysis_);
    } catch (const SparseTooLarge&) {
      throw;
    } catch (const std::runtime_error&) {
      return false;
    }
  }

  x.assign(at(m + (bordered ? 1 : 0)), 0.0);
  const double l = bordered ? cl[at(players_)] : 0.0;
  for (const Block& block : blocks_) {
    const std::size_t k = block.members.size();
    const std::vector<double>& inv = block.inverse;
    zb.resize(k);
    for (std::size_t a = 0; a < k; ++a) {
      const int ka = block.members[a];
      zb[a] = z[at(ka)] - (bordered ? w[at(ka)] * l : 0.0);
    }
    for (std::size_t c = 0; c < k; ++c) {
      const double cc = cl[at(owner_[at(block.members[c])])];
      const double* column = inv.data() + c * k;
      for (std::size_t a = 0; a < k; ++a) zb[a] -= column[a] * cc;
    }
    for (std::size_t a = 0; a < k; ++a) x[at(block.members[a])] = zb[a];
  }
  for (int i = 0; i < players_; ++i) x[at(n_ + i)] = cl[at(i)];
  if (bordered) x[at(m)] = l;

  // Each row's backward error |J x - b|_k / (|J_k| |x|_max + |b_k|), |J_k| the row's
  // absolute sum: a nearly singular block loses what the reduction cannot recover.
  // (Componentwise, |J| |x| per row, would refuse sound answers: rows whose entries are
  // probabilities of 1e-20 carry the absolute error of the dominant slots' rows.)
  double x_max = 0;
  for (double v : x) x_max = std::max(x_max, std::abs(v));
  std::vector<double> residual(b.size()), row_size(b.size(), 0.0);
  for (std::size_t k = 0; k < b.size(); ++k) residual[k] = -b[k];
  const auto add = [&](int row, int column, double coefficient) {
    residual[at(row)] += coefficient * x[at(column)];
    row_size[at(row)] += std::abs(coefficient);
  };
  for_each_jacobian_entry(mixed_, owner_, lambda_, p, *slopes_, bordered ? u : nullptr, add);
  if (bordered) {
    for (std::size_t k = 0; k < x.size(); ++k) add(m, static_cast<int>(k), (*t)[k]);
  }
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (!(std::abs(residual[k]) <= kBackwardError * (row_size[k] * x_max + std::abs(b[k])))) {
      ++declined_;
      return false;
    }
  }
  return true;
}

}  // namespace platoon
