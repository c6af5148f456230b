#include "solvers/report_format.hpp"

#include "model/number_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace platoon {

std::string format_number(double x) { return shortest_text(x); }

std::string format_count(double count) {
  if (count >= 0 && count < 9007199254740992.0 && count == std::floor(count)) {
    return std::to_string(static_cast<std::uint64_t>(count));
  }
  return format_number(count);
}

nlohmann::ordered_json count_json(double count) {
  if (count >= 0 && count < 18446744073709551616.0 && count == std::floor(count)) {
    return static_cast<std::uint64_t>(count);
  }
  return count;
}

ExactCount::ExactCount(std::uint64_t value) {
  limbs_ = {static_cast<std::uint32_t>(value), static_cast<std::uint32_t>(value >> 32)};
  while (limbs_.size() > 1 && limbs_.back() == 0) limbs_.pop_back();
}

void ExactCount::multiply(std::uint64_t factor) {
  // Two 32-bit halves, so that every partial product fits in 64 bits.
  const std::uint64_t low = factor & 0xffffffffULL, high = factor >> 32;
  std::vector<std::uint32_t> out(limbs_.size() + 2, 0);
  for (const auto& [part, shift] : {std::pair<std::uint64_t, std::size_t>{low, 0}, {high, 1}}) {
    std::uint64_t carry = 0;
    for (std::size_t k = 0; k < limbs_.size(); ++k) {
      const std::uint64_t v = static_cast<std::uint64_t>(limbs_[k]) * part + out[k + shift] + carry;
      out[k + shift] = static_cast<std::uint32_t>(v);
      carry = v >> 32;
    }
    for (std::size_t k = limbs_.size() + shift; carry != 0; ++k) {
      const std::uint64_t v = out[k] + carry;
      out[k] = static_cast<std::uint32_t>(v);
      carry = v >> 32;
    }
  }
  while (out.size() > 1 && out.back() == 0) out.pop_back();
  limbs_ = std::move(out);
}

void ExactCount::multiply(const ExactCount& factor) {
  std::vector<std::uint32_t> out(limbs_.size() + factor.limbs_.size(), 0);
  for (std::size_t j = 0; j < factor.limbs_.size(); ++j) {
    std::uint64_t carry = 0;
    for (std::size_t k = 0; k < limbs_.size(); ++k) {
      const std::uint64_t v = static_cast<std::uint64_t>(limbs_[k]) * factor.limbs_[j] + out[j + k] + carry;
      out[j + k] = static_cast<std::uint32_t>(v);
      carry = v >> 32;
    }
    out[j + limbs_.size()] = static_cast<std::uint32_t>(carry);
  }
  while (out.size() > 1 && out.back() == 0) out.pop_back();
  limbs_ = std::move(out);
}

void ExactCount::add(const ExactCount& term) {
  if (term.limbs_.size() > limbs_.size()) limbs_.resize(term.limbs_.size(), 0);
  std::uint64_t carry = 0;
  for (std::size_t k = 0; k < limbs_.size(); ++k) {
    const std::uint64_t v = static_cast<std::uint64_t>(limbs_[k]) +
                            (k < term.limbs_.size() ? static_cast<std::uint64_t>(term.limbs_[k]) : 0) + carry;
    limbs_[k] = static_cast<std::uint32_t>(v);
    carry = v >> 32;
    if (carry == 0 && k + 1 >= term.limbs_.size()) break;
  }
  if (carry != 0) limbs_.push_back(static_cast<std::uint32_t>(carry));
}

double ExactCount::approximate() const {
  double x = 0;
  for (std::size_t k = limbs_.size(); k-- > 0;) x = x * 4294967296.0 + static_cast<double>(limbs_[k]);
  return x;
}

std::string ExactCount::text() const {
  std::vector<std::uint32_t> n = limbs_;
  std::string digits;
  while (n.size() > 1 || n[0] != 0) {
    std::uint64_t rest = 0;
    for (std::size_t k = n.size(); k-- > 0;) {
      const std::uint64_t v = (rest << 32) | n[k];
      n[k] = static_cast<std::uint32_t>(v / 1000000000ULL);
      rest = v % 1000000000ULL;
    }
    while (n.size() > 1 && n.back() == 0) n.pop_back();
    const bool last = n.size() == 1 && n[0] == 0;
    std::string chunk = std::to_string(rest);
    if (!last) chunk.insert(0, 9 - chunk.size(), '0');
    digits.insert(0, chunk);
  }
  return digits.empty() ? "0" : digits;
}

std::uint64_t ExactCount::value() const {
  return limbs_.size() == 1 ? limbs_[0] : (static_cast<std::uint64_t>(limbs_[1]) << 32) | limbs_[0];
}

nlohmann::ordered_json count_json(const ExactCount& count) {
  return count.fits() ? nlohmann::ordered_json(count.value()) : nlohmann::ordered_json(count.text());
}

void append_member(nlohmann::ordered_json& object, const std::string& key, nlohmann::ordered_json value) {
  using Json = nlohmann::ordered_json;
  auto& members = static_cast<std::vector<std::pair<const std::string, Json>>&>(object.get_ref<Json::object_t&>());
  members.emplace_back(key, std::move(value));
}

nlohmann::ordered_json departures_json(const Game& game, const Profile& profile) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (int i = 0; i < game.vehicle_count(); ++i) {
    append_member(out, game.vehicle(i).id, game.slot_time(profile[static_cast<std::size_t>(i)]));
  }
  return out;
}

}  // namespace platoon
