#include "model/exact_payoffs.hpp"

#include <algorithm>
#include <cctype>
#include <memory>

#include "model/deviation_cost.hpp"
#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/number_text.hpp"
#include "model/saving_model.hpp"

namespace platoon {
namespace {

using boost::multiprecision::cpp_int;

cpp_int power_of_ten(int k) {
  cpp_int p = 1;
  for (int i = 0; i < k; ++i) p *= 10;
  return p;
}

/// f(n) exactly, for the saving models this file knows.
std::vector<Rational> exact_saving(const SavingModel& model, int vehicles) {
  std::vector<Rational> f(static_cast<std::size_t>(vehicles) + 1, Rational(0));
  if (const auto* follower = dynamic_cast<const FollowerSaving*>(&model)) {
    const Rational kp = decimal_value(follower->kp());
    for (int n = 1; n <= vehicles; ++n) f[static_cast<std::size_t>(n)] = kp * Rational(n - 1, n);
    return f;
  }
  if (const auto* table = dynamic_cast<const TableSaving*>(&model)) {
    const std::vector<double>& values = table->values();
    for (int n = 1; n <= vehicles; ++n) {
      f[static_cast<std::size_t>(n)] =
          decimal_value(values[std::min<std::size_t>(static_cast<std::size_t>(n), values.size()) - 1]);
    }
    return f;
  }
  throw InvalidInput("saving", "model " + model.name() + " has no exact rational form");
}

/// beta(slot; preferred) exactly, for the deviation models this file knows.
Rational exact_deviation(const DeviationCost& model, const Rational& slot, const Rational& preferred) {
  if (const auto* linear = dynamic_cast<const LinearDeviation*>(&model)) {
    const Rational gap = slot < preferred ? Rational(preferred - slot) : Rational(slot - preferred);
    return decimal_value(linear->kt()) * gap;
  }
  if (const auto* asymmetric = dynamic_cast<const AsymmetricDeviation*>(&model)) {
    return slot < preferred ? Rational(decimal_value(asymmetric->early()) * (preferred - slot))
                            : Rational(decimal_value(asymmetric->late()) * (slot - preferred));
  }
  throw InvalidInput("deviation", "model " + model.name() + " has no exact rational form");
}

}  // namespace

Rational decimal_value(double x) {
  // to_chars' shortest form: [-]digits[.digits][e[+-]digits], finite by the reader's checks.
  const std::string text = shortest_text(x);
  std::size_t k = 0;
  const bool negative = k < text.size() && text[k] == '-';
  if (negative) ++k;
  cpp_int digits = 0;
  int scale = 0;  // the value is digits * 10^scale
  bool fraction = false;
  for (; k < text.size() && text[k] != 'e'; ++k) {
    if (text[k] == '.') {
      fraction = true;
      continue;
    }
    digits = digits * 10 + (text[k] - '0');
    if (fraction) --scale;
  }
  if (k < text.size()) scale += std::stoi(text.substr(k + 1));
  Rational value = scale >= 0 ? Rational(digits * power_of_ten(scale)) : Rational(digits, power_of_ten(-scale));
  return negative ? Rational(-value) : value;
}

std::string rational_text(const Rational& r) {
  const cpp_int a = boost::multiprecision::numerator(r);
  const cpp_int b = boost::multiprecision::denominator(r);
  return b == 1 ? a.str() : a.str() + "/" + b.str();
}

ExactPayoffs::ExactPayoffs(const Game& game) {
  const int n = game.vehicle_count();
  const std::vector<Rational> f = exact_saving(*game.instance().saving, n);
  row_ = static_cast<std::size_t>(n) + 1;
  const int edges = game.network().edge_count();
  saving_.assign(static_cast<std::size_t>(edges) * row_, Rational(0));
  for (int e = 0; e < edges; ++e) {
    const Rational d = decimal_value(game.edge_length(e));
    for (int m = 1; m <= n; ++m)
      saving_[static_cast<std::size_t>(e) * row_ + static_cast<std::size_t>(m)] = d * f[static_cast<std::size_t>(m)];
  }
  deviation_.resize(static_cast<std::size_t>(n));
  first_slot_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    first_slot_[static_cast<std::size_t>(i)] = game.first_slot(i);
    const Rational preferred = decimal_value(game.vehicle(i).preferred);
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      deviation_[static_cast<std::size_t>(i)].push_back(
          exact_deviation(*game.instance().deviation, decimal_value(game.slot_time(t)), preferred));
    }
  }
}

Rational exact_value(const Game& game, const ExactPayoffs& exact, const Profile& profile, int i, int slot,
                     Objective objective) {
  const auto path = game.path(i);
  const std::vector<int> others = others_on_path(game, profile, i, slot);
  Rational value = -exact.deviation(i, slot);
  for (std::size_t e = 0; e < path.size(); ++e) {
    const int m = others[e];
    if (objective == Objective::utility) {
      value += exact.saving(path[e], m + 1);
    } else {
      // (m + 1) f(m + 1) - m f(m), each times d(e): what i adds to the edge's saving.
      value += Rational(m + 1) * exact.saving(path[e], m + 1);
      if (m > 0) value -= Rational(m) * exact.saving(path[e], m);
    }
  }
  return value;
}

Rational exact_group_value(const Game& game, const ExactPayoffs& exact, std::span<const int> group, int slot,
                           bool welfare) {
  // Users per edge of the group's paths; a group is a few vehicles, a path a few edges.
  std::vector<std::pair<int, int>> users;
  Rational value = 0;
  for (int i : group) {
    value -= exact.deviation(i, slot);
    for (int e : game.path(i)) {
      auto at = std::find_if(users.begin(), users.end(), [e](const auto& u) { return u.first == e; });
      if (at == users.end()) {
        users.emplace_back(e, 1);
      } else {
        ++at->second;
      }
    }
  }
  for (const auto& [e, n] : users) {
    if (welfare) {
      value += Rational(n) * exact.saving(e, n);
    } else {
      for (int k = 1; k <= n; ++k) value += exact.saving(e, k);
    }
  }
  return value;
}

Rational exact_objective(const Game& game, const ExactPayoffs& exact, std::span<const int> vehicles,
                         std::span<const int> slots, bool welfare) {
  std::vector<std::pair<int, int>> by_slot;  // (slot, vehicle)
  for (std::size_t k = 0; k < vehicles.size(); ++k) by_slot.emplace_back(slots[k], vehicles[k]);
  std::sort(by_slot.begin(), by_slot.end());
  Rational total = 0;
  std::vector<int> group;
  for (std::size_t begin = 0; begin < by_slot.size();) {
    group.clear();
    std::size_t end = begin;
    for (; end < by_slot.size() && by_slot[end].first == by_slot[begin].first; ++end)
      group.push_back(by_slot[end].second);
    total += exact_group_value(game, exact, group, by_slot[begin].first, welfare);
    begin = end;
  }
  return total;
}

}  // namespace platoon
