#include "solvers/logit/slot_blocks.hpp"

#include <algorithm>
#include <cmath>
#include <map>

extern "C" {
void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);
void dgetri_(const int* n, double* a, const int* lda, const int* ipiv, double* work, const int* lwork, int* info);
void dgetrs_(const char* trans, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t trans_length);
void dgbtrf_(const int* m, const int* n, const int* kl, const int* ku, double* ab, const int* ldab, int* ipiv,
             int* info);
void dgbtrs_(const char* trans, const int* n, const int* kl, const int* ku, const int* nrhs, const double* ab,
             const int* ldab, const int* ipiv, double* b, const int* ldb, int* info, std::size_t trans_length);
}

namespace platoon {
namespace {

std::size_t at(int k) { return static_cast<std::size_t>(k); }

/// Reduced systems up to this many unknowns are solved dense; larger ones (long chains,
/// whose vehicles meet few others) by UMFPACK.
constexpr int kDenseReduced = 200;
/// The largest componentwise backward error accepted.
constexpr double kBackwardError = 1e-12;

/// Blocks up to this size are inverted here: on a long chain the blocks hold a dozen or two
/// vehicles each, and LAPACK's calls (dgetrf, then dgetri with its workspace and triangular
/// inverse) cost several times the arithmetic of so small a matrix.
constexpr int kSmallBlock = 64;

/// The sign of det A from its LU factors as LAPACK leaves them: U's diagonal, entry d read
/// by `diagonal(d)`, and the row interchanges (1-based; each one off the diagonal flips it).
template <class Diagonal>
int lu_determinant_sign(const std::vector<int>& pivots, int n, Diagonal diagonal) {
  int sign = 1;
  for (int d = 0; d < n; ++d) {
    if ((diagonal(d) < 0) != (pivots[at(d)] != d + 1)) sign = -sign;
  }
  return sign;
}

/// Inverts the k x k matrix `a` in place by Gauss-Jordan elimination with partial
/// pivoting (k^3 operations); false on a zero pivot, as dgetrf reports a singular block.
/// The storage is read as row-major: that is the transpose of the column-major matrix, and
/// the inverse of the transpose is the transpose of the inverse, so both layouts are right.
bool invert_small(std::vector<double>& a, int k, std::vector<int>& swaps, int& sign) {
  const std::size_t n = at(k);
  swaps.resize(n);
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t pivot = c;
    for (std::size_t r = c + 1; r < n; ++r) {
      if (std::abs(a[r * n + c]) > std::abs(a[pivot * n + c])) pivot = r;
    }
    if (!(a[pivot * n + c] != 0)) return false;
    swaps[c] = static_cast<int>(pivot);
    if (a[pivot * n + c] < 0) sign = -sign;
    if (pivot != c) {
      sign = -sign;
      for (std::size_t j = 0; j < n; ++j) std::swap(a[pivot * n + j], a[c * n + j]);
    }
    double* row = a.data() + c * n;
    const double inverse = 1 / row[c];
    row[c] = 1;
    for (std::size_t j = 0; j < n; ++j) row[j] *= inverse;
    for (std::size_t r = 0; r < n; ++r) {
      if (r == c) continue;
      double* other = a.data() + r * n;
      const double factor = other[c];
      if (factor == 0) continue;
      other[c] = 0;
      for (std::size_t j = 0; j < n; ++j) other[j] -= factor * row[j];
    }
  }
  // The row interchanges of A are column interchanges of its inverse, undone last to first.
  for (std::size_t c = n; c-- > 0;) {
    const auto pivot = at(swaps[c]);
    if (pivot == c) continue;
    for (std::size_t r = 0; r < n; ++r) std::swap(a[r * n + pivot], a[r * n + c]);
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
  const auto entry_of = [&](int row, int column) {
    const auto it = std::lower_bound(reduced_pattern_.begin(), reduced_pattern_.end(), std::make_pair(row, column));
    return static_cast<int>(it - reduced_pattern_.begin());
  };
  block_entries_.resize(blocks_.size());
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const std::vector<int>& members = blocks_[b].members;
    const std::size_t k = members.size();
    block_entries_[b].resize(k * k);
    for (std::size_t c = 0; c < k; ++c) {
      for (std::size_t a = 0; a < k; ++a) {
        block_entries_[b][c * k + a] = entry_of(owner[at(members[a])], owner[at(members[c])]);
      }
    }
  }
  // In order of first slot a chain's players meet only their neighbours in time: a band.
  std::vector<int> by_start(at(players_));
  for (int i = 0; i < players_; ++i) by_start[at(i)] = i;
  std::stable_sort(by_start.begin(), by_start.end(),
                   [&](int a, int b) { return mixed.first_slot(a) < mixed.first_slot(b); });
  band_order_.resize(at(players_));
  for (int place = 0; place < players_; ++place) band_order_[at(by_start[at(place)])] = place;
  for (const auto& [i, j] : reduced_pattern_)
    band_ = std::max(band_, std::abs(band_order_[at(i)] - band_order_[at(j)]));
}

bool SlotBlockSolver::factor(double lambda, const std::vector<double>& p, const std::vector<double>& slopes) {
  lambda_ = lambda;
  p_ = &p;
  slopes_ = &slopes;
  block_sign_ = 1;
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
      if (a[0] < 0) block_sign_ = -block_sign_;
      a[0] = 1 / a[0];
      continue;
    }
    if (k <= kSmallBlock) {
      if (!invert_small(a, k, pivots, block_sign_)) return false;
      continue;
    }
    pivots.resize(at(k));
    int info = 0;
    dgetrf_(&k, &k, a.data(), &k, pivots.data(), &info);
    if (info != 0) return false;
    block_sign_ *= lu_determinant_sign(pivots, k, [&](int d) { return a[at(d) * at(k) + at(d)]; });
    const int lwork = 64 * k;
    work.resize(at(lwork));
    dgetri_(&k, a.data(), &k, pivots.data(), work.data(), &lwork, &info);
    if (info != 0) return false;
  }
  return true;
}

bool SlotBlockSolver::solve(const std::vector<double>* u, const std::vector<double>* t, const std::vector<double>& b,
                            std::vector<double>& x, std::size_t max_bytes) {
  determinant_sign_ = 0;
  if (p_ == nullptr) return false;
  const std::vector<double>& p = *p_;
  const bool bordered = t != nullptr;
  const int r = players_ + (bordered ? 1 : 0);  // the reduced system's unknowns: c, lambda
  const int m = n_ + players_;
  ReducedSystem& red = reduced_;
  red.s.assign(reduced_pattern_.size(), 0.0);
  red.g.assign(bordered ? at(players_) : 0, 0.0);
  red.h.assign(bordered ? at(players_) : 0, 0.0);
  red.rhs.assign(at(r), 0.0);
  red.delta = 0;
  std::vector<double> z(at(n_)), w(bordered ? at(n_) : 0);
  // z = B^-1 b_y and w = B^-1 (-u) block by block, and the reduced system
  // [E^T D B^-1 E, E^T D w; t_c - (B^-T t_y)^T E, t_l - t_y.w] in (c, lambda).
  std::vector<double> zb, wb;  // one block's part of z and w
  for (std::size_t bi = 0; bi < blocks_.size(); ++bi) {
    const Block& block = blocks_[bi];
    const std::vector<int>& entries = block_entries_[bi];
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
      double from_t = 0;
      for (std::size_t a = 0; a < k; ++a) {
        const int ka = block.members[a];
        red.s[at(entries[c * k + a])] += p[at(ka)] * inv[c * k + a];
        if (bordered) from_t += (*t)[at(ka)] * inv[c * k + a];
      }
      if (bordered) red.h[at(owner_[at(block.members[c])])] -= from_t;
    }
  }
  for (int k = 0; k < n_; ++k) {
    const std::size_t i = at(owner_[at(k)]);
    red.rhs[i] += p[at(k)] * z[at(k)];
    if (bordered) {
      red.g[i] += p[at(k)] * w[at(k)];
      red.delta -= (*t)[at(k)] * w[at(k)];
      red.rhs[at(players_)] -= (*t)[at(k)] * z[at(k)];
    }
  }
  for (int i = 0; i < players_; ++i) red.rhs[at(i)] -= b[at(n_ + i)];
  if (bordered) {
    for (int i = 0; i < players_; ++i) red.h[at(i)] += (*t)[at(n_ + i)];
    red.delta += (*t)[at(m)];
    red.rhs[at(players_)] += b[at(m)];
  }

  Reduced way = forced_;
  if (way == Reduced::automatic) {
    // Banded LU costs about r b^2, dense r^3 / 3: the band where it is narrow.
    way = 4 * band_ < players_ ? Reduced::banded : r <= kDenseReduced ? Reduced::dense : Reduced::sparse;
  }
  std::vector<double> cl;  // c, then lambda
  if (way == Reduced::banded) {
    // Block elimination in lambda, which loses accuracy where S is nearly singular (at a
    // turning point): the whole system's check then sends it to the sparse LU, which
    // pivots over the border too.
    if (solve_banded(bordered, cl) && back_substitute(u, t, b, z, w, cl, x)) {
      determinant_sign_ = whole_sign();
      return true;
    }
    ++band_declined_;
    way = r <= kDenseReduced ? Reduced::dense : Reduced::sparse;
  }
  const bool solved = way == Reduced::dense ? solve_dense(bordered, cl) : solve_sparse(bordered, cl, max_bytes);
  if (solved && back_substitute(u, t, b, z, w, cl, x)) {
    determinant_sign_ = whole_sign();
    return true;
  }
  if (solved) ++declined_;
  return false;
}

bool SlotBlockSolver::solve_dense(bool bordered, std::vector<double>& cl) {
  const ReducedSystem& red = reduced_;
  const int r = players_ + (bordered ? 1 : 0);
  const std::size_t rr = at(r);
  dense_.assign(rr * rr, 0.0);  // column-major
  for (std::size_t e = 0; e < reduced_pattern_.size(); ++e) {
    const auto [i, j] = reduced_pattern_[e];
    dense_[at(j) * rr + at(i)] = red.s[e];
  }
  if (bordered) {
    for (int i = 0; i < players_; ++i) {
      dense_[at(players_) * rr + at(i)] = red.g[at(i)];
      dense_[at(i) * rr + at(players_)] = red.h[at(i)];
    }
    dense_[at(players_) * rr + at(players_)] = red.delta;
  }
  cl = red.rhs;
  pivots_.resize(rr);
  int info = 0;
  dgetrf_(&r, &r, dense_.data(), &r, pivots_.data(), &info);
  if (info != 0) return false;
  reduced_sign_ = lu_determinant_sign(pivots_, r, [&](int d) { return dense_[at(d) * rr + at(d)]; });
  const int one = 1;
  const char trans = 'N';
  dgetrs_(&trans, &r, &one, dense_.data(), &r, pivots_.data(), cl.data(), &r, &info, 1);
  return info == 0;
}

bool SlotBlockSolver::solve_banded(bool bordered, std::vector<double>& cl) {
  const ReducedSystem& red = reduced_;
  const int n = players_, kl = band_, ku = band_, ldab = 2 * band_ + band_ + 1;
  band_storage_.assign(at(ldab) * at(n), 0.0);  // LAPACK's band layout, with kl rows for the fill
  for (std::size_t e = 0; e < reduced_pattern_.size(); ++e) {
    const int i = band_order_[at(reduced_pattern_[e].first)], j = band_order_[at(reduced_pattern_[e].second)];
    band_storage_[at(kl + ku + i - j) + at(j) * at(ldab)] = red.s[e];
  }
  pivots_.resize(at(n));
  int info = 0;
  dgbtrf_(&n, &n, &kl, &ku, band_storage_.data(), &ldab, pivots_.data(), &info);
  if (info != 0) return false;
  // det S (U's diagonal is row kl + ku of the band; the players' order by first slot is a
  // symmetric permutation, which keeps the determinant).
  reduced_sign_ = lu_determinant_sign(pivots_, n, [&](int d) { return band_storage_[at(kl + ku) + at(d) * at(ldab)]; });
  // S [v f'] = [g f] in time order, then lambda from the border row.
  const int columns = bordered ? 2 : 1;
  std::vector<double> right(at(n) * at(columns));
  for (int i = 0; i < n; ++i) {
    right[at(band_order_[at(i)])] = red.rhs[at(i)];
    if (bordered) right[at(n) + at(band_order_[at(i)])] = red.g[at(i)];
  }
  const char trans = 'N';
  dgbtrs_(&trans, &n, &kl, &ku, &columns, band_storage_.data(), &ldab, pivots_.data(), right.data(), &n, &info, 1);
  if (info != 0) return false;
  cl.assign(at(n + (bordered ? 1 : 0)), 0.0);
  double l = 0;
  if (bordered) {
    double top = red.rhs[at(n)], bottom = red.delta;
    for (int i = 0; i < n; ++i) {
      top -= red.h[at(i)] * right[at(band_order_[at(i)])];
      bottom -= red.h[at(i)] * right[at(n) + at(band_order_[at(i)])];
    }
    if (!(bottom != 0)) return false;
    if (bottom < 0) reduced_sign_ = -reduced_sign_;  // det = det S (delta - h S^-1 g)
    l = top / bottom;
    cl[at(n)] = l;
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t place = at(band_order_[at(i)]);
    cl[at(i)] = right[place] - (bordered ? right[at(n) + place] * l : 0.0);
  }
  return std::all_of(cl.begin(), cl.end(), [](double v) { return std::isfinite(v); });
}

bool SlotBlockSolver::solve_sparse(bool bordered, std::vector<double>& cl, std::size_t max_bytes) {
  const ReducedSystem& red = reduced_;
  const int r = players_ + (bordered ? 1 : 0);
  // Every structural entry, zero or not, so that the pattern (and its analysis) stays put.
  SparseMatrix reduced(r);
  for (std::size_t e = 0; e < reduced_pattern_.size(); ++e) {
    reduced.add(reduced_pattern_[e].first, reduced_pattern_[e].second, red.s[e]);
  }
  if (bordered) {
    for (int i = 0; i < players_; ++i) {
      reduced.add(i, players_, red.g[at(i)]);
      reduced.add(players_, i, red.h[at(i)]);
    }
    reduced.add(players_, players_, red.delta);
  }
  try {
    cl = reduced.solve(red.rhs, max_bytes, nullptr, bordered ? &bordered_analysis_ : &square_analysis_, &reduced_sign_);
  } catch (const SparseTooLarge&) {
    throw;
  } catch (const std::runtime_error&) {
    return false;
  }
  return true;
}

bool SlotBlockSolver::back_substitute(const std::vector<double>* u, const std::vector<double>* t,
                                      const std::vector<double>& b, const std::vector<double>& z,
                                      const std::vector<double>& w, const std::vector<double>& cl,
                                      std::vector<double>& x) const {
  const bool bordered = t != nullptr;
  const int m = n_ + players_;
  const std::vector<double>& p = *p_;
  x.assign(at(m + (bordered ? 1 : 0)), 0.0);
  const double l = bordered ? cl[at(players_)] : 0.0;
  std::vector<double> zb;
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
    if (!(std::abs(residual[k]) <= kBackwardError * (row_size[k] * x_max + std::abs(b[k])))) return false;
  }
  return true;
}

}  // namespace platoon
