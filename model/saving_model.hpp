#pragma once
/// Saving per metre f(n) of each member of a platoon of n on one road segment.

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace platoon {

/// f(n) >= 0, the saving per metre of each of the n members of a platoon on an edge
/// (the platoon's total saving shared equally). New models implement this interface.
class SavingModel {
 public:
  virtual ~SavingModel() = default;
  /// f(n) for n >= 1.
  virtual double per_metre(int n) const = 0;
  /// The model's name in instance files (`follower`, `table`).
  virtual std::string name() const = 0;
  /// The model as it is written in an instance file's `saving` member.
  virtual nlohmann::ordered_json to_json() const = 0;
};

/// The paper's model: followers save `kp` per metre, the leader nothing, shared equally:
/// f(n) = kp (n - 1) / n.
class FollowerSaving final : public SavingModel {
 public:
  explicit FollowerSaving(double kp) : kp_(kp) {}
  double per_metre(int n) const override { return kp_ * (n - 1) / n; }
  std::string name() const override { return "follower"; }
  nlohmann::ordered_json to_json() const override { return {{"model", name()}, {"kp", kp_}}; }
  double kp() const { return kp_; }

 private:
  double kp_;
};

/// A tabulated f: f(n) = values[min(n, K) - 1]. Need not be monotone.
class TableSaving final : public SavingModel {
 public:
  explicit TableSaving(std::vector<double> values) : values_(std::move(values)) {}
  double per_metre(int n) const override {
    const std::size_t k = values_.size();
    return values_[std::min<std::size_t>(static_cast<std::size_t>(n), k) - 1];
  }
  std::string name() const override { return "table"; }
  nlohmann::ordered_json to_json() const override { return {{"model", name()}, {"values", values_}}; }
  const std::vector<double>& values() const { return values_; }

 private:
  std::vector<double> values_;
};

}  // namespace platoon
