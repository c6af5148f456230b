// A study's directory and its files: reading and writing them whole, what a rerun resumes
// from, what --fresh removes, and which file is the running program.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "model/errors.hpp"
#include "study/runs_table.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;

std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

const std::string& RunsTable::cell(std::size_t row, const char* column) const {
  static const std::string none;
  const auto k = static_cast<std::size_t>(std::find(columns.begin(), columns.end(), column) - columns.begin());
  return k < columns.size() ? rows[row][k] : none;
}

double RunsTable::number(std::size_t row, const char* column) const {
  const std::string& text = cell(row, column);
  return text.empty() ? std::nan("") : std::stod(text);
}

RunsTable read_runs_table(const std::string& path) {
  RunsTable table;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line)) return table;
  table.columns = csv_cells(line);
  while (std::getline(in, line)) {
    std::vector<std::string> cells = csv_cells(line);
    if (cells.size() == table.columns.size()) table.rows.push_back(std::move(cells));
  }
  return table;
}

namespace {
std::string& program_file_override() {
  static std::string path;
  return path;
}
}  // namespace

void set_program_file(const std::string& path) { program_file_override() = path; }

std::string program_file() {
  if (!program_file_override().empty()) return program_file_override();
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string() : self.string();
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void write_atomically(const std::string& path, const std::string& text) {
  const std::string temp = path + ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw InvalidInput(path, "cannot write the file");
  }
  fs::rename(temp, path);
}

void make_output_directory(const std::string& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw InvalidInput(dir, "cannot create the output directory" +
                                (error ? " (" + error.message() + ")" : std::string(" (a file is in the way)")));
  }
}

bool holds_study_rows(const std::string& dir) {
  return fs::exists(fs::path(dir) / "runs.csv") || fs::exists(fs::path(dir) / "landed.csv");
}

std::size_t clear_study_directory(const std::string& dir) {
  std::vector<fs::path> files;
  for (const char* name : {"runs.csv", "landed.csv", "INCOMPLETE", "summary.csv", "summary.md", "evolution.csv",
                           "fleets.csv", "config.json", "shard.json", "plots.json"}) {
    files.push_back(fs::path(dir) / name);
  }
  // The plots are the ones plots.json names, as PNG and SVG: nothing else of the directory.
  try {
    const nlohmann::json plots = nlohmann::json::parse(file_bytes((fs::path(dir) / "plots.json").string()));
    for (auto it = plots.begin(); plots.is_object() && it != plots.end(); ++it) {
      if (it.key().find('/') != std::string::npos || it.key().find("..") != std::string::npos) continue;
      files.push_back(fs::path(dir) / (it.key() + ".png"));
      files.push_back(fs::path(dir) / (it.key() + ".svg"));
    }
  } catch (const nlohmann::json::exception&) {
    // No plots.json, or not one of ours: no plots to remove.
  }
  std::size_t removed = 0;
  for (const fs::path& f : files) {
    std::error_code error;
    if (fs::is_regular_file(f, error) && fs::remove(f, error)) ++removed;
  }
  return removed;
}

}  // namespace platoon
