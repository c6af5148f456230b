#include "model/game_state.hpp"

#include <algorithm>
#include <bit>

namespace platoon {
namespace {

// Dense rows up to 16M cells (64 MB) unless forced.
constexpr std::uint64_t kDenseCells = std::uint64_t{1} << 24;
// Branch bitsets up to 4M words (32 MB).
constexpr std::uint64_t kBitsLimit = std::uint64_t{1} << 22;

std::size_t hash_slot(std::uint64_t key, int shift) {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift);
}

}  // namespace

PlatoonCounts::PlatoonCounts(int slots, const std::vector<int>& traffic, std::uint64_t dense_cells)
    : slots_(static_cast<std::size_t>(slots)), row_(traffic.size(), -1) {
  std::vector<int> order;
  for (std::size_t e = 0; e < traffic.size(); ++e) {
    if (traffic[e] > 0) order.push_back(static_cast<int>(e));
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return traffic[static_cast<std::size_t>(a)] > traffic[static_cast<std::size_t>(b)];
  });
  const std::uint64_t rows = slots_ == 0 ? 0 : std::min<std::uint64_t>(order.size(), dense_cells / slots_);
  for (std::uint64_t r = 0; r < rows; ++r) row_[static_cast<std::size_t>(order[r])] = static_cast<int>(r);
  dense_.assign(static_cast<std::size_t>(rows) * slots_, 0);
  table_.assign(1024, Entry{0, 0});
  shift_ = 64 - 10;
}

std::size_t PlatoonCounts::find(std::uint64_t k) const {
  const std::size_t mask = table_.size() - 1;
  std::size_t at = hash_slot(k, shift_);
  while (table_[at].key != 0 && table_[at].key != k) at = (at + 1) & mask;
  return at;
}

int PlatoonCounts::sparse_get(int slot, int edge) const {
  const Entry& entry = table_[find(key(slot, edge))];
  return entry.key == 0 ? 0 : entry.value;
}

int PlatoonCounts::add(int slot, int edge, int delta) {
  const int row = row_[static_cast<std::size_t>(edge)];
  if (row >= 0) return dense_[static_cast<std::size_t>(row) * slots_ + static_cast<std::size_t>(slot)] += delta;
  const std::uint64_t k = key(slot, edge);
  std::size_t at = find(k);
  if (table_[at].key == 0) {
    // Entries are never removed (a zero count stays), so probing never meets a hole.
    if (2 * (used_ + 1) > table_.size()) {
      grow();
      at = find(k);
    }
    table_[at].key = k;
    ++used_;
  }
  return table_[at].value += delta;
}

void PlatoonCounts::grow() {
  std::vector<Entry> old(table_.size() * 2, Entry{0, 0});
  old.swap(table_);
  --shift_;
  for (const Entry& entry : old) {
    if (entry.key != 0) table_[find(entry.key)] = entry;
  }
}

namespace {

std::vector<int> edge_traffic(const Game& game) {
  std::vector<int> traffic(static_cast<std::size_t>(game.network().edge_count()), 0);
  for (int i = 0; i < game.vehicle_count(); ++i) {
    for (int e : game.path(i)) ++traffic[static_cast<std::size_t>(e)];
  }
  return traffic;
}

std::uint64_t dense_budget(Storage storage) {
  switch (storage) {
    case Storage::dense:
      return ~std::uint64_t{0};
    case Storage::sparse:
      return 0;
    case Storage::automatic:
      break;
  }
  return kDenseCells;
}

}  // namespace

GameState::GameState(const Game& game, Profile start, Storage storage)
    : game_(game),
      profile_(std::move(start)),
      counts_(game.slot_count(), edge_traffic(game), dense_budget(storage)),
      occupancy_(static_cast<std::size_t>(game.slot_count()), 0) {
  game_.check_profile(profile_);
  const std::size_t branches = game_.network().root_edges().size();
  words_per_branch_ = (static_cast<std::size_t>(game_.slot_count()) + 63) / 64;
  branch_bits_ = storage != Storage::sparse && branches * words_per_branch_ <= kBitsLimit;
  if (branch_bits_) branch_occupied_.assign(branches * words_per_branch_, 0);
  for (int i = 0; i < game_.vehicle_count(); ++i) {
    const int slot = slot_of(i);
    for (int e : game_.path(i)) counts_.add(slot, e, 1);
    ++occupancy_[static_cast<std::size_t>(slot)];
    if (branch_bits_) {
      const std::size_t w =
          static_cast<std::size_t>(game_.root_branch(i)) * words_per_branch_ + static_cast<std::size_t>(slot) / 64;
      branch_occupied_[w] |= std::uint64_t{1} << (slot % 64);
    }
  }
}

void GameState::move(int i, int slot) {
  const int from = slot_of(i);
  if (from == slot) return;
  const auto path = game_.path(i);
  for (int e : path) {
    counts_.add(from, e, -1);
    counts_.add(slot, e, 1);
  }
  --occupancy_[static_cast<std::size_t>(from)];
  ++occupancy_[static_cast<std::size_t>(slot)];
  profile_[static_cast<std::size_t>(i)] = slot;
  if (branch_bits_) {
    const std::size_t base = static_cast<std::size_t>(game_.root_branch(i)) * words_per_branch_;
    if (counts_.get(from, path.front()) == 0) {
      branch_occupied_[base + static_cast<std::size_t>(from) / 64] &= ~(std::uint64_t{1} << (from % 64));
    }
    branch_occupied_[base + static_cast<std::size_t>(slot) / 64] |= std::uint64_t{1} << (slot % 64);
  }
}

bool GameState::shared(int i, int slot) const {
  return counts_.get(slot, game_.path(i).front()) > (slot_of(i) == slot ? 1 : 0);
}

template <class Fn>
void GameState::for_each_shared(int i, int lo, int hi, Fn&& fn) const {
  if (lo > hi) return;
  if (!branch_bits_) {
    for (int t = lo; t <= hi; ++t) {
      if (shared(i, t)) fn(t);
    }
    return;
  }
  const std::uint64_t* bits =
      branch_occupied_.data() + static_cast<std::size_t>(game_.root_branch(i)) * words_per_branch_;
  const int own = slot_of(i);
  for (int w = lo / 64; w <= hi / 64; ++w) {
    std::uint64_t word = bits[w];
    if (w == lo / 64) word &= ~std::uint64_t{0} << (lo % 64);
    if (w == hi / 64 && hi % 64 != 63) word &= (std::uint64_t{1} << (hi % 64 + 1)) - 1;
    while (word != 0) {
      const int t = w * 64 + std::countr_zero(word);
      word &= word - 1;
      if (t != own || shared(i, t)) fn(t);
    }
  }
}

GameState::Mover GameState::mover(int i) const {
  return {i, slot_of(i), game_.path(i), game_.path_lengths(i), game_.path_length(i)};
}

double GameState::value(const Mover& m, int slot, const std::vector<double>& h) const {
  const int self = m.slot == slot ? 1 : 0;
  double shared_gain = 0;
  // Others on a deeper edge also use every shallower one, so the shared part of the
  // path is a prefix: stop at the first edge nobody else takes.
  for (std::size_t k = 0; k < m.edges.size(); ++k) {
    const int others = counts_.get(slot, m.edges[k]) - self;
    if (others <= 0) break;
    shared_gain += (h[static_cast<std::size_t>(others)] - h[0]) * m.lengths[k];
  }
  return shared_gain + h[0] * m.length - game_.deviation(m.vehicle, slot);
}

double GameState::value(int i, int slot, Objective objective) const {
  return value(mover(i), slot, game_.marginals(objective));
}

[[gnu::always_inline]] inline std::pair<int, int> GameState::nearest_unshared(int i, int p, int lo, int hi) const {
  std::pair<int, int> out{-1, -1};
  for (int t = p; t >= lo; --t) {
    if (!shared(i, t)) {
      out.first = t;
      break;
    }
  }
  for (int t = p; t <= hi; ++t) {
    if (!shared(i, t)) {
      out.second = t;
      break;
    }
  }
  return out;
}

[[gnu::always_inline]] inline double GameState::scan_shared(const Mover& m, int p, int lo, int hi,
                                                            const std::vector<double>& h, double bound, double best,
                                                            std::size_t& first, std::size_t& end) const {
  // Visited outward from p so that beta grows along each side, and a side stops once even
  // the best platoon (bound) cannot come within tolerance of `best`.
  std::vector<std::pair<int, double>>& slots = scratch_;
  slots.clear();
  for_each_shared(m.vehicle, lo, hi, [&](int t) { slots.emplace_back(t, 0.0); });
  const auto split = std::lower_bound(slots.begin(), slots.end(), std::pair<int, double>(p, -1e308));
  std::ptrdiff_t left = (split - slots.begin()) - 1;
  std::size_t right = static_cast<std::size_t>(split - slots.begin());
  first = static_cast<std::size_t>(left + 1);
  end = right;
  bool left_open = left >= 0;
  bool right_open = right < slots.size();
  auto beta = [&](int t) { return game_.deviation(m.vehicle, t); };
  while (left_open || right_open) {
    const double beta_left = left_open ? beta(slots[static_cast<std::size_t>(left)].first) : 0;
    const double beta_right = right_open ? beta(slots[right].first) : 0;
    const bool take_left = left_open && (!right_open || beta_left <= beta_right);
    auto& [t, v] = slots[take_left ? static_cast<std::size_t>(left) : right];
    if (bound - (take_left ? beta_left : beta_right) < best - kTolerance) {
      (take_left ? left_open : right_open) = false;
      continue;
    }
    v = value(m, t, h);
    best = std::max(best, v);
    if (take_left) {
      first = static_cast<std::size_t>(left);
      left_open = --left >= 0;
    } else {
      end = ++right;
      right_open = right < slots.size();
    }
  }
  return best;
}

[[gnu::always_inline]] inline BestResponse GameState::earliest_near_best(int i, double best, double alone,
                                                                         std::pair<int, int> unshared,
                                                                         std::size_t first, std::size_t end,
                                                                         double now) const {
  const double threshold = best - kTolerance;
  const auto [left_alone, right_alone] = unshared;
  auto beta = [&](int t) { return game_.deviation(i, t); };
  int choice = game_.last_slot(i) + 1;
  double choice_value = 0;
  for (std::size_t k = first; k < end; ++k) {
    if (scratch_[k].second >= threshold) {
      choice = scratch_[k].first;
      choice_value = scratch_[k].second;
      break;
    }
  }
  // Unshared slots before p qualify on a contiguous run [q, p] (beta non-increasing).
  if (left_alone >= 0 && alone - beta(left_alone) >= threshold) {
    int q_lo = game_.first_slot(i);
    int q_hi = left_alone;
    while (q_lo < q_hi) {
      const int mid = q_lo + (q_hi - q_lo) / 2;
      if (alone - beta(mid) >= threshold) {
        q_hi = mid;
      } else {
        q_lo = mid + 1;
      }
    }
    for (int t = q_lo; t <= left_alone && t < choice; ++t) {
      if (!shared(i, t)) {
        choice = t;
        choice_value = alone - beta(t);
        break;
      }
    }
  }
  if (right_alone >= 0 && right_alone < choice && alone - beta(right_alone) >= threshold) {
    choice = right_alone;
    choice_value = alone - beta(right_alone);
  }
  return {choice, choice_value, now};
}

BestResponse GameState::best_response(int i, Objective objective) const {
  const int current = slot_of(i);
  const int lo = game_.first_slot(i);
  const int hi = game_.last_slot(i);
  const int p = game_.preferred_slot(i);
  const Mover m = mover(i);
  const std::vector<double>& h = game_.marginals(objective);
  const double now = value(m, current, h);
  if (lo == hi) return {current, now, now};

  // Unshared slots are all worth `alone - beta`; beta falls towards t_i and rises after
  // it, so the best of them is the nearest unshared slot on either side of p.
  const double alone = h[0] * m.length;
  const std::pair<int, int> unshared = nearest_unshared(i, p, lo, hi);
  double best = now;
  if (unshared.first >= 0) best = std::max(best, alone - game_.deviation(i, unshared.first));
  if (unshared.second >= 0) best = std::max(best, alone - game_.deviation(i, unshared.second));

  const double bound = game_.marginal_max(objective) * game_.path_length(i);
  std::size_t first = 0, end = 0;
  best = scan_shared(m, p, lo, hi, h, bound, best, first, end);
  if (best <= now + kTolerance) return {current, now, now};
  return earliest_near_best(i, best, alone, unshared, first, end, now);
}

std::vector<Improvement> improvements(const Game& game, const Profile& profile) {
  GameState state(game, profile);
  std::vector<Improvement> out;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const BestResponse r = state.best_response(i, Objective::utility);
    if (r.slot != state.slot_of(i)) out.push_back({i, r.slot, r.value - r.current});
  }
  return out;
}

}  // namespace platoon
