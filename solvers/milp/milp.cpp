#include "solvers/milp/milp.hpp"

#include <CbcEventHandler.hpp>
#include <CbcModel.hpp>
#include <ClpEventHandler.hpp>
#include <CoinMpsIO.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <ostream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "solvers/best_response/best_response.hpp"
#include "solvers/report_format.hpp"

namespace platoon {
namespace {

enum class MilpFormulation { envelope, indicator };

/// CBC's peak resident memory per nonzero of the model, measured at 470-520 bytes on
/// models of 89,000-624,000 nonzeros (root solved, no branching), doubled for its cuts
/// and branching. A 10,000-truck day, not asked for first, grew past 24 GB.
constexpr double kCbcBytesPerNonzero = 1000;

std::string to_string(MilpFormulation f) { return f == MilpFormulation::envelope ? "envelope" : "indicator"; }

/// The model in the arrays CBC loads, with the meaning of each x column kept.
struct MilpModel {
  std::vector<double> objective;  // minimised: minus W or Phi
  std::vector<double> column_lower, column_upper;
  std::vector<double> row_lower, row_upper;
  std::vector<int> rows, columns;
  std::vector<double> elements;
  std::vector<char> integral;                  // per column: 1 for the 0/1 columns, 0 for continuous ones
  std::vector<std::pair<int, int>> x_meaning;  // column -> (vehicle, slot) for x columns
  int row_count = 0;

  std::vector<std::string> column_names, row_names;

  bool named = false;  // names are kept only for an MPS file: at 10^6 columns they cost more than the model

  int add_column(double cost, std::string name, bool is_integral = false) {
    if (named) column_names.push_back(std::move(name));
    objective.push_back(cost);
    column_lower.push_back(0.0);
    column_upper.push_back(1.0);
    integral.push_back(is_integral ? 1 : 0);
    return static_cast<int>(objective.size()) - 1;
  }
  int add_row(double lower, double upper, std::string name) {
    if (named) row_names.push_back(std::move(name));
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

/// Where every (edge, slot) that some vehicle could use lists the x columns of its users.
using UsersOfSlot = std::map<std::pair<int, int>, std::vector<int>>;

/// The x columns and each vehicle's row sum_t x[i][t] = 1.
UsersOfSlot add_departures(const Game& game, MilpModel& m) {
  UsersOfSlot users;
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const int one = m.add_row(1.0, 1.0, "one_v" + std::to_string(i));
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      // x_v<i>_s<t>: vehicle i (file order, from 0) leaves at slot t; cost minus (minus beta).
      const int x = m.add_column(game.deviation(i, t), "x_v" + std::to_string(i) + "_s" + std::to_string(t),
                                 /*is_integral=*/true);
      m.x_meaning.resize(static_cast<std::size_t>(x) + 1, {-1, -1});
      m.x_meaning[static_cast<std::size_t>(x)] = {i, t};
      m.set(one, x, 1.0);
      for (int e : game.path(i)) users[{e, t}].push_back(x);
    }
  }
  return users;
}

/// y_k = "at least k of xs" (k = 1..|xs|): sum_k y_k = sum xs, y_k <= y_{k-1}, 0/1; cost[k]
/// on y_k. Exact for any costs, but its LP lets a fractional count earn a platoon's saving.
void add_count_indicators(MilpModel& m, const std::vector<int>& xs, const std::string& where,
                          const std::vector<double>& cost) {
  const int count = m.add_row(0.0, 0.0, "count" + where);  // sum_k y_k - sum x = 0
  for (int x : xs) m.set(count, x, -1.0);
  int previous = -1;
  for (int k = 1; k <= static_cast<int>(xs.size()); ++k) {
    const int y = m.add_column(cost[static_cast<std::size_t>(k)], "y" + where + "_k" + std::to_string(k),
                               /*is_integral=*/true);
    m.set(count, y, 1.0);
    if (previous >= 0) {
      const int order = m.add_row(-COIN_DBL_MAX, 0.0, "order" + where + "_k" + std::to_string(k));  // y_k <= y_{k-1}
      m.set(order, y, 1.0);
      m.set(order, previous, -1.0);
    }
    previous = y;
  }
}

/// The first releases' formulation: every saving term through the indicators.
void add_indicator_savings(const Game& game, const UsersOfSlot& users, const std::vector<double>& increment,
                           MilpModel& m) {
  for (const auto& [key, xs] : users) {
    const double d = game.edge_length(key.first);
    std::vector<double> cost(xs.size() + 1, 0.0);
    for (std::size_t k = 1; k <= xs.size(); ++k) cost[k] = -d * increment[k];
    add_count_indicators(m, xs, "_e" + std::to_string(key.first) + "_s" + std::to_string(key.second), cost);
  }
}

/// Per (edge, slot) the tightest bound on G(n) that is linear in the users' x: with
/// D_k = G(k) - G(k-1) and a_j = D_{j+1} - D_j, G(n) = D_m n - sum_j a_j min(n, j) for
/// n <= m users. Where a_j > 0, min(n, j) is bounded below by the sum of the j largest
/// x (T_j = j u_j + sum_i v_ij, v_ij >= x_i - u_j: its LP form, exact at 0/1 points and
/// the Lovász extension, i.e. the convex envelope, in between); where a_j < 0, above by
/// M_j <= min(sum x, j). On the paper's tables (D nondecreasing) that is each term's
/// concave envelope: for W = kp (n - 1) d, just T_1 >= x_i, a platoon's saving minus
/// the largest user's share, so a split vehicle no longer earns a whole platoon. Phi's
/// table has every hinge (a_j = kp / (j (j + 1))), so |users|^2 columns per edge and
/// slot: 7,574 columns at N = 20, 156,000 at N = 64, whose root LP alone takes ~80 s.
/// Bounding the hinges past a depth by indicators instead was measured slower (N = 20:
/// 13 s at depth 1, 3.7 s at depth 4, 0.27 s with every hinge).
void add_envelope_savings(const Game& game, const UsersOfSlot& users, const std::vector<double>& increment,
                          double rounding, MilpModel& m) {
  for (const auto& [key, xs] : users) {
    const double d = game.edge_length(key.first);
    const int users_here = static_cast<int>(xs.size());
    const std::string where = "_e" + std::to_string(key.first) + "_s" + std::to_string(key.second);
    // D_m on every user's x (a vehicle's x sits in many (edge, slot) terms: summed).
    for (int x : xs) m.objective[static_cast<std::size_t>(x)] -= d * increment[static_cast<std::size_t>(users_here)];
    for (int j = 1; j < users_here; ++j) {
      const double a = increment[static_cast<std::size_t>(j) + 1] - increment[static_cast<std::size_t>(j)];
      // Within the rounding of the table itself (n f(n) is not computed as kp (n - 1)):
      // no hinge for it. Left in, W's model of a 10,000-truck day had 46 million columns.
      if (std::abs(a) <= rounding) continue;

      const std::string name = where + "_j" + std::to_string(j);
      if (a < 0) {
        const int cap = m.add_column(d * a, "M" + name);  // minimised: -d |a| M_j
        m.column_upper[static_cast<std::size_t>(cap)] = j;
        const int row = m.add_row(-COIN_DBL_MAX, 0.0, "cap" + name);  // M_j - sum x <= 0
        m.set(row, cap, 1.0);
        for (int x : xs) m.set(row, x, -1.0);
      } else if (j == 1) {
        const int top = m.add_column(d * a, "T" + name);  // T_1 >= every user's x
        for (int k = 0; k < users_here; ++k) {
          const int row = m.add_row(0.0, COIN_DBL_MAX, "top" + name + "_u" + std::to_string(k));
          m.set(row, top, 1.0);
          m.set(row, xs[static_cast<std::size_t>(k)], -1.0);
        }
      } else {
        const int level = m.add_column(d * a * j, "u" + name);
        for (int k = 0; k < users_here; ++k) {
          const std::string suffix = name + "_u" + std::to_string(k);
          const int excess = m.add_column(d * a, "v" + suffix);
          const int row = m.add_row(0.0, COIN_DBL_MAX, "top" + suffix);  // v + u - x >= 0
          m.set(row, excess, 1.0);
          m.set(row, level, 1.0);
          m.set(row, xs[static_cast<std::size_t>(k)], -1.0);
        }
      }
    }
  }
}

MilpModel build_model(const Game& game, ExactObjective objective, MilpFormulation formulation, bool named) {
  std::vector<double> increment(static_cast<std::size_t>(game.vehicle_count()) + 1, 0.0);
  for (int k = 1; k <= game.vehicle_count(); ++k) {
    increment[static_cast<std::size_t>(k)] = objective == ExactObjective::welfare
                                                 ? game.welfare_term(k) - game.welfare_term(k - 1)
                                                 : game.potential_term(k) - game.potential_term(k - 1);
  }
  MilpModel m;
  m.named = named;
  const UsersOfSlot users = add_departures(game, m);
  if (formulation == MilpFormulation::indicator) {
    add_indicator_savings(game, users, increment, m);
  } else {
    // G's own rounding: a few units in the last place of its largest value.
    double largest = 0, sum = 0;
    for (double d : increment) largest = std::max(largest, std::abs(sum += d));
    add_envelope_savings(game, users, increment, 64 * std::numeric_limits<double>::epsilon() * largest, m);
  }
  m.x_meaning.resize(m.objective.size(), {-1, -1});
  return m;
}

/// Lets CBC stop on our stop watch (Ctrl-C, wall-clock deadline) between nodes.
/// CBC calls it only once the root LP is solved: it says so in `root_solved`.
class StopWatchHandler : public CbcEventHandler {
 public:
  StopWatchHandler(StopWatch& watch, bool& root_solved) : watch_(watch), root_solved_(root_solved) {}
  CbcAction event(CbcEvent) override {
    root_solved_ = true;
    return watch_.should_stop() ? stop : noAction;
  }
  CbcEventHandler* clone() const override { return new StopWatchHandler(*this); }

 private:
  StopWatch& watch_;
  bool& root_solved_;
};

/// The same inside Clp's simplex, every iteration: CBC looks only between nodes, and a
/// root LP of 150,000 columns takes minutes. Told to stop, Clp still cleans up (a fresh
/// factorization and a pass over the values): 0.5 s on Phi's N = 64 model, 7.6 times its
/// factorizations between iterations (0.066 s), so a 2 s limit ended at 2.5-2.7 s. It is
/// told that much early.
class ClpStopWatchHandler : public ClpEventHandler {
 public:
  static constexpr double kCleanUp = 8;  // Clp's clean-up after a stop, in factorizations

  ClpStopWatchHandler(StopWatch& watch, const bool& root_solved) : watch_(watch), root_solved_(root_solved) {}
  int event(Event which) override {
    if (root_solved_) return watch_.should_stop() ? 0 : -1;  // node LPs: small, warm, quick to leave
    const double now = watch_.seconds();
    if (which == endOfFactorization && last_ >= 0) factorization_ = std::max(factorization_, now - last_);
    last_ = now;
    return watch_.should_stop() || watch_.would_exceed_time(kCleanUp * factorization_) ? 0 : -1;
  }
  ClpEventHandler* clone() const override { return new ClpStopWatchHandler(*this); }

 private:
  StopWatch& watch_;
  const bool& root_solved_;
  double last_ = -1;          // the watch's seconds at the last event (none yet: -1)
  double factorization_ = 0;  // the longest factorization so far
};

void write_mps(const Game& game, const MilpModel& m, const CoinPackedMatrix& matrix, const std::string& file) {
  CoinMpsIO writer;
  // The char* overload: CoinUtils 2.11 leaks the names passed as std::vector<std::string>.
  std::vector<const char*> column_names, row_names;
  for (const std::string& n : m.column_names) column_names.push_back(n.c_str());
  for (const std::string& n : m.row_names) row_names.push_back(n.c_str());
  writer.setMpsData(matrix, COIN_DBL_MAX, m.column_lower.data(), m.column_upper.data(), m.objective.data(),
                    m.integral.data(), m.row_lower.data(), m.row_upper.data(), column_names.data(), row_names.data());
  writer.setProblemName(game.instance().name.c_str());
  if (writer.writeMps(file.c_str(), /*compression=*/0) != 0) throw InvalidInput("write-mps", "cannot write " + file);
}

double objective_of(const Game& game, const Profile& s, ExactObjective objective) {
  const Evaluation ev = evaluate(game, s);
  return objective == ExactObjective::welfare ? ev.welfare : ev.potential;
}

/// The MILP's size and its root: what a researcher comparing formulations reads.
class MilpReport : public SolverReport {
 public:
  MilpFormulation formulation = MilpFormulation::envelope;
  int columns = 0, integral_columns = 0, rows = 0;
  std::int64_t nonzeros = 0;
  std::int64_t nodes = 0;
  std::optional<double> root_bound;  ///< the LP relaxation's value before cuts (maximised)
  double value = 0;                  ///< the answer's objective, for the gap

  std::optional<double> root_gap() const {
    if (!root_bound || value == 0) return std::nullopt;
    const double gap = (*root_bound - value) / std::abs(value);
    return std::abs(gap) < 1e-12 ? 0.0 : gap;  // rounding of the LP's sums, not a gap
  }
  void write_json(const Game&, nlohmann::ordered_json& solution) const override {
    nlohmann::ordered_json milp;
    milp["formulation"] = to_string(formulation);
    milp["columns"] = columns;
    milp["integral_columns"] = integral_columns;
    milp["rows"] = rows;
    milp["nonzeros"] = nonzeros;
    milp["nodes"] = nodes;
    milp["root_bound"] = root_bound ? nlohmann::ordered_json(*root_bound) : nlohmann::ordered_json();
    milp["root_gap"] = root_gap() ? nlohmann::ordered_json(*root_gap()) : nlohmann::ordered_json();
    solution["milp"] = std::move(milp);
  }
  std::vector<std::string> csv_cells(const Game&) const override { return {}; }
  void write_text(const Game&, std::ostream& out) const override {
    out << "MILP        " << to_string(formulation) << " formulation: " << columns << " columns (" << integral_columns
        << " 0/1), " << rows << " rows, " << nonzeros << " nonzeros; " << nodes << " CBC nodes\n";
    if (root_bound) {
      out << "root LP     " << format_number(*root_bound) << " $";
      if (root_gap()) out << " (" << format_number(100 * *root_gap()) << " % above the answer)";
      out << "\n";
    }
  }
};

Maximum maximise_milp(const Game& game, ExactObjective objective, MilpFormulation formulation,
                      const std::string& mps_file, StopWatch& watch) {
  // Best response's NE is the answer whenever CBC has nothing better when a limit stops it.
  const Profile fallback = sweep_dynamics(game, Objective::utility, watch).profile;
  const MilpModel m = build_model(game, objective, formulation, !mps_file.empty());
  const CoinPackedMatrix matrix(false, m.rows.data(), m.columns.data(), m.elements.data(),
                                static_cast<CoinBigIndex>(m.elements.size()));
  if (!mps_file.empty()) write_mps(game, m, matrix, mps_file);
  // CBC's memory is its own, out of the watch's sight between nodes: asked for first.
  const double need = kCbcBytesPerNonzero * static_cast<double>(m.elements.size());
  const bool fits = !watch.would_exceed_memory(static_cast<std::size_t>(need));
  OsiClpSolverInterface solver;
  if (fits) {
    solver.loadProblem(matrix, m.column_lower.data(), m.column_upper.data(), m.objective.data(), m.row_lower.data(),
                       m.row_upper.data());
    for (int c = 0; c < static_cast<int>(m.objective.size()); ++c) {
      if (m.integral[static_cast<std::size_t>(c)] != 0) solver.setInteger(c);
    }
  }
  solver.messageHandler()->setLogLevel(0);
  const Limits& limits = watch.limits();

  CbcModel model(solver);
  model.setLogLevel(0);
  model.messageHandler()->setLogLevel(0);
  // Wall-clock time, as every other solver counts it (CBC counts CPU time by default).
  model.setUseElapsedTime(true);
  if (limits.time_seconds > 0) {
    const double left = std::max(0.01, limits.time_seconds - watch.seconds());
    model.setMaximumSeconds(left);
  }
  // CBC looks at the watch between nodes; the root LP is Clp's and needs its own look.
  bool root_lp_done = false;  // set by CBC's first event
  const ClpStopWatchHandler clp_handler(watch, root_lp_done);
  if (auto* clp = dynamic_cast<OsiClpSolverInterface*>(model.solver()))
    clp->getModelPtr()->passInEventHandler(&clp_handler);
  StopWatchHandler handler(watch, root_lp_done);
  model.passInEventHandler(&handler);
  if (limits.nodes > 0) {
    model.setMaximumNodes(static_cast<int>(std::clamp<std::int64_t>(limits.nodes - watch.nodes(), 1, 1 << 30)));
  }
  // Exact: stop only when the gap is closed to well inside the tolerance of SPEC §2.
  model.setAllowableGap(1e-10);
  model.setAllowableFractionGap(0.0);
  // A limit or cancel that came during best response stops the search before it starts.
  const bool searched = fits && !watch.should_stop();
  if (searched) model.branchAndBound();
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
  out.proven = searched && model.isProvenOptimal() && model.bestSolution() != nullptr;
  if (!out.proven && objective_of(game, fallback, objective) > out.value) {
    out.profile = fallback;
    out.value = objective_of(game, fallback, objective);
  }
  std::vector<int> everyone(static_cast<std::size_t>(game.vehicle_count()));
  std::iota(everyone.begin(), everyone.end(), 0);
  // A limit inside the root LP leaves CBC without a bound: it then reports the LP
  // infeasible (secondary status 1) and its best possible as infinite.
  const bool root_solved = searched && model.getContinuousObjective() < COIN_DBL_MAX / 2;
  const double cbc_bound = root_solved ? -model.getBestPossibleObjValue() : COIN_DBL_MAX;
  out.bound = out.proven ? std::max(out.value, -model.getObjValue())
                         : std::max(out.value, std::min(trivial_bound(game, everyone), cbc_bound));
  // CBC did not see the deadline if Clp's root LP stopped at it: let the watch notice.
  (void)watch.should_stop();
  if (!out.proven) {
    // The model keeps its own copy of the handler; the watch knows why it said stop.
    out.stop = watch.reason() != StopReason::none ? watch.reason()
               : model.isSecondsLimitReached()    ? StopReason::time_limit
               : model.isNodeLimitReached()       ? StopReason::node_limit
                                                  : StopReason::none;
    out.message = !fits ? "the MILP has " + std::to_string(m.elements.size()) + " nonzeros; CBC would need about " +
                              std::to_string(static_cast<long long>(need / (1 << 20))) + " MiB, past the memory limit"
                  : watch.reason() != StopReason::none ? watch.message()
                  : model.isSecondsLimitReached()      ? "time limit reached"
                  : model.isNodeLimitReached()         ? "node limit reached"
                                                       : "CBC stopped without proving optimality";
  }
  auto report = std::make_shared<MilpReport>();
  report->formulation = formulation;
  report->columns = static_cast<int>(m.objective.size());
  report->integral_columns = static_cast<int>(std::count(m.integral.begin(), m.integral.end(), 1));
  report->rows = m.row_count;
  report->nonzeros = static_cast<std::int64_t>(m.elements.size());
  report->nodes = model.getNodeCount();
  // CBC minimises minus the objective; its root LP is solved unless a limit came first.
  if (root_solved) report->root_bound = -model.getContinuousObjective();
  report->value = out.value;
  out.report = std::move(report);
  return out;
}

}  // namespace

MaximiserEngine milp_engine() {
  MaximiserEngine engine;
  engine.name = "milp";
  engine.description = "CBC on a MILP of x[vehicle][slot]";
  engine.options = {
      {"write-mps", "also write the MILP to this MPS file", OptionSpec::Type::text, std::string(), 0, 0, {}},
      {"formulation",
       "the saving terms: envelope (each edge and slot's tightest linear bound: a strong LP) or indicator "
       "(y[e][slot][k] = at least k there: the weak LP of the first releases)",
       OptionSpec::Type::choice,
       std::string("envelope"),
       0,
       0,
       {"envelope", "indicator"}}};
  engine.maximise = [](const Game& game, ExactObjective objective, const OptionValues& values, StopWatch& watch) {
    const MilpFormulation formulation =
        values.get_string("formulation") == "indicator" ? MilpFormulation::indicator : MilpFormulation::envelope;
    return maximise_milp(game, objective, formulation, values.get_string("write-mps"), watch);
  };
  return engine;
}

}  // namespace platoon
