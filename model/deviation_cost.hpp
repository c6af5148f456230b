#pragma once
/// Deviation cost beta_i(s): what leaving at s instead of the preferred time t costs.

#include <nlohmann/json.hpp>
#include <string>

namespace platoon {

/// beta(s; t) >= 0 with beta(t; t) = 0. Contract every model must keep, since the
/// incremental best response values all unshared slots at once through it: beta is
/// non-increasing in s up to t and non-decreasing after t.
class DeviationCost {
 public:
  virtual ~DeviationCost() = default;
  virtual double cost(double slot, double preferred) const = 0;
  /// The model's name in instance files (`linear`, `asymmetric`).
  virtual std::string name() const = 0;
  /// The model as it is written in an instance file's `deviation` member.
  virtual nlohmann::ordered_json to_json() const = 0;
};

/// The paper's model: kt |s - t|.
class LinearDeviation final : public DeviationCost {
 public:
  explicit LinearDeviation(double kt) : kt_(kt) {}
  double cost(double slot, double preferred) const override {
    return slot < preferred ? kt_ * (preferred - slot) : kt_ * (slot - preferred);
  }
  std::string name() const override { return "linear"; }
  nlohmann::ordered_json to_json() const override { return {{"model", name()}, {"kt", kt_}}; }
  double kt() const { return kt_; }

 private:
  double kt_;
};

/// Different rates for leaving early and late: early (t - s) before t, late (s - t) after.
class AsymmetricDeviation final : public DeviationCost {
 public:
  AsymmetricDeviation(double early, double late) : early_(early), late_(late) {}
  double cost(double slot, double preferred) const override {
    return slot < preferred ? early_ * (preferred - slot) : late_ * (slot - preferred);
  }
  std::string name() const override { return "asymmetric"; }
  nlohmann::ordered_json to_json() const override { return {{"model", name()}, {"early", early_}, {"late", late_}}; }
  double early() const { return early_; }
  double late() const { return late_; }

 private:
  double early_;
  double late_;
};

}  // namespace platoon
