// Studies past one process: shards merged into one run, resuming after a crash, and MPI
// ranks (end to end through the command; skipped, saying so, when the MPI build is off).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "model/errors.hpp"
#include "study/study.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

namespace fs = std::filesystem;

using testing::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// A CSV without the columns named `drop` (the timing ones), for byte comparisons.
std::string without(const std::string& text, const std::set<std::string>& drop) {
  const std::vector<std::string> lines = lines_of(text);
  if (lines.empty()) return "";
  const std::vector<std::string> header = csv_cells(lines[0]);
  std::string out;
  for (const std::string& line : lines) {
    const std::vector<std::string> cells = csv_cells(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    for (std::size_t k = 0; k < cells.size() && k < header.size(); ++k) {
      if (drop.count(header[k]) == 0) out += cells[k] + ",";
    }
    out += "\n";
  }
  return out;
}
const std::set<std::string> kRunsTiming = {"seconds"};
const std::set<std::string> kSummaryTiming = {"seconds_mean", "seconds_ci95"};

/// What a merged or distributed run must equal: the single run's files, timing aside.
void expect_same_study(const fs::path& a, const fs::path& b) {
  EXPECT_EQ(without(slurp(a / "runs.csv"), kRunsTiming), without(slurp(b / "runs.csv"), kRunsTiming));
  EXPECT_EQ(without(slurp(a / "summary.csv"), kSummaryTiming), without(slurp(b / "summary.csv"), kSummaryTiming));
  EXPECT_EQ(slurp(a / "config.json"), slurp(b / "config.json"));
  EXPECT_EQ(slurp(a / "evolution.csv"), slurp(b / "evolution.csv"));
  EXPECT_FALSE(fs::exists(b / "INCOMPLETE"));
  EXPECT_FALSE(fs::exists(b / "landed.csv"));
}

constexpr const char* kConfig =
    R"({"format": "platoon-study/1", "vehicles": [4, 8], "alphas": [0, 600, 1500], "seeds": 4})";

class Distributed : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("platoon-distributed-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(base_);
    fs::create_directories(base_);
    config_ = parse_study_config(kConfig);
  }
  void TearDown() override { fs::remove_all(base_); }
  StudyOutcome run(const std::string& name, StudyShard shard = {}, const StudyConfig* config = nullptr) {
    StudyRun r;
    r.output_dir = (base_ / name).string();
    r.threads = 2;
    r.shard = shard;
    return run_study(config != nullptr ? *config : config_, r);
  }
  std::vector<std::string> shard_dirs(int count) {
    std::vector<std::string> dirs;
    for (int k = 1; k <= count; ++k) {
      const std::string name = "shard" + std::to_string(k);
      run(name, StudyShard{k, count});
      dirs.push_back((base_ / name).string());
    }
    return dirs;
  }
  fs::path base_;
  StudyConfig config_;
};

TEST(Shard, ParsesIOfKAndRefusesEverythingElse) {
  const StudyShard s = parse_shard("3/8");
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 8);
  for (const char* bad : {"0/3", "4/3", "3", "3/", "/3", "1/0", "a/b", "1/3x", "-1/3", "1 / 3 4"}) {
    EXPECT_THROW(parse_shard(bad), InvalidInput) << bad;
  }
}

TEST_F(Distributed, ShardsPartitionTheInstancesAndMergeIntoTheSingleRun) {
  run("one");
  const std::vector<std::string> dirs = shard_dirs(3);
  std::vector<std::size_t> seen;
  std::size_t rows = 0;
  for (const std::string& dir : dirs) {
    const nlohmann::json j = nlohmann::json::parse(slurp(fs::path(dir) / "shard.json"));
    const auto mine = j.at("instances").get<std::vector<std::size_t>>();
    EXPECT_FALSE(mine.empty()) << dir;
    seen.insert(seen.end(), mine.begin(), mine.end());
    rows += lines_of(slurp(fs::path(dir) / "runs.csv")).size() - 1;
    // A shard's summaries would be of part of the study: it writes none.
    EXPECT_FALSE(fs::exists(fs::path(dir) / "summary.csv"));
    EXPECT_EQ(slurp(fs::path(dir) / "config.json"), slurp(base_ / "one" / "config.json"));
  }
  std::sort(seen.begin(), seen.end());
  std::vector<std::size_t> all(2 * 3 * 4);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  EXPECT_EQ(seen, all);  // every instance in exactly one shard
  EXPECT_EQ(rows, all.size() * 5);

  // In any order of the directories.
  const MergeOutcome merged = merge_shards({dirs[2], dirs[0], dirs[1]}, (base_ / "merged").string());
  EXPECT_EQ(merged.shards, 3);
  EXPECT_EQ(merged.rows, all.size() * 5);
  expect_same_study(base_ / "one", base_ / "merged");
}

TEST_F(Distributed, TheSameShardIsTheSameInstancesOnEveryRun) {
  run("a", StudyShard{2, 4});
  run("b", StudyShard{2, 4});
  EXPECT_EQ(slurp(base_ / "a" / "shard.json"), slurp(base_ / "b" / "shard.json"));
  EXPECT_EQ(without(slurp(base_ / "a" / "runs.csv"), kRunsTiming),
            without(slurp(base_ / "b" / "runs.csv"), kRunsTiming));
}

TEST_F(Distributed, MergeRefusesMissingDuplicatedForeignAndUnfinishedShardsWritingNothing) {
  const std::vector<std::string> dirs = shard_dirs(3);
  const std::string out = (base_ / "merged").string();
  const auto refusal = [&](const std::vector<std::string>& given) -> std::string {
    try {
      merge_shards(given, out);
    } catch (const InvalidInput& e) {
      EXPECT_FALSE(fs::exists(out)) << "a refused merge wrote " << out;
      return e.what();
    }
    ADD_FAILURE() << "merge accepted what it should refuse";
    return "";
  };
  EXPECT_NE(refusal({dirs[0], dirs[2]}).find("shards 2 of 3 are missing"), std::string::npos);
  const std::string twice = refusal({dirs[0], dirs[1], dirs[1], dirs[2]});
  EXPECT_NE(twice.find("shard 2/3 is given twice"), std::string::npos) << twice;

  // A shard of another study (other seeds), and one of the same study split in two.
  StudyConfig other = parse_study_config(
      R"({"format": "platoon-study/1", "vehicles": [4, 8], "alphas": [0, 600, 1500], "seeds": 4, "first_seed": 9})");
  run("foreign", StudyShard{2, 3}, &other);
  const std::string foreign = refusal({dirs[0], (base_ / "foreign").string(), dirs[2]});
  EXPECT_NE(foreign.find("foreign: shard 2/3 is of a different study"), std::string::npos) << foreign;
  run("halves", StudyShard{1, 2});
  EXPECT_NE(refusal({dirs[0], dirs[1], dirs[2], (base_ / "halves").string()}).find("does not split the study"),
            std::string::npos);

  // Not a shard at all, and a shard that did not finish.
  run("whole");
  EXPECT_NE(refusal({(base_ / "whole").string()}).find("is not a shard"), std::string::npos);
  std::ofstream(fs::path(dirs[1]) / "INCOMPLETE") << "cut short\n";
  EXPECT_NE(refusal(dirs).find("shard 2/3 is not finished"), std::string::npos);
  fs::remove(fs::path(dirs[1]) / "INCOMPLETE");
  // A shard whose rows were cut short.
  const std::string runs = slurp(fs::path(dirs[1]) / "runs.csv");
  std::ofstream(fs::path(dirs[1]) / "runs.csv", std::ios::trunc)
      << runs.substr(0, runs.rfind('\n', runs.size() - 2) + 1);
  EXPECT_NE(refusal(dirs).find("rows, not the"), std::string::npos);
}

TEST_F(Distributed, AnOutputDirectoryThatCannotBeMadeIsBadInput) {
  std::ofstream(base_ / "file") << "in the way\n";
  try {
    run("file/out");
    ADD_FAILURE() << "a study ran into a path under a file";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create the output directory"), std::string::npos) << e.what();
  }
  const std::vector<std::string> dirs = shard_dirs(2);
  EXPECT_THROW(merge_shards(dirs, (base_ / "file" / "merged").string()), InvalidInput);
}

TEST_F(Distributed, AShardResumesAndRefusesAnotherShardsDirectory) {
  run("s", StudyShard{1, 2});
  const StudyOutcome again = run("s", StudyShard{1, 2});
  EXPECT_EQ(again.resumed, again.rows);
  EXPECT_GT(again.rows, 0u);
  EXPECT_THROW(run("s", StudyShard{2, 2}), InvalidInput);
  EXPECT_THROW(run("s"), InvalidInput);  // a whole run into a shard's directory
  run("whole");
  EXPECT_THROW(run("whole", StudyShard{1, 2}), InvalidInput);
}

// A crash (kill -9, a rank's death taking the MPI job down) leaves runs.csv written up to
// the first unfinished row and landed.csv with every row solved, in any order: a rerun
// keeps both and solves only what neither holds.
TEST_F(Distributed, ACrashLosesOnlyTheSolvesInFlight) {
  run("full");
  const std::vector<std::string> full = lines_of(slurp(base_ / "full" / "runs.csv"));
  const fs::path crashed = base_ / "crashed";
  fs::create_directories(crashed);
  std::ofstream(crashed / "config.json", std::ios::binary) << slurp(base_ / "full" / "config.json");
  std::ofstream(crashed / "INCOMPLETE") << "crashed\n";
  {
    std::ofstream runs(crashed / "runs.csv", std::ios::binary);
    for (std::size_t k = 0; k <= 3; ++k) runs << full[k] << "\n";  // the header and items 0..2
    std::ofstream landed(crashed / "landed.csv", std::ios::binary);
    landed << "item," << full[0] << "\n";
    for (std::size_t item : {2u, 40u, 41u, 97u}) landed << item << "," << full[item + 1] << "\n";
    landed << "55," << full[56].substr(0, 20);  // cut short while written: not a row
  }
  const StudyOutcome resumed = run("crashed");
  EXPECT_EQ(resumed.resumed, 6u);  // items 0, 1, 2 (2 twice), 40, 41, 97
  EXPECT_FALSE(resumed.interrupted);
  expect_same_study(base_ / "full", crashed);
}

// --- MPI, end to end --------------------------------------------------------------

struct CommandRun {
  int status = -1;
  std::string err;
};

CommandRun run_command(const std::string& command, const fs::path& err) {
  const int raw = std::system((command + " 2>" + err.string()).c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(err)};
}

/// What `mpiexec -np K` of the platoon binary runs with: allowed to run as root (CI
/// does) and with more ranks than cores; without the shared-memory single copy (ptrace
/// based, refused in many containers; the messages here are small anyway); without leak
/// checks under AddressSanitizer (Open MPI's own allocations are never freed); and under
/// `timeout`, which turns a rank left waiting into a failure rather than a hung job.
constexpr const char* kMpiEnvironment =
    "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "
    "OMPI_MCA_btl_vader_single_copy_mechanism=none ASAN_OPTIONS=detect_leaks=0 timeout 300 ";

std::string mpi(int ranks) {
  return std::string(kMpiEnvironment) + PLATOON_MPIEXEC + " -np " + std::to_string(ranks) + " " + PLATOON_BINARY;
}

TEST_F(Distributed, MpiRanksWriteTheSingleProcessStudy) {
  if (std::string(PLATOON_MPIEXEC).empty()) GTEST_SKIP() << "MPI build off (PLATOON_WITH_MPI): not tested";
  const fs::path config = base_ / "config.json";
  std::ofstream(config) << kConfig;
  // The single run by the same binary: rows name the program that wrote them.
  const CommandRun one = run_command(std::string(PLATOON_BINARY) + " study " + config.string() +
                                         " --no-plots --threads 1 --output " + (base_ / "one").string(),
                                     base_ / "err");
  ASSERT_EQ(one.status, 0) << one.err;
  const CommandRun two = run_command(
      mpi(2) + " study " + config.string() + " --no-plots --output " + (base_ / "two").string(), base_ / "err");
  ASSERT_EQ(two.status, 0) << two.err;
  EXPECT_NE(two.err.find("2 MPI ranks"), std::string::npos) << two.err;
  expect_same_study(base_ / "one", base_ / "two");

  // A rerun under MPI resumes every row.
  const CommandRun again = run_command(
      mpi(2) + " study " + config.string() + " --no-plots --output " + (base_ / "two").string(), base_ / "err");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.err.find("120 resumed"), std::string::npos) << again.err;
}

TEST_F(Distributed, MpiRefusesBadInputOnceWithExitTwo) {
  if (std::string(PLATOON_MPIEXEC).empty()) GTEST_SKIP() << "MPI build off (PLATOON_WITH_MPI): not tested";
  const fs::path config = base_ / "bad.json";
  std::ofstream(config) << R"({"format": "platoon-study/1", "seeds": -1})";
  const CommandRun bad =
      run_command(mpi(2) + " study " + config.string() + " --output " + (base_ / "o").string(), base_ / "err");
  EXPECT_EQ(bad.status, 2) << bad.err;
  std::size_t messages = 0;
  for (const std::string& line : lines_of(bad.err)) messages += line.rfind("platoon:", 0) == 0 ? 1 : 0;
  EXPECT_EQ(messages, 1u) << bad.err;  // rank 0 speaks for all
  EXPECT_NE(bad.err.find("seeds"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(base_ / "o"));

  // An output directory rank 0 cannot create (a file is in the way): every rank stops.
  const fs::path good = base_ / "good.json";
  std::ofstream(good) << kConfig;
  std::ofstream(base_ / "file") << "in the way\n";
  const CommandRun blocked =
      run_command(mpi(2) + " study " + good.string() + " --output " + (base_ / "file" / "out").string(), base_ / "err");
  EXPECT_EQ(blocked.status, 2) << blocked.err;
  EXPECT_NE(blocked.err.find("cannot create the output directory"), std::string::npos) << blocked.err;

  // Only the study runs over ranks.
  const CommandRun solve = run_command(mpi(2) + " solve instances/paper-5-vehicles.json", base_ / "err");
  EXPECT_EQ(solve.status, 2);
  EXPECT_NE(solve.err.find("only `platoon study`"), std::string::npos) << solve.err;
}

// Without MPI, K processes started by a launcher would each run the whole study into
// the same directory: the build refuses (the launcher's variables, set by hand here,
// are what it sees).
TEST_F(Distributed, ABuildWithoutMpiRefusesAnMpiLaunch) {
  if (!std::string(PLATOON_MPIEXEC).empty()) GTEST_SKIP() << "MPI build on: the Mpi tests cover launches";
  const CommandRun launched = run_command("OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 " +
                                              std::string(PLATOON_BINARY) + " study --output " + (base_ / "o").string(),
                                          base_ / "err");
  EXPECT_EQ(launched.status, 2);
  EXPECT_NE(launched.err.find("this build has no MPI"), std::string::npos) << launched.err;
  EXPECT_FALSE(fs::exists(base_ / "o"));
  const CommandRun other_rank =
      run_command("OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=1 " + std::string(PLATOON_BINARY) + " study --output " +
                      (base_ / "o").string(),
                  base_ / "err");
  EXPECT_EQ(other_rank.status, 2);
  EXPECT_EQ(other_rank.err, "");  // rank 0 speaks for all
}

}  // namespace
}  // namespace platoon
