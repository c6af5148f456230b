// The study's comparisons: each row's cells against W*, max Phi and the instance's NE
// checked by a brute force over every profile; the intervals against known values; the
// config keys that choose what is compared.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/instance.hpp"
#include "study/comparisons.hpp"
#include "study/intervals.hpp"
#include "study/study.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

namespace fs = std::filesystem;

TEST(Intervals, StudentTQuantilesAreTheTabulatedOnes) {
  EXPECT_NEAR(student_t95(1), 12.7062, 1e-4);
  EXPECT_NEAR(student_t95(9), 2.2622, 1e-4);
  EXPECT_NEAR(student_t95(29), 2.0452, 1e-4);
  EXPECT_NEAR(student_t95(100), 1.9840, 1e-4);  // the old table's 1.980 was a step
  EXPECT_EQ(student_t95(0), 0);
  const Interval i = student_t_mean({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(i.estimate, 2.5);
  EXPECT_NEAR(i.half_width(), 3.1824 * std::sqrt(5.0 / 3.0) / 2, 1e-3);
}

TEST(Intervals, WilsonStaysInsideZeroOneAndMatchesItsFormula) {
  const Interval i = wilson_share(3, 10);
  EXPECT_DOUBLE_EQ(i.estimate, 0.3);
  EXPECT_NEAR(i.low, 0.10779, 1e-5);
  EXPECT_NEAR(i.high, 0.60322, 1e-5);
  const Interval none = wilson_share(0, 10), all = wilson_share(10, 10);
  EXPECT_EQ(none.low, 0);
  EXPECT_NEAR(none.high, 0.27753, 1e-5);  // not degenerate at 0
  EXPECT_NEAR(all.low, 0.72247, 1e-5);
  EXPECT_EQ(all.high, 1);
  EXPECT_TRUE(std::isnan(wilson_share(0, 0).estimate));
}

TEST(Intervals, BootstrapIsDeterministicAndWithinTheSampleRange) {
  const std::vector<double> ratios = {1, 1, 0.9, 0.95, 1, 0.7, 1, 0.99};
  const Interval a = bootstrap_mean(ratios), b = bootstrap_mean(ratios);
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  EXPECT_LT(a.low, a.estimate);
  EXPECT_LT(a.estimate, a.high);
  EXPECT_GE(a.low, 0.7);
  EXPECT_LE(a.high, 1.0);
  const Interval constant = bootstrap_mean({1, 1, 1});
  EXPECT_EQ(constant.low, 1);
  EXPECT_EQ(constant.high, 1);
  // Wider for a more spread sample of the same mean.
  const Interval narrow = bootstrap_mean({0.5, 0.5, 0.6, 0.4}), wide = bootstrap_mean({0, 1, 0.9, 0.1});
  EXPECT_LT(narrow.high - narrow.low, wide.high - wide.low);
}

TEST(Intervals, CellsPrintNoNegativeZero) {
  EXPECT_EQ(fixed_cell(-1e-12, 2), "0.00");
  EXPECT_EQ(fixed_cell(-0.004, 2), "0.00");
  EXPECT_EQ(fixed_cell(-0.006, 2), "-0.01");
  EXPECT_EQ(bracket_cell({0.3, 0.1, 0.6}, 2), "0.30 [0.10, 0.60]");
  EXPECT_EQ(plus_minus_cell({-2, -3, -1}, 2), "-2.00 ± 1.00");
}

/// What a brute force over every profile knows of a game.
struct Truth {
  double w_star = -HUGE_VAL, max_potential = -HUGE_VAL;
  std::vector<double> equilibrium_welfares;  // ascending
};

Truth brute_force(const Game& game) {
  Truth t;
  const long long n = testing::profile_count(game);
  for (long long code = 0; code < n; ++code) {
    const Profile s = testing::decode_profile(game, code);
    const Evaluation ev = evaluate(game, s);
    t.w_star = std::max(t.w_star, ev.welfare);
    t.max_potential = std::max(t.max_potential, ev.potential);
    if (improvements(game, s).empty()) t.equilibrium_welfares.push_back(ev.welfare);
  }
  std::sort(t.equilibrium_welfares.begin(), t.equilibrium_welfares.end());
  return t;
}

class Comparisons : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("platoon-comparisons-" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_ / "files");
  }
  void TearDown() override { fs::remove_all(base_); }
  fs::path base_;
};

TEST_F(Comparisons, EveryRowsCellsAgreeWithABruteForce) {
  // Small games of every kind (non-monotone tables, asymmetric costs), crowded or not.
  Rng rng(46);
  std::map<std::string, Truth> truths;
  std::map<std::string, std::shared_ptr<Game>> games;
  for (int made = 0; made < 40;) {
    Instance instance = testing::random_small_instance(rng, 6, 6);
    auto game = std::make_shared<Game>(instance);
    if (testing::profile_count(*game) > 50000) continue;
    const std::string name = "g" + std::to_string(made++) + ".json";
    std::ofstream(base_ / "files" / name) << instance_to_json(instance);
    truths[name] = brute_force(*game);
    games[name] = game;
  }
  StudyConfig config = parse_study_config(
      R"({"format": "platoon-study/1", "solvers": ["best-response", "cooperative-local", "potential-max",
          "optimum", "enumerate"]})");
  config.instances_dir = (base_ / "files").string();
  StudyRun run;
  run.output_dir = (base_ / "out").string();
  run.threads = 2;
  run_study(config, run);
  const auto rows = testing::csv_rows(testing::slurp(base_ / "out" / "runs.csv"));
  const auto col = [&](const char* name) {
    const auto k = static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
    EXPECT_LT(k, rows[0].size()) << name;
    return k;
  };
  int ranked = 0, not_equilibria = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    const Truth& truth = truths.at(row[col("instance")]);
    const Game& game = *games.at(row[col("instance")]);
    std::istringstream times(row[col("departures")]);
    Profile s;
    double t = 0;
    while (times >> t) s.push_back(game.find_slot(t));
    const Evaluation ev = evaluate(game, s);
    const bool equilibrium = improvements(game, s).empty();
    const std::string where = row[col("instance")] + " " + row[col("solver")];
    EXPECT_EQ(row[col("is_equilibrium")], equilibrium ? "true" : "false") << where;
    ASSERT_FALSE(row[col("w_star")].empty()) << where;
    EXPECT_NEAR(std::stod(row[col("w_star")]), truth.w_star, 1e-9) << where;
    if (truth.w_star > 1e-9) {
      EXPECT_NEAR(std::stod(row[col("w_over_wstar")]), ev.welfare / truth.w_star, 1e-12);
    }
    EXPECT_NEAR(std::stod(row[col("max_potential")]), truth.max_potential, 1e-9) << where;
    EXPECT_EQ(row[col("at_potential_max")], ev.potential >= truth.max_potential - 1e-9 ? "true" : "false") << where;
    const auto& ws = truth.equilibrium_welfares;
    EXPECT_EQ(row[col("at_best_ne")], equilibrium && ev.welfare >= ws.back() - 1e-9 ? "true" : "false") << where;
    EXPECT_EQ(row[col("at_worst_ne")], equilibrium && ev.welfare <= ws.front() + 1e-9 ? "true" : "false") << where;
    if (!equilibrium) {
      EXPECT_EQ(row[col("ne_rank")], "") << where;
      ++not_equilibria;
      continue;
    }
    std::size_t above = 0, below = 0;
    for (double w : ws) {
      above += w > ev.welfare + 1e-9;
      below += w < ev.welfare - 1e-9;
    }
    EXPECT_EQ(row[col("ne_rank")], std::to_string(above + 1)) << where;
    const double ties = static_cast<double>(ws.size() - above - below);
    const double quantile =
        ws.size() == 1 ? 1.0 : (static_cast<double>(below) + (ties - 1) / 2) / static_cast<double>(ws.size() - 1);
    EXPECT_NEAR(std::stod(row[col("ne_quantile")]), quantile, 1e-12) << where;
    ++ranked;
  }
  EXPECT_GT(ranked, 60);
  EXPECT_GT(not_equilibria, 0);  // the cooperative search or W* off the NE set, somewhere
}

TEST_F(Comparisons, AReferenceTheStudyDoesNotRunIsAddedAndGivesWStar) {
  StudyConfig config = parse_study_config(
      R"({"format": "platoon-study/1", "vehicles": [5], "alphas": [600], "seeds": 3,
          "solvers": ["best-response"], "reference": "optimum"})");
  ASSERT_EQ(config.solvers.size(), 2u);
  EXPECT_EQ(config.solvers[1].label, "optimum");
  // It reads back from config.json to the same study.
  EXPECT_EQ(study_config_to_json(parse_study_config(study_config_to_json(config).dump())),
            study_config_to_json(config));
  StudyRun run;
  run.output_dir = (base_ / "out").string();
  run.threads = 1;
  run_study(config, run);
  const auto rows = testing::csv_rows(testing::slurp(base_ / "out" / "runs.csv"));
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  ASSERT_EQ(rows.size(), 1 + 3 * 2u);
  for (std::size_t r = 1; r < rows.size(); r += 2) {
    // W* is the optimum row's welfare, and the optimum's own ratio is 1.
    EXPECT_EQ(rows[r][col("w_star")], rows[r + 1][col("welfare")]);
    EXPECT_EQ(rows[r + 1][col("w_over_wstar")], "1");
    EXPECT_LE(std::stod(rows[r][col("w_over_wstar")]), 1.0);
  }
  const std::string md = testing::slurp(base_ / "out" / "summary.md");
  EXPECT_NE(md.find("## Against the social optimum W*"), std::string::npos);
  EXPECT_NE(md.find("| 5 | 600 | best-response | optimum | 3 |"), std::string::npos) << md;
}

TEST(ComparisonConfig, RefusesWhatItCannotCompareByName) {
  const auto refusal = [](const std::string& keys) {
    try {
      (void)parse_study_config(R"({"format": "platoon-study/1", "solvers": ["best-response", "optimum"], )" + keys +
                               "}");
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal(R"("compare": [["best-response", "logit2"]])").find("compare[0]: \"logit2\" is not a solver label"),
            std::string::npos);
  EXPECT_NE(refusal(R"("compare": [["optimum", "optimum"]])").find("with itself"), std::string::npos);
  EXPECT_NE(refusal(R"("compare": [["optimum"]])").find("compare[0]: expected a pair"), std::string::npos);
  EXPECT_NE(refusal(R"("reference": "best-response")").find("does not prove W*"), std::string::npos);
  EXPECT_NE(refusal(R"("reference": "nonesuch")").find("reference"), std::string::npos);
  EXPECT_EQ(refusal(R"("compare": [["best-response", "optimum"]], "reference": "optimum")"), "accepted");
}

TEST(ComparisonConfig, DefaultPairsAreEverySolverAgainstTheOptimumAndBestResponse) {
  const StudyConfig c = parse_study_config(
      R"({"format": "platoon-study/1", "solvers": ["cooperative-local", "best-response", "optimum", "enumerate"]})");
  std::vector<std::string> labels;
  std::vector<const SolverEntry*> entries;
  for (const StudySolver& s : c.solvers) {
    labels.push_back(s.label);
    entries.push_back(s.solver);
  }
  using Pairs = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ(default_comparisons(labels, entries), (Pairs{{"cooperative-local", "optimum"},
                                                         {"best-response", "optimum"},
                                                         {"enumerate", "optimum"},
                                                         {"cooperative-local", "best-response"},
                                                         {"enumerate", "best-response"}}));
}

}  // namespace
}  // namespace platoon
