// The `platoon` command end to end: exit codes, messages, generate -> solve -> evaluate.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "solvers/registry.hpp"
#include "tests/support.hpp"

namespace {

namespace fs = std::filesystem;

struct CommandRun {
  int status;
  std::string out;
  std::string err;
};

using platoon::testing::slurp;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("platoon-cli-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CommandRun run(const std::string& args) {
    const fs::path out = dir_ / "stdout";
    const fs::path err = dir_ / "stderr";
    const std::string command = std::string(PLATOON_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string();
    const int raw = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
  }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};

TEST_F(Cli, GenerateSolveEvaluateRoundTrip) {
  CommandRun gen = run("generate --network paper --vehicles 10 --alpha 1500 --seed 7");
  ASSERT_EQ(gen.status, 0) << gen.err;
  const fs::path inst = write("inst.json", gen.out);
  for (const char* solver : {"best-response", "cooperative-local"}) {
    CommandRun sol = run("solve " + inst.string() + " --solver " + solver);
    ASSERT_EQ(sol.status, 0) << sol.err;
    const auto solution = nlohmann::json::parse(sol.out);
    EXPECT_EQ(solution["format"], "platoon-solution/1");
    EXPECT_EQ(solution["solver"], solver);
    EXPECT_EQ(solution["departures"].size(), 10u);
    const fs::path file = write("sol.json", sol.out);
    CommandRun ev = run("evaluate " + inst.string() + " " + file.string());
    ASSERT_EQ(ev.status, 0) << ev.err;
    const auto report = nlohmann::json::parse(ev.out);
    // evaluate recomputes the same figures from the departures alone.
    EXPECT_EQ(report["welfare"], solution["welfare"]);
    EXPECT_EQ(report["potential"], solution["potential"]);
    EXPECT_EQ(report["departures"], solution["departures"]);
    if (std::string(solver) == "best-response") {
      EXPECT_TRUE(report["equilibrium"].get<bool>());
      EXPECT_TRUE(report["improvements"].empty());
    }
  }
}

TEST_F(Cli, EvaluateListsImprovementsAwayFromEquilibrium) {
  const fs::path inst = write("two.json", R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":1000}]},
    "saving":{"model":"follower","kp":0.01},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,100]},
                {"id":"B","destination":"v2","preferred":10,"window":[0,100]}]})");
  const fs::path sol = write("sol.json", R"({"format":"platoon-solution/1","departures":{"A":0,"B":10}})");
  CommandRun ev = run("evaluate " + inst.string() + " " + sol.string());
  ASSERT_EQ(ev.status, 0) << ev.err;
  const auto report = nlohmann::json::parse(ev.out);
  EXPECT_FALSE(report["equilibrium"].get<bool>());
  ASSERT_EQ(report["improvements"].size(), 2u);
  EXPECT_EQ(report["improvements"][0]["vehicle"], "A");
  EXPECT_EQ(report["improvements"][0]["to"], 10.0);
  EXPECT_NEAR(report["improvements"][0]["gain"].get<double>(), 4.0, 1e-12);
}

TEST_F(Cli, TraceListsMovesWithRoundTripTimes) {
  CommandRun gen = run("generate --network paper --vehicles 10 --alpha 1500 --seed 11");
  const fs::path inst = write("inst.json", gen.out);
  CommandRun sol = run("solve " + inst.string() + " --trace");
  ASSERT_EQ(sol.status, 0) << sol.err;
  const auto solution = nlohmann::json::parse(sol.out);
  ASSERT_TRUE(solution.contains("trace"));
  EXPECT_EQ(solution["trace"].size(), solution["stats"]["moves"].get<std::size_t>());
  const auto instance = nlohmann::json::parse(gen.out);
  // Departures are slots: each equals some vehicle's preferred time bit for bit.
  for (auto& [id, time] : solution["departures"].items()) {
    bool found = false;
    for (const auto& v : instance["vehicles"]) found = found || v["preferred"] == time;
    EXPECT_TRUE(found) << id;
  }
}

TEST_F(Cli, BadInputExitsTwoWithOneMessageAndNothingOnStdout) {
  const fs::path bad =
      write("bad.json",
            R"({"format":"platoon-instance/1","network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":5}]},
    "saving":{"model":"follower","kp":5e-5},"deviation":{"model":"linear","kt":0.015},
    "vehicles":[{"id":"1","destination":"v2","preferred":812.5,"window":[900,1900]}]})");
  CommandRun r = run("solve " + bad.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("vehicles[0].window: preferred 812.5 lies outside [900, 1900]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;

  CommandRun missing = run("solve " + (dir_ / "nope.json").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("cannot open"), std::string::npos);

  CommandRun unknown = run("solve " + bad.string() + " --solver simplex");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("unknown solver"), std::string::npos) << unknown.err;

  CommandRun args = run("generate --vehicles -3 --alpha 10");
  EXPECT_EQ(args.status, 2);
  EXPECT_TRUE(args.out.empty());
  CommandRun nothing = run("");
  EXPECT_EQ(nothing.status, 2);
  CommandRun bogus = run("frobnicate");
  EXPECT_EQ(bogus.status, 2);
}

TEST_F(Cli, BadSolutionFileIsRejectedWithItsPath) {
  CommandRun gen = run("generate --vehicles 3 --alpha 100 --seed 1");
  const fs::path inst = write("inst.json", gen.out);
  const fs::path sol = write("sol.json", R"({"format":"platoon-solution/1","departures":{"1":123456}})");
  CommandRun r = run("evaluate " + inst.string() + " " + sol.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("departures.1"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST_F(Cli, LimitReachedExitsThreeAndStillPrintsAProfile) {
  CommandRun gen = run("generate --vehicles 12 --alpha 300 --seed 2");
  const fs::path inst = write("inst.json", gen.out);
  for (const char* solver : {"enumerate", "optimum", "potential-max"}) {
    CommandRun r = run("solve " + inst.string() + " --solver " + solver + " --node-limit 3");
    EXPECT_EQ(r.status, 3) << solver << ": " << r.err;
    const auto solution = nlohmann::json::parse(r.out);
    EXPECT_EQ(solution["status"], "limit-reached");
    EXPECT_EQ(solution["departures"].size(), 12u);
  }
  if (!platoon::testing::has_engine("milp")) return;  // built without PLATOON_WITH_CBC
  CommandRun milp =
      run("solve " + inst.string() + " --solver optimum --engine milp --write-mps " + (dir_ / "m.mps").string());
  EXPECT_EQ(milp.status, 0) << milp.err;
  EXPECT_TRUE(fs::exists(dir_ / "m.mps"));
}

TEST_F(Cli, AnalyzeDynamicsGivesTheEndDistributionOfRandomOrderPlay) {
  if (platoon::find_solver("random-order") == nullptr) GTEST_SKIP() << "built without PLATOON_WITH_SUITESPARSE";
  const std::string inst = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-n10-a600-s3.json").string();
  CommandRun r = run("analyze dynamics " + inst + " --output " + (dir_ / "out").string() + " --no-plots");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto d = nlohmann::json::parse(r.out);
  EXPECT_EQ(d["format"], "platoon-dynamics/1");
  EXPECT_EQ(d["rule"], "best");
  EXPECT_TRUE(d["complete"].get<bool>());
  EXPECT_EQ(d["largest_component"], 1);
  double total = 0, at_max = 0;
  for (const auto& e : d["end_points"]) {
    total += e["probability"].get<double>();
    if (e["potential"].get<double>() >= d["potential_max"].get<double>() - 1e-9)
      at_max += e["probability"].get<double>();
    // Every end is a pure NE, by the evaluate command's own check.
    const fs::path sol =
        write("end.json", nlohmann::json({{"format", "platoon-solution/1"}, {"departures", e["departures"]}}).dump());
    const auto ev = nlohmann::json::parse(run("evaluate " + inst + " " + sol.string()).out);
    EXPECT_TRUE(ev["equilibrium"].get<bool>());
  }
  EXPECT_NEAR(total, 1, 1e-12);
  EXPECT_NEAR(at_max, d["potential_max_probability"].get<double>(), 1e-12);
  // The solver reports the same distribution; the files hold it too.
  const auto s = nlohmann::json::parse(run("solve " + inst + " --solver random-order").out);
  EXPECT_EQ(s["random_order"]["end_points"], d["end_points"]);
  EXPECT_EQ(s["random_order"]["expected_welfare"], d["expected_welfare"]);
  EXPECT_EQ(nlohmann::json::parse(slurp((dir_ / "out" / "dynamics.json").string()))["end_points"], d["end_points"]);
  const std::string csv = slurp((dir_ / "out" / "end_points.csv").string());
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), d["end_points"].size() + 1);

  // From a given profile: a best-response NE is already an end, with certainty.
  const fs::path ne = write("ne.json", run("solve " + inst + " --solver best-response").out);
  const auto from_ne = nlohmann::json::parse(run("analyze dynamics " + inst + " --start " + ne.string()).out);
  EXPECT_EQ(from_ne["reachable_profiles"], 1);
  EXPECT_EQ(from_ne["end_points"][0]["probability"], 1.0);
  EXPECT_EQ(from_ne["start"], nlohmann::json::parse(slurp(ne.string()))["departures"]);
}

TEST_F(Cli, AnalyzeDynamicsLogitAndItsRefusals) {
  if (platoon::find_solver("random-order") == nullptr) GTEST_SKIP() << "built without PLATOON_WITH_SUITESPARSE";
  const std::string inst = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-5-vehicles.json").string();
  CommandRun r = run("analyze dynamics " + inst + " --rule logit --beta 0.5,1");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto d = nlohmann::json::parse(r.out);
  ASSERT_EQ(d["points"].size(), 2u);
  for (const auto& p : d["points"]) {
    EXPECT_LE(p["closed_form_gap"].get<double>(), 1e-10);
    EXPECT_GT(p["hitting_time"].get<double>(), 1);
  }
  // The text says what its columns and its solve notes mean.
  CommandRun text = run("analyze dynamics " + inst + " --rule logit --beta 0.5,1 --format text");
  EXPECT_NE(text.out.find("Reading the table:"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("(beyond double precision)\": at this beta"), std::string::npos);
  EXPECT_NE(text.out.find("rerun with --method lu"), std::string::npos);
  // Ends of equal W and Phi come with their departures, so none reads as a repeat.
  CommandRun ends =
      run("analyze dynamics " + (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-n10-a600-s3.json").string() +
          " --format text");
  std::istringstream lines(ends.out);
  std::set<std::string> shown;
  int listed = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  p = ", 0) != 0) continue;
    ++listed;
    EXPECT_NE(line.find("departures (s): 1@"), std::string::npos) << line;
    EXPECT_TRUE(shown.insert(line.substr(line.find("departures"))).second) << "two ends with the same departures";
  }
  EXPECT_GE(listed, 2);
  // The chain's size is a limit (exit 3, the reason said), not bad input.
  CommandRun capped = run("analyze dynamics " + inst + " --rule logit --max-profiles 10");
  EXPECT_EQ(capped.status, 3) << capped.err;
  EXPECT_NE(nlohmann::json::parse(capped.out)["reason"].get<std::string>().find("max-profiles"), std::string::npos);
  CommandRun states = run("analyze dynamics " + inst + " --max-states 2");
  EXPECT_EQ(states.status, 3) << states.err;
  EXPECT_FALSE(nlohmann::json::parse(states.out)["complete"].get<bool>());
  // Bad input: exit 2, one message, nothing on stdout.
  for (const std::string& args :
       {"analyze dynamics " + inst + " --beta -1", "analyze dynamics " + inst + " --rule worst",
        std::string("analyze dynamics /nonexistent.json"), "analyze dynamics " + inst + " --start " + inst}) {
    CommandRun bad = run(args);
    EXPECT_EQ(bad.status, 2) << args;
    EXPECT_TRUE(bad.out.empty()) << args;
    EXPECT_FALSE(bad.err.empty()) << args;
  }
}

TEST_F(Cli, EnumerateReportsEquilibriaAndPrices) {
  CommandRun r = run("solve " + (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-n10-a1500-s7.json").string() +
                     " --solver enumerate");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto s = nlohmann::json::parse(r.out);
  EXPECT_EQ(s["status"], "optimal");
  EXPECT_EQ(s["equilibria"].size(), s["equilibrium_count"].get<std::size_t>());
  EXPECT_GE(s["price_of_anarchy"].get<double>(), s["price_of_stability"].get<double>());
  EXPECT_GE(s["social_optimum"].get<double>() + 1e-9, s["welfare"].get<double>());
}

TEST_F(Cli, NetworkGameByAlgorithmOneAndByBruteForce) {
  const std::string corridor = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "network" / "corridor.json").string();
  CommandRun r = run("network solve " + corridor);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto br = nlohmann::json::parse(r.out);
  EXPECT_EQ(br["format"], "platoon-network-solution/1");
  EXPECT_EQ(br["status"], "equilibrium");
  ASSERT_EQ(br["trucks"].size(), 6u);
  double welfare = 0;
  for (const auto& t : br["trucks"]) welfare += t["utility"].get<double>();
  EXPECT_NEAR(welfare, br["welfare"].get<double>(), 1e-9);
  // Trucks 1, 2 and 3 wait at h2 (or leave it) together: 2,600 s in Algorithm 1's NE.
  EXPECT_EQ(br["trucks"][0]["hubs"][0]["departure"], br["trucks"][2]["departure"]);
  r = run("network solve " + corridor + " --solver enumerate");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  EXPECT_EQ(all["equilibria"].size(), all["equilibrium_count"].get<std::size_t>());
  EXPECT_EQ(all["profiles"], 33000);
  bool found = false;  // Algorithm 1's NE is among them
  for (const auto& e : all["equilibria"]) found = found || e["trucks"] == br["trucks"];
  EXPECT_TRUE(found);
  // Refusals: exit 2, one line naming the file, nothing on stdout.
  r = run("network solve " + corridor + " --solver enumerate --max-profiles 100");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("more than the 100 (max-profiles)"), std::string::npos) << r.err;
  r = run("network solve " + (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-5-vehicles.json").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("format: expected \"platoon-network/1\""), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  // A generated corridor day: the same text for the same seed, and it solves.
  r = run("network generate --hubs 4 --trucks 50 --seed 3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(run("network generate --hubs 4 --trucks 50 --seed 3").out, r.out);
  EXPECT_NE(run("network generate --hubs 4 --trucks 50 --seed 4").out, r.out);
  const fs::path day = write("day.json", r.out);
  r = run("network solve " + day.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["trucks"].size(), 50u);
  r = run("network generate --hubs 1");
  EXPECT_EQ(r.status, 2);
}

TEST_F(Cli, FleetSolversReportACycleAndAGameWithoutFleetEquilibria) {
  if (platoon::find_solver("fleet-enumerate") == nullptr) GTEST_SKIP() << "built without the fleet family";
  const fs::path instances = fs::path(PLATOON_SOURCE_DIR) / "instances";
  // The worked cycle of docs/guide/fleets.md: A, B, A, B move and play is back at s = t.
  CommandRun r = run("solve " + (instances / "fleet-cycle.json").string() + " --solver fleet-best-response");
  ASSERT_EQ(r.status, 0) << r.err;
  auto s = nlohmann::json::parse(r.out);
  EXPECT_EQ(s["status"], "cycle");
  ASSERT_EQ(s["cycle"].size(), 4u);
  const std::vector<std::string> movers{"A", "B", "A", "B"};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(s["cycle"][k]["fleet"], movers[k]);
    EXPECT_GT(s["cycle"][k]["gain"].get<double>(), 1e-9);
  }
  EXPECT_NEAR(s["cycle"][0]["gain"].get<double>(), 8.0 - 7.5, 1e-9);
  EXPECT_NEAR(s["cycle"][1]["gain"].get<double>(), 160000 * 5e-5 * 2 / 3 - 4.5, 1e-9);
  EXPECT_EQ(s["departures"], nlohmann::json::parse(R"({"1": 300.0, "2": 0.0, "3": 800.0})"));
  // The text view lists each truck's owner and does not call the vehicles' Φ the game's.
  CommandRun text =
      run("solve " + (instances / "fleet-cycle.json").string() + " --solver fleet-best-response --format text");
  EXPECT_NE(text.out.find("vehicle  owner     destination"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("potential of the vehicles' game"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("(the fleets' game is not a potential game)"), std::string::npos);
  EXPECT_EQ(text.out.find("\npotential 0"), std::string::npos) << text.out;
  CommandRun plain = run("solve " + (instances / "fleet-cycle.json").string() + " --format text");
  EXPECT_EQ(plain.out.find("owner"), std::string::npos) << "vehicles as players: no owner column";
  EXPECT_NE(plain.out.find("\npotential 0"), std::string::npos) << plain.out;
  r = run("solve " + (instances / "fleet-cycle.json").string() + " --solver fleet-enumerate");
  s = nlohmann::json::parse(r.out);
  EXPECT_EQ(s["equilibrium_count"], 1);
  EXPECT_NEAR(s["price_of_anarchy"].get<double>(), 8.0, 1e-9);
  EXPECT_TRUE(s["sinks"].is_null());

  r = run("solve " + (instances / "fleet-no-equilibrium.json").string() + " --solver fleet-enumerate");
  ASSERT_EQ(r.status, 0) << r.err;
  s = nlohmann::json::parse(r.out);
  EXPECT_EQ(s["status"], "optimal");
  EXPECT_EQ(s["equilibrium_count"], 0);
  EXPECT_TRUE(s["price_of_anarchy"].is_null());
  ASSERT_EQ(s["sinks"]["cycles"].size(), 1u);
  const auto& sink = s["sinks"]["cycles"][0];
  EXPECT_NEAR(sink["probability"].get<double>(), 1.0, 1e-12);
  double total = 0;
  for (const auto& p : sink["profiles"]) total += p["stationary"].get<double>();
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_GE(sink["profiles"].size(), 2u);
  r = run("solve " + (instances / "fleet-no-equilibrium.json").string() + " --solver fleet-enumerate --format text");
  EXPECT_NE(r.out.find("no fleet NE"), std::string::npos) << r.out;
}

TEST_F(Cli, ExportNfgRefusesLargeGamesWithExitTwo) {
  CommandRun big = run("export-nfg " + (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-n10-a0-s1.json").string());
  EXPECT_EQ(big.status, 0);
  CommandRun gen = run("generate --vehicles 40 --alpha 1500 --seed 1");
  CommandRun refused = run("export-nfg " + write("big.json", gen.out).string());
  EXPECT_EQ(refused.status, 2);
  EXPECT_TRUE(refused.out.empty());
  EXPECT_NE(refused.err.find("payoffs"), std::string::npos);
}

TEST_F(Cli, ExportNfgRationalWritesTheSameGameInFractions) {
  const std::string paper = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-5-vehicles.json").string();
  CommandRun decimal = run("export-nfg " + paper);
  CommandRun rational = run("export-nfg " + paper + " --rational");
  ASSERT_EQ(rational.status, 0) << rational.err;
  const auto header = [](const std::string& nfg) { return nfg.substr(0, nfg.find("\n\n")); };
  EXPECT_EQ(header(decimal.out), header(rational.out));
  EXPECT_EQ(std::count(decimal.out.begin(), decimal.out.end(), '\n'),
            std::count(rational.out.begin(), rational.out.end(), '\n'));
  const std::string outcomes = rational.out.substr(rational.out.find("\n\n") + 2);
  EXPECT_NE(outcomes.find('/'), std::string::npos) << "fractions";
  EXPECT_EQ(outcomes.find_first_of(".eE"), std::string::npos) << "and no decimals";
}

TEST_F(Cli, SearchWorstWritesTheWorstInstancesOrNothing) {
  const fs::path bad = write("bad.json", R"({"objectives": ["stability-loss"], "evaluation": 10})");
  CommandRun refused = run("search-worst " + bad.string() + " --output " + (dir_ / "refused").string());
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.err.find(bad.string() + ": evaluation: unknown key"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir_ / "refused"));

  const fs::path config = write("search.json", R"({"vehicles": [3], "objectives": ["cooperative-loss"],
    "algorithms": ["random"], "evaluations": 50})");
  CommandRun ok = run("search-worst " + config.string() + " --no-plots --output " + (dir_ / "out").string());
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_TRUE(ok.out.empty());
  const std::string worst = slurp((dir_ / "out" / "worst.csv").string());
  EXPECT_NE(worst.find("cooperative-loss,3,"), std::string::npos) << worst;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "worst" / "cooperative-loss-n3.json"));
  EXPECT_NE(slurp((dir_ / "out" / "summary.md").string()).find("## cooperative-loss"), std::string::npos);
}

TEST_F(Cli, SolutionsAreByteIdenticalAcrossRunsTimingAside) {
  CommandRun gen = run("generate --network random --nodes 40 --vehicles 14 --alpha 900 --seed 21");
  const fs::path inst = write("inst.json", gen.out);
  for (const platoon::SolverEntry& entry : platoon::registered_solvers()) {
    const std::string solver = entry.name;
    auto strip = [](std::string text) {
      auto j = nlohmann::ordered_json::parse(text);
      j["stats"].erase("seconds");
      return j.dump();
    };
    const CommandRun a = run("solve " + inst.string() + " --trace --solver " + solver);
    const CommandRun b = run("solve " + inst.string() + " --trace --solver " + solver);
    ASSERT_EQ(a.status, 0) << a.err;
    EXPECT_EQ(strip(a.out), strip(b.out)) << solver;
  }
}

TEST_F(Cli, ShippedInstancesSolve) {
  int solved = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(PLATOON_SOURCE_DIR) / "instances")) {
    if (entry.path().extension() != ".json") continue;
    CommandRun r = run("solve " + entry.path().string());
    EXPECT_EQ(r.status, 0) << entry.path() << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "equilibrium") << entry.path();
    ++solved;
  }
  EXPECT_GE(solved, 5) << "instances/ lost its files";
}

TEST_F(Cli, SolverOptionsComeFromTheRegistryAndAreCheckedByName) {
  const std::string inst = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-5-vehicles.json").string();
  // An option of another solver: refused by name, nothing on stdout.
  CommandRun foreign = run("solve " + inst + " --solver best-response --engine milp");
  EXPECT_EQ(foreign.status, 2);
  EXPECT_TRUE(foreign.out.empty());
  EXPECT_NE(foreign.err.find("--engine: unknown option of solver best-response"), std::string::npos) << foreign.err;
  CommandRun range = run("solve " + inst + " --solver enumerate --option max-listed=-1");
  EXPECT_EQ(range.status, 2);
  EXPECT_NE(range.err.find("max-listed"), std::string::npos) << range.err;
  EXPECT_NE(range.err.find("outside"), std::string::npos) << range.err;
  CommandRun choice = run("solve " + inst + " --solver optimum --engine simplex");
  EXPECT_EQ(choice.status, 2);
  EXPECT_NE(choice.err.find("expected one of: "), std::string::npos) << choice.err;
  EXPECT_NE(choice.err.find("dp"), std::string::npos) << choice.err;
  if (platoon::testing::has_engine("milp")) {
    CommandRun mismatch =
        run("solve " + inst + " --solver optimum --engine dp --write-mps " + (dir_ / "x.mps").string());
    EXPECT_EQ(mismatch.status, 2);
    EXPECT_NE(mismatch.err.find("write-mps: is an option of engine milp"), std::string::npos) << mismatch.err;
    EXPECT_FALSE(fs::exists(dir_ / "x.mps"));
    // auto runs the engine whose options it is given, and refuses options of both.
    CommandRun mps = run("solve " + inst + " --solver optimum --write-mps " + (dir_ / "x.mps").string());
    EXPECT_EQ(mps.status, 0) << mps.err;
    EXPECT_TRUE(fs::exists(dir_ / "x.mps"));
    CommandRun both =
        run("solve " + inst + " --solver optimum --write-mps " + (dir_ / "y.mps").string() + " --pricing-from 10");
    EXPECT_EQ(both.status, 2);
    EXPECT_NE(both.err.find("choose one with --engine"), std::string::npos) << both.err;
    EXPECT_FALSE(fs::exists(dir_ / "y.mps"));
  }
  // The same option through --option, and a value that changes the answer's listing.
  CommandRun listed = run("solve " + inst + " --solver enumerate --option max-listed=1");
  ASSERT_EQ(listed.status, 0) << listed.err;
  const auto s = nlohmann::json::parse(listed.out);
  EXPECT_EQ(s["equilibria"].size(), 1u);
  EXPECT_GT(s["equilibrium_count"].get<int>(), 1);
  EXPECT_EQ(s["equilibria_listed"], false);
  // Listed in `platoon solvers` and in the solver's --help.
  CommandRun list = run("solvers");
  for (const platoon::SolverEntry& e : platoon::registered_solvers()) {
    EXPECT_NE(list.out.find(e.name + ": "), std::string::npos) << e.name;
    for (const platoon::OptionSpec& o : e.options)
      EXPECT_NE(list.out.find("--" + o.name + " <"), std::string::npos) << o.name;
  }
  CommandRun help = run("solve --solver enumerate --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("Options of solver enumerate"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("--max-listed <integer>  default 10000"), std::string::npos) << help.out;
  // The list over all solvers gives a shared option every solver's own description,
  // each with the solvers that use it (the help is wrapped: compare without whitespace).
  CommandRun all = run("solve --help");
  ASSERT_EQ(all.status, 0);
  const auto squeeze = [](std::string text) {
    std::erase_if(text, [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; });
    return text;
  };
  const std::string flat = squeeze(all.out);
  std::map<std::string, std::vector<std::string>> users;  // description of `arithmetic`, solvers
  for (const platoon::SolverEntry& e : platoon::registered_solvers()) {
    if (const platoon::OptionSpec* o = e.option("arithmetic")) users[o->description].push_back(e.name);
  }
  ASSERT_GE(users.size(), 2U) << "the dynamics and the maximisers describe it differently";
  for (const auto& [text, solvers] : users) {
    std::string owners;
    for (const std::string& name : solvers) owners += (owners.empty() ? "" : ",") + name;
    EXPECT_NE(flat.find(squeeze(text + " (" + owners + ")")), std::string::npos) << text;
  }
}

}  // namespace

namespace {

class CliRoughEdges : public Cli {};

TEST_F(CliRoughEdges, MessagesSayWhatIsWrongOnce) {
  CommandRun typo = run("slove x.json");
  EXPECT_EQ(typo.status, 2);
  EXPECT_NE(typo.err.find("unknown command \"slove\" (did you mean \"solve\"?)"), std::string::npos) << typo.err;
  const fs::path inst = write("inst.json", run("generate --vehicles 3 --alpha 100 --seed 1").out);
  CommandRun seconds = run("solve " + inst.string() + " --time-limit abc");
  EXPECT_EQ(seconds.status, 2);
  EXPECT_NE(seconds.err.find("--time-limit: expected a number of seconds"), std::string::npos) << seconds.err;
  CommandRun missing = run("evaluate " + inst.string() + " nosuch.json");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("platoon: nosuch.json: cannot open the file"), std::string::npos) << missing.err;
  EXPECT_EQ(missing.err.find("nosuch.json: nosuch.json"), std::string::npos) << missing.err;
  const fs::path misspelt =
      write("misspelt.json",
            R"({"format":"platoon-instance/1","network":{"origin":"a","edges":[{"from":"a","to":"b","lenght":1}]}})");
  CommandRun spelling = run("solve " + misspelt.string());
  EXPECT_NE(spelling.err.find("length: is required but missing (\"lenght\" is there instead"), std::string::npos)
      << spelling.err;
  CommandRun nodes = run("generate --network paper --nodes 30 --vehicles 3 --alpha 10");
  EXPECT_EQ(nodes.status, 2);
  EXPECT_NE(nodes.err.find("--nodes: applies to --network random only"), std::string::npos) << nodes.err;
}

TEST_F(CliRoughEdges, StandardInputTextReportsAndWholeOutputFiles) {
  const fs::path inst = write("inst.json", run("generate --vehicles 4 --alpha 300 --seed 2").out);
  // A solution piped into evaluate through "-", as text.
  const std::string piped = std::string(PLATOON_BINARY) + " solve " + inst.string() + " | " + PLATOON_BINARY +
                            " evaluate " + inst.string() + " - --format text > " + (dir_ / "eval.txt").string();
  ASSERT_EQ(std::system(piped.c_str()), 0);
  EXPECT_NE(slurp(dir_ / "eval.txt").find("an equilibrium: no vehicle gains"), std::string::npos);
  // The text report says what each solver computed.
  CommandRun en = run("solve " + inst.string() + " --solver enumerate --format text");
  EXPECT_NE(en.out.find("pure NE  "), std::string::npos) << en.out;
  EXPECT_NE(en.out.find("PoA      "), std::string::npos) << en.out;
  EXPECT_EQ(en.out.find("0 rounds"), std::string::npos) << en.out;
  CommandRun opt = run("solve " + inst.string() + " --solver optimum --format text");
  EXPECT_NE(opt.out.find("bound    W <= "), std::string::npos) << opt.out;
  // export-nfg writes its file whole or not at all, and a refusal names the instance.
  const fs::path big = write("big.json", run("generate --vehicles 40 --alpha 1500 --seed 1").out);
  CommandRun refused = run("export-nfg " + big.string() + " --output " + (dir_ / "big.nfg").string());
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.err.find(big.string() + ": export-nfg"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir_ / "big.nfg"));
  CommandRun small = run("export-nfg " + inst.string() + " --output " + (dir_ / "small.nfg").string());
  EXPECT_EQ(small.status, 0) << small.err;
  EXPECT_EQ(slurp(dir_ / "small.nfg").rfind("NFG 1 R", 0), 0u);
}

}  // namespace

namespace {

TEST_F(Cli, ARerunSaysItResumesAndFreshStartsAfresh) {
  const fs::path config = write("c.json", R"({"format": "platoon-study/1", "vehicles": [4], "alphas": [300],
    "seeds": 2, "solvers": ["best-response"]})");
  const std::string out = (dir_ / "out").string();
  CommandRun first = run("study " + config.string() + " --output " + out + " --no-plots");
  ASSERT_EQ(first.status, 0) << first.err;
  EXPECT_EQ(first.err.find("resuming"), std::string::npos) << first.err;
  std::ofstream(dir_ / "out" / "notes.txt") << "mine";
  CommandRun again = run("study " + config.string() + " --output " + out + " --no-plots");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(again.err.rfind("platoon study: resuming the study in " + out, 0), 0u) << again.err;  // the first line
  EXPECT_NE(again.err.find("--fresh starts afresh"), std::string::npos);
  EXPECT_NE(again.err.find("(2 resumed"), std::string::npos) << again.err;
  CommandRun fresh = run("study " + config.string() + " --output " + out + " --no-plots --fresh");
  ASSERT_EQ(fresh.status, 0) << fresh.err;
  EXPECT_NE(fresh.err.find("--fresh: removed"), std::string::npos) << fresh.err;
  EXPECT_NE(fresh.err.find("(0 resumed"), std::string::npos) << fresh.err;
  EXPECT_EQ(slurp(dir_ / "out" / "notes.txt"), "mine");  // only the study's own files go
}

}  // namespace

namespace {

TEST_F(Cli, PlotDrawsWithTheInstalledScriptAndRefusesAnUnknownKind) {
  // A study's plots, redrawn through the command (every build has the study).
  const fs::path config = write("c.json", R"({"format": "platoon-study/1", "vehicles": [4], "alphas": [300, 900],
    "seeds": 3, "solvers": ["best-response", "enumerate"]})");
  const std::string out = (dir_ / "out").string();
  ASSERT_EQ(run("study " + config.string() + " --output " + out + " --no-plots").status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "evolution.png"));
  CommandRun drawn = run("plot study " + out);
  ASSERT_EQ(drawn.status, 0) << drawn.err;
  EXPECT_GT(fs::file_size(dir_ / "out" / "evolution.png"), 1000u);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "plots.json"));
  // The logit branch's script, with its own arguments passed through.
  if (platoon::find_solver("logit") != nullptr) {
    const std::string inst = (fs::path(PLATOON_SOURCE_DIR) / "instances" / "paper-5-vehicles.json").string();
    CommandRun solved = run("solve " + inst + " --solver logit");
    ASSERT_EQ(solved.status, 0) << solved.err;
    const fs::path solution = write("logit.json", solved.out);
    CommandRun branch = run("plot logit " + solution.string() + " --csv " + (dir_ / "branch.csv").string() + " --png " +
                            (dir_ / "branch.png").string());
    ASSERT_EQ(branch.status, 0) << branch.err;
    EXPECT_GT(fs::file_size(dir_ / "branch.png"), 1000u);
    EXPECT_EQ(slurp(dir_ / "branch.csv").rfind("subgame,point,lambda", 0), 0u);
  }
  CommandRun unknown = run("plot histogram x");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("kind: histogram not in"), std::string::npos) << unknown.err;
}

}  // namespace
