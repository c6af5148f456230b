// The study harness: CSV shape, equilibrium rows, resume after interruption, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/game_state.hpp"
#include "model/generator.hpp"
#include "model/instance.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "study/study.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

namespace fs = std::filesystem;

using testing::slurp;

/// runs.csv without the timing column, for byte comparisons.
std::string without_timing(const std::string& text) {
  const auto rows = testing::csv_rows(text);
  const std::size_t seconds =
      static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "seconds") - rows[0].begin());
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t k = 0; k < r.size(); ++k) {
      if (k != seconds) out += r[k];
      out += ",";
    }
    out += "\n";
  }
  return out;
}

class Study : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("platoon-study-" + std::to_string(::getpid()));
    fs::remove_all(base_);
    config_ = parse_study_config(R"({"format": "platoon-study/1", "alphas": [300, 1500], "seeds": 3})");
  }
  void TearDown() override { fs::remove_all(base_); }
  StudyOutcome run(const std::string& name, int threads, const std::atomic<bool>* cancel = nullptr) {
    StudyRun r;
    r.output_dir = (base_ / name).string();
    r.threads = threads;
    r.cancel = cancel;
    return run_study(config_, r);
  }
  fs::path base_;
  StudyConfig config_;
};

TEST_F(Study, WritesTheHeaderAndOneRowPerInstanceAndSolver) {
  const StudyOutcome o = run("a", 2);
  EXPECT_FALSE(o.interrupted);
  const auto rows = testing::csv_rows(slurp(base_ / "a" / "runs.csv"));
  ASSERT_EQ(rows.size(), 1 + 2 * 3 * 5u);
  EXPECT_EQ(rows[0], runs_columns(config_));
  for (std::size_t k = 1; k < rows.size(); ++k) EXPECT_EQ(rows[k].size(), runs_columns(config_).size()) << k;
  EXPECT_TRUE(fs::exists(base_ / "a" / "summary.csv"));
  EXPECT_TRUE(fs::exists(base_ / "a" / "summary.md"));
  EXPECT_TRUE(fs::exists(base_ / "a" / "evolution.csv"));
  EXPECT_FALSE(fs::exists(base_ / "a" / "INCOMPLETE"));
  // summary: one line per alpha x solver, plus the header
  EXPECT_EQ(testing::csv_rows(slurp(base_ / "a" / "summary.csv")).size(), 1 + 2 * 5u);
}

TEST_F(Study, EveryEquilibriumRowIsAnEquilibrium) {
  run("a", 2);
  const auto rows = testing::csv_rows(slurp(base_ / "a" / "runs.csv"));
  auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  int checked = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const auto& r = rows[k];
    const std::string solver = r[col("solver")];
    if (solver != "best-response" && solver != "enumerate" && solver != "potential-max") continue;
    const Game game =
        testing::paper_game(std::stoi(r[col("N")]), std::stod(r[col("alpha")]), std::stoull(r[col("seed")]));
    std::istringstream times(r[col("departures")]);
    Profile s;
    double t = 0;
    while (times >> t) s.push_back(game.find_slot(t));
    ASSERT_EQ(s.size(), static_cast<std::size_t>(game.vehicle_count()));
    EXPECT_TRUE(improvements(game, s).empty()) << solver << " row " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 2 * 3 * 3);
}

TEST_F(Study, SameBytesWhateverTheThreadCount) {
  run("one", 1);
  run("two", 2);
  EXPECT_EQ(without_timing(slurp(base_ / "one" / "runs.csv")), without_timing(slurp(base_ / "two" / "runs.csv")));
  EXPECT_EQ(slurp(base_ / "one" / "evolution.csv"), slurp(base_ / "two" / "evolution.csv"));
  // The summaries too, but for the timing columns (the last two).
  const auto a = testing::csv_rows(slurp(base_ / "one" / "summary.csv"));
  const auto b = testing::csv_rows(slurp(base_ / "two" / "summary.csv"));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].size(), b[k].size());
    for (std::size_t c = 0; c + 2 < a[k].size(); ++c) EXPECT_EQ(a[k][c], b[k][c]) << "row " << k << " column " << c;
  }
  EXPECT_EQ(a[1][3], "best-response");  // solvers in the config's order within a group
  EXPECT_EQ(a[5][3], "optimum");
}

TEST_F(Study, InterruptedRunResumesToTheSameRows) {
  run("full", 2);
  const std::string full = slurp(base_ / "full" / "runs.csv");

  // An interrupted run keeps its rows and says it is not finished.
  std::atomic<bool> cancel{true};
  const StudyOutcome stopped = run("resumed", 2, &cancel);
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_TRUE(fs::exists(base_ / "resumed" / "INCOMPLETE"));
  EXPECT_FALSE(fs::exists(base_ / "resumed" / "summary.csv"));

  // Simulate a stop in the middle of writing a row: 7 rows and half of the 8th.
  const auto lines = testing::csv_rows(full);
  std::string partial;
  std::istringstream in(full);
  std::string line;
  for (int k = 0; k < 8 && std::getline(in, line); ++k) partial += line + "\n";
  std::getline(in, line);
  partial += line.substr(0, line.size() / 2);
  std::ofstream(base_ / "resumed" / "runs.csv", std::ios::binary | std::ios::trunc) << partial;

  const StudyOutcome resumed = run("resumed", 1);
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_EQ(resumed.resumed, 7u);
  EXPECT_EQ(without_timing(slurp(base_ / "resumed" / "runs.csv")), without_timing(full));
  EXPECT_FALSE(fs::exists(base_ / "resumed" / "INCOMPLETE"));
}

TEST_F(Study, AResumeAfterTheEnumerationRanksTheNewRowsEquilibriaAlike) {
  run("full", 2);
  const std::string full = slurp(base_ / "full" / "runs.csv");
  // The first instance whole and the second's first three rows (best-response,
  // cooperative-local, enumerate) kept: potential-max's NE is ranked among NE whose list
  // is not in runs.csv, so the resumed run must list them again.
  std::istringstream in(full);
  std::string line, partial;
  for (int k = 0; k < 9 && std::getline(in, line); ++k) partial += line + "\n";
  fs::create_directories(base_ / "resumed");
  fs::copy_file(base_ / "full" / "config.json", base_ / "resumed" / "config.json");
  std::ofstream(base_ / "resumed" / "runs.csv", std::ios::binary | std::ios::trunc) << partial;
  const StudyOutcome resumed = run("resumed", 1);
  EXPECT_EQ(resumed.resumed, 8u);
  EXPECT_EQ(without_timing(slurp(base_ / "resumed" / "runs.csv")), without_timing(full));
  const auto rows = testing::csv_rows(full);
  const auto rank = static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "ne_rank") - rows[0].begin());
  EXPECT_FALSE(rows[9][rank].empty());  // potential-max of the second instance: ranked
}

TEST_F(Study, ResumeRecomputesRowsWhoseInstanceOrProgramChanged) {
  // An instance directory of two files, studied once.
  const fs::path files = base_ / "files";
  fs::create_directories(files);
  GeneratorOptions o;
  o.vehicles = 6;
  o.alpha = 600;
  for (std::uint64_t seed : {1, 2}) {
    o.seed = seed;
    std::ofstream(files / ("g" + std::to_string(seed) + ".json")) << instance_to_json(generate_instance(o));
  }
  config_ = parse_study_config(R"({"format": "platoon-study/1", "solvers": ["best-response", "optimum"]})");
  config_.instances_dir = files.string();
  EXPECT_EQ(run("out", 1).resumed, 0u);
  const auto before = testing::csv_rows(slurp(base_ / "out" / "runs.csv"));
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(before[0].begin(), before[0].end(), name) - before[0].begin());
  };

  // The same study again: every row is kept.
  const StudyOutcome same = run("out", 1);
  EXPECT_EQ(same.resumed, 4u);
  EXPECT_EQ(same.changed + same.reprogrammed, 0u);

  // kt 0.015 -> 0.5 in one file: its two rows are recomputed, with the new welfare.
  std::string text = slurp(files / "g2.json");
  text.replace(text.find("0.015"), 5, "0.5");
  std::ofstream(files / "g2.json", std::ios::trunc) << text;
  const StudyOutcome edited = run("out", 1);
  EXPECT_EQ(edited.resumed, 2u);
  EXPECT_EQ(edited.changed, 2u);
  const auto after = testing::csv_rows(slurp(base_ / "out" / "runs.csv"));
  ASSERT_EQ(after.size(), before.size());
  EXPECT_EQ(after[1][col("welfare")], before[1][col("welfare")]);  // g1 untouched
  EXPECT_NE(after[3][col("fingerprint")], before[3][col("fingerprint")]);
  EXPECT_NE(after[3][col("deviation_cost")], before[3][col("deviation_cost")]);

  // A row written by another build of the program is recomputed too.
  std::string runs = slurp(base_ / "out" / "runs.csv");
  const std::string version = program_version();
  runs.replace(runs.find(version), version.size(), std::string(version.size(), '0'));
  std::ofstream(base_ / "out" / "runs.csv", std::ios::binary | std::ios::trunc) << runs;
  const StudyOutcome rebuilt = run("out", 1);
  EXPECT_EQ(rebuilt.reprogrammed, 1u);
  EXPECT_EQ(rebuilt.resumed, 3u);
  EXPECT_EQ(without_timing(slurp(base_ / "out" / "runs.csv")).size(), without_timing(runs).size());
}

TEST_F(Study, PlotsSeparateEveryNumberOfVehicles) {
  config_ = parse_study_config(R"({"format": "platoon-study/1", "vehicles": [4, 6], "alphas": [300, 900], "seeds": 2,
    "solvers": ["best-response", "enumerate", "optimum"]})");
  run("plots", 2);
  std::ostringstream err;
  ASSERT_TRUE(draw_plots((base_ / "plots").string(), err)) << err.str();
  const auto plots = nlohmann::json::parse(slurp(base_ / "plots" / "plots.json"));
  for (const char* name : {"fig4a_fuel_saving", "fig4b_non_platooning", "poa_pos"}) {
    const auto& panels = plots.at(name).at("panels");
    ASSERT_EQ(panels.size(), 2u) << name;
    EXPECT_NE(panels[0]["title"].get<std::string>().find("N = 4, 2 seeds"), std::string::npos) << name;
    EXPECT_NE(panels[1]["title"].get<std::string>().find("N = 6, 2 seeds"), std::string::npos) << name;
    for (const auto& panel : panels) {
      ASSERT_FALSE(panel["series"].empty()) << name;
      // One point per alpha: a line that mixed N would visit each alpha twice.
      for (const auto& line : panel["series"]) EXPECT_EQ(line["x"], nlohmann::json::array({300.0, 900.0})) << name;
    }
  }
  EXPECT_TRUE(fs::exists(base_ / "plots" / "fig4a_fuel_saving.svg"));
  EXPECT_TRUE(fs::exists(base_ / "plots" / "runtimes.png"));
}

TEST_F(Study, InstanceFilesAreCheckedUpFrontAndGroupedByName) {
  const fs::path files = base_ / "mixed";
  fs::create_directories(files);
  GeneratorOptions o;
  o.vehicles = 5;
  for (std::uint64_t seed : {1, 2}) {
    o.seed = seed;
    o.alpha = 300;
    Instance a = generate_instance(o);
    a.name = "low-s" + std::to_string(seed);
    std::ofstream(files / (a.name + ".json")) << instance_to_json(a);
    o.alpha = 3000;
    Instance b = generate_instance(o);
    b.name = "high-s" + std::to_string(seed);
    std::ofstream(files / (b.name + ".JSON")) << instance_to_json(b);  // the extension in any case
  }
  std::ofstream(files / "notes.json") << R"({"comment": "not an instance"})";
  config_ = parse_study_config(R"({"format": "platoon-study/1", "solvers": ["best-response"]})");
  config_.instances_dir = files.string();
  try {
    run("refused", 1);
    ADD_FAILURE() << "a directory with a bad file was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(e.reason().find("notes.json: format: is required but missing"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("nothing was solved"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(base_ / "refused"));
  std::ostringstream warnings;
  config_.skip_bad_files = true;
  config_.warnings = &warnings;
  run("skipped", 1);
  EXPECT_NE(warnings.str().find("left out 1 files"), std::string::npos) << warnings.str();
  EXPECT_FALSE(fs::exists(base_ / "skipped" / "evolution.csv")) << "the paper's example has nothing to do with files";
  // Two groups of two files each, not one pool of four.
  const auto summary = testing::csv_rows(slurp(base_ / "skipped" / "summary.csv"));
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_EQ(summary[1][2], "high");
  EXPECT_EQ(summary[1][4], "2");
  EXPECT_EQ(summary[2][2], "low");
  // The saved config is one of files: it names them and no paper defaults.
  const std::string saved = slurp(base_ / "skipped" / "config.json");
  EXPECT_EQ(saved.find("alphas"), std::string::npos) << saved;
  EXPECT_EQ(study_config_to_json(parse_study_config(saved)).dump(), study_config_to_json(config_).dump());
}

TEST_F(Study, RefusesToResumeADifferentStudy) {
  run("a", 2);
  config_.seeds = 4;
  EXPECT_THROW(run("a", 2), InvalidInput);
}

TEST(StudyConfig, RejectsUnknownAndInvalidKeysByName) {
  auto rejects = [](const std::string& text, const std::string& path) {
    try {
      parse_study_config(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.path(), path) << e.what();
    }
  };
  rejects(R"({"format": "platoon-study/1", "seed": 3})", "seed");
  rejects(R"({"format": "platoon-study/1", "seeds": 0})", "seeds");
  rejects(R"({"format": "platoon-study/1", "solvers": ["simplex"]})", "solvers[0]");
  rejects(R"({"format": "platoon-study/1", "alphas": {"from": 0, "to": 10}})", "alphas.step");
  rejects(R"({"format": "platoon-study/1", "limits": {"time": 3}})", "limits.time");
  rejects(R"({"format": "platoon-study/1", "window": -1})", "window");
  rejects(R"({"format": "platoon-study/1", "network": "paper", "nodes": 30})", "nodes");
  rejects(R"({"format": "platoon-study/2"})", "format");
  rejects(R"({"format": "platoon-study/1", "saving": {"model": "follower", "kp": -1}})", "saving.kp");
  rejects(R"({"format": "platoon-study/1", "fleets": {"counts": [0]}})", "fleets.counts[0]");
  rejects(R"({"format": "platoon-study/1", "fleets": {"counts": [2], "split": "size"}})", "fleets.split");
  rejects(R"({"format": "platoon-study/1", "fleets": {"count": [2]}})", "fleets.counts");
  rejects(R"({"format": "platoon-study/1", "fleets": {"shares": [0, 0]}})", "fleets.shares");
  rejects(R"({"format": "platoon-study/1", "fleets": {"shares": [1], "counts": [2]}})", "fleets.shares");
  rejects(R"({"format": "platoon-study/1", "instances": "x", "fleets": {"counts": [2]}})", "fleets");
  rejects(R"({"format": "platoon-study/1", "window": []})", "window");
  rejects(R"({"format": "platoon-study/1", "window": [500, -1]})", "window[1]");
  rejects(R"({"format": "platoon-study/1", "window": [500, 500]})", "window[1]");
  rejects(R"({"format": "platoon-study/1", "window": [500, 900], "fleets": {"counts": [2]}})", "window");
  const StudyConfig c =
      parse_study_config(R"({"format": "platoon-study/1", "alphas": {"from": 0, "to": 1500, "step": 500}})");
  EXPECT_EQ(c.alphas, (std::vector<double>{0, 500, 1000, 1500}));
}

TEST_F(Study, OwnersSplitTheSameTrucksAndTheSummaryComparesBothGames) {
  if (find_solver("fleet-enumerate") == nullptr) GTEST_SKIP() << "built without the fleet family";
  config_ = parse_study_config(R"({"format": "platoon-study/1", "alphas": [600], "seeds": 4,
    "fleets": {"counts": [1, 3], "split": "destination"},
    "solvers": ["best-response", "enumerate", "optimum", "fleet-best-response", "fleet-enumerate"],
    "example": {"vehicles": 0, "alpha": 0, "seed": 1}})");
  // The saved config reads back to the same owners.
  const StudyConfig again = parse_study_config(study_config_to_json(config_).dump());
  EXPECT_EQ(again.fleets, config_.fleets);
  EXPECT_EQ(again.fleet_split, "destination");
  run("owners", 2);
  const auto rows = testing::csv_rows(slurp((base_ / "owners" / "runs.csv").string()));
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  ASSERT_EQ(rows.size(), 1u + 4 * 2 * 5);
  std::map<std::string, std::string> vehicle_departures;  // seed -> best-response's, k = 1
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    const std::string group = row[column("group")];
    ASSERT_TRUE(group == "fleets-1" || group == "fleets-3") << group;
    // The trucks, hence the vehicle game, are the same for every number of owners.
    if (row[column("solver")] == "best-response") {
      auto [it, fresh] = vehicle_departures.try_emplace(row[column("seed")], row[column("departures")]);
      if (!fresh) {
        EXPECT_EQ(it->second, row[column("departures")]);
      }
    }
    // One owner of everything plays the social optimum.
    if (group == "fleets-1" && row[column("solver")] == "fleet-enumerate") {
      EXPECT_EQ(row[column("poa")], "1");
    }
  }
  const auto fleets = testing::csv_rows(slurp((base_ / "owners" / "fleets.csv").string()));
  ASSERT_EQ(fleets.size(), 3u);
  EXPECT_EQ(fleets[0][1], "fleets");
  EXPECT_EQ(fleets[1][1], "1");
  EXPECT_EQ(fleets[0][8], "fleet_brd_loss");
  EXPECT_EQ(fleets[1][8], "0") << "one owner's dynamics end at W*";
  EXPECT_NE(slurp((base_ / "owners" / "summary.md").string()).find("Fleet owners against single trucks"),
            std::string::npos);
}

TEST_F(Study, EveryWindowWidthGivesItsOwnDrawsAndGroup) {
  config_ = parse_study_config(R"({"format": "platoon-study/1", "vehicles": [6], "alphas": [900], "seeds": 2,
    "window": [200, 700], "solvers": ["best-response", "optimum"], "example": {"vehicles": 0, "alpha": 0, "seed": 1}})");
  EXPECT_EQ(config_.windows, (std::vector<double>{200, 700}));
  // The saved config reads back to the same widths; one width is saved as a number.
  EXPECT_EQ(parse_study_config(study_config_to_json(config_).dump()).windows, config_.windows);
  EXPECT_TRUE(study_config_to_json(parse_study_config(R"({"format": "platoon-study/1", "window": [300]})"))
                  .at("window")
                  .is_number());
  run("widths", 2);
  const auto rows = testing::csv_rows(slurp((base_ / "widths" / "runs.csv").string()));
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 2);
  std::set<std::string> instances;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    const std::string width = row[column("group")] == "window-200" ? "200" : "700";
    ASSERT_TRUE(row[column("group")] == "window-" + width) << row[column("group")];
    // The row's instance is the generator's draw with that width.
    GeneratorOptions o;
    o.vehicles = 6;
    o.alpha = 900;
    o.window = std::stod(width);
    o.seed = std::stoull(row[column("seed")]);
    const Game game(generate_instance(o));
    EXPECT_EQ(row[column("instance")], game.instance().name + "-w" + width);
    instances.insert(row[column("instance")]);
    if (row[column("solver")] == "optimum") {
      const Result opt = require_solver("optimum", "test").solve(game, Options{});
      EXPECT_EQ(row[column("welfare")], format_number(evaluate(game, opt.profile).welfare)) << row[column("instance")];
    }
  }
  EXPECT_EQ(instances.size(), 4u);
  EXPECT_NE(slurp((base_ / "widths" / "summary.md").string()).find("optimum (window-700)"), std::string::npos);
}

TEST_F(Study, SavedConfigRerunsTheSameStudy) {
  run("a", 2);
  const StudyConfig saved = parse_study_config(slurp(base_ / "a" / "config.json"));
  EXPECT_EQ(study_config_to_json(saved).dump(), study_config_to_json(config_).dump());
  StudyRun again;
  again.output_dir = (base_ / "a").string();
  const StudyOutcome o = run_study(saved, again);  // same study: every row is resumed
  EXPECT_EQ(o.rows, 2 * 3 * 5u);                   // 2 alphas x 3 seeds x the paper's 5 solvers
  EXPECT_EQ(o.resumed, o.rows);
}

TEST_F(Study, SolverOptionsAndLabelsGiveTheirOwnRowsAndLimitsAreCountedByStatus) {
  if (!testing::has_engine("milp")) GTEST_SKIP() << "built without PLATOON_WITH_CBC";
  config_ = parse_study_config(R"({"format": "platoon-study/1", "alphas": [1500], "seeds": 2, "vehicles": [12],
    "solvers": ["best-response", {"solver": "enumerate", "label": "enumerate-capped", "options": {"max-listed": 1}},
                {"solver": "optimum", "label": "optimum-milp", "options": {"engine": "milp"}}],
    "limits": {"nodes": 3}})");
  const StudyOutcome o = run("opts", 1);
  const auto rows = testing::csv_rows(slurp(base_ / "opts" / "runs.csv"));
  ASSERT_EQ(rows.size(), 1 + 2 * 3u);
  auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  ASSERT_LT(col("equilibrium_count"), rows[0].size());
  std::size_t limited = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    limited += rows[k][col("status")] == "limit-reached";
    if (rows[k][col("status")] == "limit-reached") {
      EXPECT_FALSE(rows[k][col("stopped_by")].empty()) << k;
    }
  }
  EXPECT_EQ(rows[2][col("solver")], "enumerate-capped");
  EXPECT_EQ(rows[3][col("solver")], "optimum-milp");
  EXPECT_GT(limited, 0u);
  EXPECT_EQ(o.limit_rows, limited);
}

TEST(StudyConfig, RefusesBadSolverOptionsByName) {
  auto rejects = [](const std::string& solvers, const std::string& path, const std::string& reason) {
    try {
      parse_study_config(R"({"format": "platoon-study/1", "solvers": )" + solvers + "}");
      ADD_FAILURE() << "accepted " << solvers;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.path(), path) << e.what();
      EXPECT_NE(e.reason().find(reason), std::string::npos) << e.what();
    }
  };
  rejects(R"([{"solver": "optimum", "options": {"engin": "dp"}}])", "solvers[0].options.engin",
          "unknown option of solver optimum");
  rejects(R"([{"solver": "enumerate", "options": {"max-listed": -3}}])", "solvers[0].options.max-listed", "outside");
  rejects(R"([{"solver": "optimum", "options": {"engine": "simplex"}}])", "solvers[0].options.engine",
          "expected one of");
  rejects(R"([{"solver": "best-response", "options": {"incremental": 1}}])", "solvers[0].options.incremental",
          "must be a bool");
  rejects(R"(["optimum", "optimum"])", "solvers[1]", "appears twice");
  rejects(R"([{"solver": "optimum", "lable": "x"}])", "solvers[0].lable", "unknown key");
}

TEST(StudyConfig, RefusesAbsurdWorkUnlessForced) {
  StudyConfig c = parse_study_config(R"({"format": "platoon-study/1", "seeds": 10000000, "vehicles": [10, 20]})");
  StudyRun r;
  r.output_dir = (fs::temp_directory_path() / "platoon-absurd").string();
  EXPECT_THROW(run_study(c, r), InvalidInput);
  EXPECT_FALSE(fs::exists(r.output_dir));
}

TEST_F(Study, TheSummaryComparesTheLogitSelectionWithTheOtherConcepts) {
  if (find_solver("logit") == nullptr) GTEST_SKIP() << "built without the logit family";
  config_ = parse_study_config(R"({"format": "platoon-study/1", "vehicles": [5], "alphas": [600], "seeds": 4,
    "solvers": ["best-response", "potential-max", "enumerate", "logit"],
    "example": {"vehicles": 0, "alpha": 0, "seed": 1}})");
  run("logit", 2);
  const auto rows = testing::csv_rows(slurp((base_ / "logit" / "runs.csv").string()));
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  ASSERT_EQ(rows.size(), 1u + 4 * 4);
  // Every logit row is an NE whose welfare lies between the worst and the best NE.
  std::map<std::string, std::pair<double, double>> range;  // seed -> (worst, best) NE welfare
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r][column("solver")] == "enumerate") {
      range[rows[r][column("seed")]] = {std::stod(rows[r][column("worst_welfare")]),
                                        std::stod(rows[r][column("welfare")])};
    }
  }
  int logit_rows = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r][column("solver")] != "logit") continue;
    ++logit_rows;
    EXPECT_EQ(rows[r][column("status")], "equilibrium");
    const auto [worst, best] = range.at(rows[r][column("seed")]);
    const double w = std::stod(rows[r][column("welfare")]);
    EXPECT_GE(w, worst - 1e-9);
    EXPECT_LE(w, best + 1e-9);
    EXPECT_FALSE(rows[r][column("logit_lambda")].empty());
  }
  EXPECT_EQ(logit_rows, 4);
  const std::string md = slurp((base_ / "logit" / "summary.md").string());
  const auto table = md.find("## The logit selection against the other concepts");
  ASSERT_NE(table, std::string::npos);
  EXPECT_NE(md.find("| 5 | 600 | 4 | ", table), std::string::npos);
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(StudyConfig, AnUnknownKeyNamesTheKnownKeyItIsNearest) {
  auto message = [](const std::string& text) {
    try {
      (void)parse_study_config(text);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(R"({"format": "platoon-study/1", "vehicle": [5]})"),
            "vehicle: unknown key (did you mean \"vehicles\"?)");
  EXPECT_EQ(message(R"({"format": "platoon-study/1", "alpha": [100]})"),
            "alpha: unknown key (did you mean \"alphas\"?)");
  // Nothing near: no guess.
  EXPECT_EQ(message(R"({"format": "platoon-study/1", "colour": 1})"), "colour: unknown key");
  // A key that is present is not offered for another.
  EXPECT_EQ(message(R"({"format": "platoon-study/1", "seeds": 2, "seedz": 3})"), "seedz: unknown key");
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(Summary, SaysWhatItsColumnsMeanAndClipsIntervalsToTheirRange) {
  const fs::path dir = fs::temp_directory_path() / ("platoon-summary-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  StudyRun run;
  run.output_dir = dir.string();
  // Five draws of four trucks at alpha 1500: shares of 0, 0, 0, 0 and 0.5 travelling alone
  // (mean 0.1, half-width 0.17): the interval would reach below 0.
  (void)run_study(parse_study_config(R"({"format": "platoon-study/1", "vehicles": [4], "alphas": [1500],
    "seeds": 5, "solvers": ["best-response", "enumerate"], "example": {"vehicles": 0}})"),
                  run);
  const std::string md = testing::slurp(dir / "summary.md");
  EXPECT_NE(md.find("`limit` those whose solve a limit stopped"), std::string::npos) << md;
  EXPECT_NE(md.find("welfare in $ per instance"), std::string::npos);
  const auto rows = testing::csv_rows(testing::slurp(dir / "runs.csv"));
  const auto col =
      static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "non_platooning_share") - rows[0].begin());
  std::vector<double> shares;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (rows[k][5] == "best-response") shares.push_back(std::stod(rows[k][col]));
  }
  ASSERT_EQ(shares.size(), 5u);
  double mean = 0, var = 0;
  for (double x : shares) mean += x / 5;
  for (double x : shares) var += (x - mean) * (x - mean) / 4;
  const double half = 2.776445105 * std::sqrt(var / 5);  // Student t, 4 degrees of freedom
  ASSERT_LT(mean - half, 0) << "the draw no longer crosses 0: pick seeds that do";
  char cell[64];
  std::snprintf(cell, sizeof cell, "| %.3f [0.000, %.3f] |", mean, mean + half);
  EXPECT_NE(md.find(cell), std::string::npos) << cell << "\n" << md;
  // PoA and PoS are never drawn below 1.
  EXPECT_EQ(md.find("[0.9"), std::string::npos) << md;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(StudyConfig, WithoutAnExampleTheEvolutionIsOneOfTheStudysOwnDraws) {
  const StudyConfig c = parse_study_config(R"({"format": "platoon-study/1", "vehicles": [15, 6], "alphas": [300, 900],
    "first_seed": 4, "seeds": 2})");
  EXPECT_EQ(c.example_vehicles, 6);
  EXPECT_EQ(c.example_alpha, 900);
  EXPECT_EQ(c.example_seed, 4u);
  const fs::path dir = fs::temp_directory_path() / ("platoon-evolution-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_evolution(c, dir.string());
  const auto rows = testing::csv_rows(testing::slurp(dir / "evolution.csv"));
  ASSERT_GT(rows.size(), 6u);
  EXPECT_EQ(rows[0].back(), "instance");
  EXPECT_EQ(rows[1].back(), "paper-n6-a900-s4");  // a draw the study itself solves
  // The paper's study keeps the paper's example.
  EXPECT_EQ(StudyConfig().example_vehicles, 5);
  EXPECT_EQ(StudyConfig().example_seed, 1854u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(InstanceFileStudy, RowsAreNamedByTheirFilesAndGroupedByTheInstancesNames) {
  const fs::path dir = fs::temp_directory_path() / ("platoon-files-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "in");
  GeneratorOptions o;
  o.vehicles = 5;
  o.alpha = 300;
  for (std::uint64_t seed : {1, 2}) {
    o.seed = seed;
    std::ofstream(dir / "in" / ("day" + std::to_string(seed) + ".json")) << instance_to_json(generate_instance(o));
  }
  StudyConfig c = parse_study_config(R"({"format": "platoon-study/1", "solvers": ["best-response"]})");
  c.instances_dir = (dir / "in").string();
  StudyRun run;
  run.output_dir = (dir / "out").string();
  (void)run_study(c, run);
  const auto rows = testing::csv_rows(testing::slurp(dir / "out" / "runs.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][0], "day1.json");
  EXPECT_EQ(rows[2][0], "day2.json");
  EXPECT_EQ(rows[1][4], "paper-n5-a300");  // group: the instances' own names without their seeds
  EXPECT_EQ(rows[2][4], "paper-n5-a300");
  const std::string md = testing::slurp(dir / "out" / "summary.md");
  EXPECT_NE(md.find("Rows are named by their instance files; `group` pools them"), std::string::npos) << md;
  EXPECT_NE(md.find("| N | group |"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace platoon
