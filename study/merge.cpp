// platoon merge: the shard directories of one study joined into the single run's files.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "model/errors.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

/// One finished shard directory as merge reads it.
struct Shard {
  std::string dir;
  std::string config;
  int index = 0, count = 0;
  std::size_t study_instances = 0;
  std::vector<std::size_t> instances;
  std::string header;
  std::vector<std::string> rows;
};

Shard read_shard(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw InvalidInput(dir, "is not a directory");
  if (!fs::exists(d / "config.json")) throw InvalidInput(dir, "is not a study directory (no config.json)");
  if (!fs::exists(d / "shard.json")) {
    throw InvalidInput(dir, "is not a shard (no shard.json): it holds a whole run, made without --shard");
  }
  Shard s;
  s.dir = dir;
  s.config = file_bytes((d / "config.json").string());
  try {
    const nlohmann::json j = nlohmann::json::parse(file_bytes((d / "shard.json").string()));
    if (j.at("format") != "platoon-shard/1") throw InvalidInput(dir + "/shard.json", "unknown format");
    s.index = j.at("shard").get<int>();
    s.count = j.at("of").get<int>();
    s.study_instances = j.at("study_instances").get<std::size_t>();
    s.instances = j.at("instances").get<std::vector<std::size_t>>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput(dir + "/shard.json", std::string("is not a shard description: ") + e.what());
  }
  const std::string name = "shard " + std::to_string(s.index) + "/" + std::to_string(s.count);
  if (fs::exists(d / "INCOMPLETE")) {
    throw InvalidInput(dir, name + " is not finished (INCOMPLETE): rerun its command to complete it");
  }
  std::ifstream in(d / "runs.csv", std::ios::binary);
  if (!in || !std::getline(in, s.header)) throw InvalidInput(dir, name + " has no runs.csv");
  for (std::string line; std::getline(in, line);) s.rows.push_back(std::move(line));
  return s;
}

std::string shard_name(const Shard& s) { return "shard " + std::to_string(s.index) + "/" + std::to_string(s.count); }

}  // namespace

MergeOutcome merge_shards(const std::vector<std::string>& shard_dirs, const std::string& output) {
  if (shard_dirs.empty()) throw InvalidInput("merge", "no shard directories given");
  std::vector<Shard> shards;
  shards.reserve(shard_dirs.size());
  for (const std::string& dir : shard_dirs) shards.push_back(read_shard(dir));
  const Shard& first = shards.front();
  std::map<int, const Shard*> by_index;
  for (const Shard& s : shards) {
    if (s.config != first.config) {
      throw InvalidInput(s.dir,
                         shard_name(s) + " is of a different study than " + first.dir + " (config.json differs)");
    }
    if (s.count != first.count || s.study_instances != first.study_instances) {
      throw InvalidInput(
          s.dir, shard_name(s) + " does not split the study as " + first.dir + " (" + shard_name(first) + ") does");
    }
    const auto [at, fresh] = by_index.emplace(s.index, &s);
    if (!fresh) throw InvalidInput(s.dir, shard_name(s) + " is given twice (also " + at->second->dir + ")");
  }
  std::string missing;
  for (int k = 1; k <= first.count; ++k) {
    if (by_index.count(k) == 0) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
  }
  if (!missing.empty()) {
    throw InvalidInput("merge", "shards " + missing + " of " + std::to_string(first.count) +
                                    " are missing (each of 1.." + std::to_string(first.count) + " is needed once)");
  }
  const StudyConfig config = parse_study_config(first.config);
  const std::size_t solvers = config.solvers.size();
  std::string header;
  for (const std::string& c : runs_columns(config)) header += (header.empty() ? "" : ",") + c;
  // Where each instance's rows are: shard and position.
  std::vector<std::pair<const Shard*, std::size_t>> owner(first.study_instances, {nullptr, 0});
  for (const Shard& s : shards) {
    if (s.header != header) throw InvalidInput(s.dir + "/runs.csv", "has an unexpected header");
    if (s.rows.size() != s.instances.size() * solvers) {
      throw InvalidInput(s.dir + "/runs.csv", shard_name(s) + " has " + std::to_string(s.rows.size()) +
                                                  " rows, not the " + std::to_string(s.instances.size() * solvers) +
                                                  " of its instances");
    }
    for (std::size_t k = 0; k < s.instances.size(); ++k) {
      const std::size_t i = s.instances[k];
      if (i >= owner.size() || owner[i].first != nullptr) {
        throw InvalidInput(
            s.dir + "/shard.json",
            shard_name(s) + " claims instance " + std::to_string(i) +
                (i >= owner.size() ? ", which the study does not have" : ", which " + owner[i].first->dir + " holds"));
      }
      owner[i] = {&s, k};
    }
  }
  for (std::size_t i = 0; i < owner.size(); ++i) {
    if (owner[i].first == nullptr) {
      throw InvalidInput("merge", "no shard holds instance " + std::to_string(i) + " of the study");
    }
  }

  for (const Shard& s : shards) {
    std::error_code same;
    if (fs::equivalent(s.dir, output, same))
      throw InvalidInput(output, "is one of the shards; choose another --output");
  }
  const fs::path dir(output);
  if (fs::exists(dir / "runs.csv") && file_bytes((dir / "config.json").string()) != first.config) {
    throw InvalidInput(output, "holds results of a different study (config.json differs); choose another --output");
  }
  std::string runs = header + "\n";
  for (const auto& [shard, position] : owner) {
    for (std::size_t k = 0; k < solvers; ++k) runs += shard->rows[position * solvers + k] + "\n";
  }
  make_output_directory(output);
  for (const char* stale : {"INCOMPLETE", "landed.csv", "shard.json", "summary.csv", "summary.md", "evolution.csv"}) {
    fs::remove(dir / stale);
  }
  write_atomically((dir / "config.json").string(), first.config);
  write_atomically((dir / "runs.csv").string(), runs);
  write_summaries(output);
  MergeOutcome outcome;
  outcome.rows = first.study_instances * solvers;
  outcome.shards = first.count;
  outcome.generated = config.instances_dir.empty();
  if (outcome.generated) write_evolution(config, output);
  return outcome;
}

}  // namespace platoon
