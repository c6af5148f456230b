// The study's plots: study/plot_study.py, found relative to the running program.
#include <climits>
#include <cstdlib>
#include <filesystem>
#include <system_error>

#include <sys/wait.h>
#include <unistd.h>

#include "model/errors.hpp"
#include "study/study.hpp"

namespace platoon {
namespace fs = std::filesystem;
namespace {

/// Where this program's binary is, or empty when the system does not say.
fs::path program_directory() {
  const std::string self = program_file();
  return self.empty() ? fs::path() : fs::path(self).parent_path();
}

/// The plot script beside the program: installed (<bin>/../share/platoon) or in the build
/// tree (<bin>/share/platoon). Empty when neither holds it.
fs::path plot_script(const std::string& name) {
  const fs::path bin = program_directory();
  if (bin.empty()) return {};
  for (const fs::path& candidate : {bin / ".." / "share" / "platoon" / name, bin / "share" / "platoon" / name}) {
    if (fs::is_regular_file(candidate)) return fs::weakly_canonical(candidate);
  }
  return {};
}

/// The path quoted for the shell.
std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

int run_plot_script(const std::string& script_name, const std::vector<std::string>& args, std::ostream& err) {
  const fs::path script = plot_script(script_name);
  if (script.empty()) {
    throw InvalidInput("plot", script_name + " is not installed beside the program (" + program_directory().string() +
                                   "/../share/platoon/)");
  }
  std::string command = std::string(PLATOON_PYTHON) + " " + quoted(script.string());
  for (const std::string& a : args) command += " " + quoted(a);
  const int raw = std::system(command.c_str());
  const int status = raw == -1 ? 1 : WIFEXITED(raw) ? WEXITSTATUS(raw) : 1;
  if (status != 0)
    err << "platoon plot: " << PLATOON_PYTHON << " " << script.string() << " failed (exit " << status << ")\n";
  return status;
}

bool draw_plots(const std::string& dir, std::ostream& err, const std::string& script_name,
                const std::string& command_name) {
  const fs::path script = plot_script(script_name);
  if (script.empty()) {
    err << command_name << ": the plots were not drawn: " << script_name << " is not installed beside the program ("
        << program_directory().string() << "/../share/platoon/)\n";
    return false;
  }
  const std::string command = std::string(PLATOON_PYTHON) + " " + quoted(script.string()) + " " + quoted(dir);
  if (std::system(command.c_str()) != 0) {
    err << command_name << ": the plots were not drawn (" << PLATOON_PYTHON << " " << script.string()
        << " failed; see the message above)\n";
    return false;
  }
  return true;
}

}  // namespace platoon
