#include "solvers/milp/milp.hpp"

#include <CbcEventHandler.hpp>
#include <CbcModel.hpp>
#include <CoinMpsIO.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>
#include <algorithm>
#include <cmath>
#include <map>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "solvers/best_response/best_response.hpp"

namespace platoon {
namespace {

/// The model in the arrays CBC loads, with the meaning of each x column kept.
struct MilpModel {
  std::vector<double> objective;  // minimised: minus W or Phi
  std::vector<double> column_lower, column_upper;
  std::vector<double> row_lower, row_upper;
  std::vector<int> rows, columns;
  std::vector<double> elements;
  std::vector<std::pair<int, int>> x_meaning;  // column -> (vehicle, slot) for x columns
  int row_count = 0;

  std::vector<std::string> column_names, row_names;

  int add_column(double cost, std::string name) {
    column_names.push_back(std::move(name));
    objective.push_back(cost);
    column_lower.push_back(0.0);
    column_upper.push_back(1.0);
    return static_cast<int>(objective.size()) - 1;
  }
  int add_row(double lower, double upper, std::string name) {
    row_names.push_back(std::move(name));
    row_lower.push_back(lower);
    row_upper.push_back(upper);
    return row_count++;
  }
  void set(int row, int column, double value) {
    rows.push_back(row);
    columns.push_back(column);
    elements.push_back(value);
  }
};

MilpModel build_model(const Game& game, ExactObjective objective) {
  auto term = [&](int n) {
    return objective == ExactObjective::welfare ? game.welfare_term(n) : game.potential_term(n);
  };
  MilpModel m;
  // x columns, and for each (edge, slot) the vehicles that could be there.
  std::map<std::pair<int, int>, std::vector<int>> users;  // (edge, slot) -> x columns
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const int one = m.add_row(1.0, 1.0, "one_v" + std::to_string(i));
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      // x_v<i>_s<t>: vehicle i (file order, from 0) leaves at slot t; cost minus (minus beta).
      const int x = m.add_column(game.deviation(i, t), "x_v" + std::to_string(i) + "_s" + std::to_string(t));
      m.x_meaning.resize(static_cast<std::size_t>(x) + 1, {-1, -1});
      m.x_meaning[static_cast<std::size_t>(x)] = {i, t};
      m.set(one, x, 1.0);
      for (int e : game.path(i)) users[{e, t}].push_back(x);
    }
  }
  for (const auto& [key, xs] : users) {
    const double d = game.edge_length(key.first);
    const std::string where = "_e" + std::to_string(key.first) + "_s" + std::to_string(key.second);
    const int count = m.add_row(0.0, 0.0, "count" + where);  // sum_k y_k - sum x = 0
    for (int x : xs) m.set(count, x, -1.0);
    int previous = -1;
    for (int k = 1; k <= static_cast<int>(xs.size()); ++k) {
      const int y = m.add_column(-d * (term(k) - term(k - 1)), "y" + where + "_k" + std::to_string(k));
      m.x_meaning.resize(static_cast<std::size_t>(y) + 1, {-1, -1});
      m.set(count, y, 1.0);
      if (previous >= 0) {
        const int order = m.add_row(-COIN_DBL_MAX, 0.0, "order" + where + "_k" + std::to_string(k));  // y_k <= y_{k-1}
        m.set(order, y, 1.0);
        m.set(order, previous, -1.0);
      }
      previous = y;
    }
  }
  return m;
}

/// Lets CBC stop on our stop watch (Ctrl-C, wall-clock deadline) between nodes.
class StopWatchHandler : public CbcEventHandler {
 public:
  explicit StopWatchHandler(StopWatch& watch) : watch_(watch) {}
  CbcAction event(CbcEvent) override { return watch_.should_stop() ? stop : noAction; }
  CbcEventHandler* clone() const override { return new StopWatchHandler(*this); }

 private:
  StopWatch& watch_;
};

void write_mps(const Game& game, const MilpModel& m, const CoinPackedMatrix& matrix, const std::string& file) {
  CoinMpsIO writer;
  const std::vector<char> integral(m.objective.size(), 1);
  // The char* overload: CoinUtils 2.11 leaks the names passed as std::vector<std::string>.
  std::vector<const char*> column_names, row_names;
  for (const std::string& n : m.column_names) column_names.push_back(n.c_str());
  for (const std::string& n : m.row_names) row_names.push_back(n.c_str());
  writer.setMpsData(matrix, COIN_DBL_MAX, m.column_lower.data(), m.column_upper.data(), m.objective.data(),
                    integral.data(), m.row_lower.data(), m.row_upper.data(), column_names.data(), row_names.data());
  writer.setProblemName(game.instance().name.c_str());
  if (writer.writeMps(file.c_str(), /*compression=*/0) != 0) throw InvalidInput("write-mps", "cannot write " + file);
}

double objective_of(const Game& game, const Profile& s, ExactObjective objective) {
  const Evaluation ev = evaluate(game, s);
  return objective == ExactObjective::welfare ? ev.welfare : ev.potential;
}

Maximum maximise_milp(const Game& game, ExactObjective objective, const std::string& mps_file, StopWatch& watch) {
  const MilpModel m = build_model(game, objective);
  OsiClpSolverInterface solver;
  const CoinPackedMatrix matrix(false, m.rows.data(), m.columns.data(), m.elements.data(),
                                static_cast<CoinBigIndex>(m.elements.size()));
  solver.loadProblem(matrix, m.column_lower.data(), m.column_upper.data(), m.objective.data(), m.row_lower.data(),
                     m.row_upper.data());
  for (int c = 0; c < static_cast<int>(m.objective.size()); ++c) solver.setInteger(c);
  solver.messageHandler()->setLogLevel(0);
  if (!mps_file.empty()) write_mps(game, m, matrix, mps_file);
  // Best response's NE is the answer whenever CBC has nothing better when a limit stops it.
  const Profile fallback = sweep_dynamics(game, Objective::utility, watch).profile;
  const Limits& limits = watch.limits();

  CbcModel model(solver);
  model.setLogLevel(0);
  model.messageHandler()->setLogLevel(0);
  // Wall-clock time, as every other solver counts it (CBC counts CPU time by default).
  model.setUseElapsedTime(true);
  if (limits.time_seconds > 0) model.setMaximumSeconds(std::max(0.01, limits.time_seconds - watch.seconds()));
  StopWatchHandler handler(watch);
  model.passInEventHandler(&handler);
  if (limits.nodes > 0) {
    model.setMaximumNodes(static_cast<int>(std::clamp<std::int64_t>(limits.nodes - watch.nodes(), 1, 1 << 30)));
  }
  // Exact: stop only when the gap is closed to well inside the tolerance of SPEC §2.
  model.setAllowableGap(1e-10);
  model.setAllowableFractionGap(0.0);
  model.branchAndBound();
  watch.add_nodes(model.getNodeCount());

  Maximum out;
  out.profile = game.preferred_profile();
  if (const double* best = model.bestSolution()) {
    for (std::size_t c = 0; c < m.x_meaning.size(); ++c) {
      const auto [i, t] = m.x_meaning[c];
      if (i >= 0 && best[c] > 0.5) out.profile[static_cast<std::size_t>(i)] = t;
    }
  }
  out.value = objective_of(game, out.profile, objective);
  out.proven = model.isProvenOptimal() && model.bestSolution() != nullptr;
  if (!out.proven && objective_of(game, fallback, objective) > out.value) {
    out.profile = fallback;
    out.value = objective_of(game, fallback, objective);
  }
  out.bound = out.proven ? std::max(out.value, -model.getObjValue()) : -model.getBestPossibleObjValue();
  if (!out.proven) {
    // The model keeps its own copy of the handler; the watch knows why it said stop.
    out.stop = watch.reason() != StopReason::none ? watch.reason()
               : model.isSecondsLimitReached()    ? StopReason::time_limit
               : model.isNodeLimitReached()       ? StopReason::node_limit
                                                  : StopReason::none;
    out.message = watch.reason() != StopReason::none ? watch.message()
                  : model.isSecondsLimitReached()    ? "time limit reached"
                  : model.isNodeLimitReached()       ? "node limit reached"
                                                     : "CBC stopped without proving optimality";
  }
  return out;
}

}  // namespace

MaximiserEngine milp_engine() {
  MaximiserEngine engine;
  engine.name = "milp";
  engine.description = "CBC on the incremental-indicator MILP";
  engine.options = {
      {"write-mps", "also write the MILP to this MPS file", OptionSpec::Type::text, std::string(), 0, 0, {}}};
  engine.maximise = [](const Game& game, ExactObjective objective, const OptionValues& values, StopWatch& watch) {
    return maximise_milp(game, objective, values.get_string("write-mps"), watch);
  };
  return engine;
}

}  // namespace platoon
