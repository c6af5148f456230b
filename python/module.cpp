// The native part of `import platoon`: the libraries the command uses, as Python objects.
// No solver logic lives here; the package platoon/ (Python) adds the friendly signatures.
#include <dlfcn.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <streambuf>
#include <thread>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "model/generator.hpp"
#include "model/json_reader.hpp"
#include "model/network_generator.hpp"
#include "model/network_instance.hpp"
#include "model/nfg_export.hpp"
#include "model/subgames.hpp"
#include "solvers/enumeration/enumerate.hpp"
#include "solvers/registry.hpp"
#include "solvers/report_format.hpp"
#include "solvers/solution_json.hpp"
#include "study/study.hpp"
#include "study/worst_case.hpp"

namespace py = pybind11;
using namespace platoon;
using Json = nlohmann::ordered_json;

namespace {

py::handle invalid_input_type;

/// Raises platoon.InvalidInput(message) with its `path` and `reason`, as the command prints them.
void raise_invalid_input(const InvalidInput& e) {
  py::object error = py::reinterpret_borrow<py::object>(invalid_input_type)(e.what());
  error.attr("path") = e.path();
  error.attr("reason") = e.reason();
  PyErr_SetObject(invalid_input_type.ptr(), error.ptr());
}

py::object json_to_python(const Json& value) { return py::module_::import("json").attr("loads")(value.dump()); }

/// Runs `work(cancel)` on a thread of its own with the GIL released, while this thread
/// looks for Ctrl-C every 20 ms: Python runs signal handlers only on its main thread, and
/// only between bytecodes, so a solve holding this thread would not see one for its whole
/// length. On KeyboardInterrupt the cancel flag stops the work at its stop watch's next
/// look, and the exception is raised once the worker is done (nothing is left running).
template <class Work>
auto run_interruptible(Work&& work) -> decltype(work(static_cast<const std::atomic<bool>*>(nullptr))) {
  using Value = decltype(work(static_cast<const std::atomic<bool>*>(nullptr)));
  std::atomic<bool> cancel{false};
  std::optional<Value> value;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::mutex mutex;
    std::condition_variable finished;
    bool done = false;
    std::thread worker([&] {
      try {
        value.emplace(work(&cancel));
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      done = true;
      finished.notify_all();
    });
    std::unique_lock<std::mutex> lock(mutex);
    while (!finished.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) {
      if (interrupted) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) interrupted = true;  // the exception stays set for this thread
      }
      if (interrupted) cancel.store(true);
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (interrupted) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
  return std::move(*value);
}

/// A std::ostream target that writes to Python's sys.stderr (a study's progress bar, its
/// warnings), so that a notebook shows them; called from worker threads, it takes the GIL.
class PythonStderr : public std::streambuf {
 protected:
  int overflow(int c) override {
    if (c != EOF) buffer_.push_back(static_cast<char>(c));
    if (c == '\n') sync();
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    buffer_.append(s, static_cast<std::size_t>(n));
    return n;
  }
  int sync() override {
    if (buffer_.empty()) return 0;
    py::gil_scoped_acquire acquire;
    try {
      py::object stderr_stream = py::module_::import("sys").attr("stderr");
      stderr_stream.attr("write")(buffer_);
      stderr_stream.attr("flush")();
    } catch (const py::error_already_set&) {
      // A closed or missing sys.stderr: progress is not worth an error.
    }
    buffer_.clear();
    return 0;
  }

 private:
  std::string buffer_;
};

/// An instance with its game: shared by every result solved from it.
struct PyInstance {
  std::shared_ptr<const Game> game;
};

/// One value per vehicle, in file order.
template <class ValueOf>
auto vehicle_column(const PyInstance& instance, ValueOf value_of) {
  const std::vector<Vehicle>& vehicles = instance.game->instance().vehicles;
  std::vector<decltype(value_of(vehicles.front()))> out;
  out.reserve(vehicles.size());
  for (const Vehicle& v : vehicles) out.push_back(value_of(v));
  return out;
}

PyInstance make_instance(Instance instance) { return PyInstance{std::make_shared<const Game>(std::move(instance))}; }

template <class T>
py::array_t<T> array_of(const std::vector<T>& values) {
  py::array_t<T> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

/// Departure times of a profile, in vehicle order.
py::array_t<double> departures_of(const Game& game, const Profile& profile) {
  py::array_t<double> out(static_cast<py::ssize_t>(profile.size()));
  double* data = out.mutable_data();
  for (std::size_t i = 0; i < profile.size(); ++i) data[i] = game.slot_time(profile[i]);
  return out;
}

/// A count of any size as an exact Python int.
py::object exact_int(const ExactCount& count) {
  return py::reinterpret_steal<py::object>(PyLong_FromString(count.text().c_str(), nullptr, 10));
}

/// One solve's result: the solver's Result on the instance's game, its figures evaluated
/// on first use.
struct PyResult {
  std::shared_ptr<const Game> game;
  const SolverEntry* solver = nullptr;
  Result result;
  bool trace = false;
  mutable std::optional<Evaluation> cached;

  const Evaluation& evaluation() const {
    if (!cached) cached = evaluate(*game, result.profile);
    return *cached;
  }
  const EquilibriumSummary* equilibria() const { return result.report_as<EquilibriumSummary>(); }
  Json solution() const { return solution_to_json(*game, solver->name, result, trace); }
};

/// A property of an enumerating solver's summary (None for the other solvers).
template <class T>
auto summary_member(T EquilibriumSummary::*member) {
  return [member](const PyResult& r) -> py::object {
    const EquilibriumSummary* s = r.equilibria();
    return s ? py::cast(s->*member) : py::none();
  };
}

/// A Python value of a solver option as the command-line text the registry parses, so that
/// the module accepts and refuses exactly what `platoon solve --NAME VALUE` does.
std::string option_text(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) return format_number(value.cast<double>());
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  // NumPy scalars and other numbers: their own text (numpy.float64(0.5) is "0.5").
  return py::str(value).cast<std::string>();
}

/// The keyword a Python user wrote for an option or limit ("max_listed" for max-listed).
std::string keyword(std::string name) {
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

Options solve_options(const SolverEntry& solver, double time_limit, double node_limit, double memory_limit, bool trace,
                      const py::dict& given) {
  Options options;
  try {
    options.limits = checked_limits(time_limit, node_limit, memory_limit);
  } catch (const InvalidInput& e) {
    throw InvalidInput(keyword(e.path()), e.reason());
  }
  options.trace = trace;
  OptionValues values;
  for (const auto& [key, value] : given) {
    const std::string python_name = key.cast<std::string>();
    std::string name = python_name;
    std::replace(name.begin(), name.end(), '_', '-');
    try {
      values.set(name, solver.parse_value(name, option_text(value)));
    } catch (const InvalidInput& e) {
      throw InvalidInput(python_name, e.reason());
    }
  }
  try {
    options.values = solver.resolve(values);
  } catch (const InvalidInput& e) {
    throw InvalidInput(keyword(e.path()), e.reason());
  }
  return options;
}

PyResult solve(const PyInstance& instance, const std::string& solver_name, double time_limit, double node_limit,
               double memory_limit, bool trace, const py::dict& options) {
  const SolverEntry& solver = require_solver(solver_name, "solver");
  const Options checked = solve_options(solver, time_limit, node_limit, memory_limit, trace, options);
  std::shared_ptr<const Game> game = instance.game;
  Result result = run_interruptible([&](const std::atomic<bool>* cancel) {
    Hooks hooks;
    hooks.cancel = cancel;
    return solver.solve(*game, checked, hooks);
  });
  return PyResult{std::move(game), &solver, std::move(result), trace, std::nullopt};
}

py::object option_value(const OptionValue& value) {
  return std::visit([](const auto& v) -> py::object { return py::cast(v); }, value);
}

py::list solver_table() {
  py::list out;
  for (const SolverEntry& entry : registered_solvers()) {
    py::list options;
    for (const OptionSpec& o : entry.options) {
      py::dict option;
      option["name"] = o.name;
      option["keyword"] = keyword(o.name);
      option["description"] = o.description;
      static const char* const types[] = {"boolean", "integer", "real", "choice", "text"};
      option["type"] = types[static_cast<int>(o.type)];
      option["default"] = option_value(o.default_value);
      const bool ranged = o.type == OptionSpec::Type::integer || o.type == OptionSpec::Type::real;
      option["min"] = ranged ? py::cast(o.min) : py::none();
      option["max"] = ranged ? py::cast(o.max) : py::none();
      option["choices"] = o.choices;
      options.append(option);
    }
    py::dict solver;
    solver["name"] = entry.name;
    solver["description"] = entry.description;
    solver["exact"] = entry.exact;
    solver["maximises"] = entry.maximises == Maximises::welfare     ? py::cast("welfare")
                          : entry.maximises == Maximises::potential ? py::cast("potential")
                                                                    : py::none();
    solver["profile_is_equilibrium"] = entry.profile_is_equilibrium;
    solver["fleet_players"] = entry.fleet_players;
    solver["options"] = options;
    solver["csv_columns"] = entry.csv_columns;
    solver["options_text"] = describe_options(entry);
    out.append(solver);
  }
  return out;
}

/// The directory of this shared object: the program whose files the study library looks
/// beside (the plot scripts in share/platoon) and whose bytes version a study's rows.
std::string module_file() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&module_file), &info) == 0 || info.dli_fname == nullptr) return {};
  return std::filesystem::absolute(info.dli_fname).string();
}

py::dict study_outcome(const StudyOutcome& o, const std::string& output) {
  py::dict out;
  out["output"] = output;
  out["rows"] = o.rows;
  out["resumed"] = o.resumed;
  out["changed"] = o.changed;
  out["reprogrammed"] = o.reprogrammed;
  out["limit_rows"] = o.limit_rows;
  out["planned"] = o.planned;
  out["interrupted"] = o.interrupted;
  out["seconds"] = o.seconds;
  return out;
}

}  // namespace

PYBIND11_MODULE(_platoon, m) {
  m.doc() = "The native part of the platoon module: use `import platoon`, not this.";
  set_program_file(module_file());

  static py::exception<InvalidInput> invalid_input(m, "InvalidInput", PyExc_ValueError);
  invalid_input_type = invalid_input;
  // pybind11 takes translators of this exact signature (by value).
  py::register_exception_translator([](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidInput& e) {
      raise_invalid_input(e);
    }
  });

  py::class_<PyInstance>(m, "Instance")
      .def_static(
          "load", [](const std::filesystem::path& path) { return make_instance(load_instance(path.string())); },
          py::arg("path"))
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& name) { return make_instance(parse_instance(text, name)); },
          py::arg("text"), py::arg("name") = "instance")
      .def("to_json", [](const PyInstance& self) { return instance_to_json(self.game->instance()); })
      .def(
          "save",
          [](const PyInstance& self, const std::filesystem::path& path) {
            write_atomically(path.string(), instance_to_json(self.game->instance()));
          },
          py::arg("path"))
      .def_property_readonly("name", [](const PyInstance& self) { return self.game->instance().name; })
      .def_property_readonly("vehicle_count", [](const PyInstance& self) { return self.game->vehicle_count(); })
      .def("__len__", [](const PyInstance& self) { return self.game->vehicle_count(); })
      .def_property_readonly(
          "ids", [](const PyInstance& self) { return vehicle_column(self, [](const Vehicle& v) { return v.id; }); })
      .def_property_readonly("destinations",
                             [](const PyInstance& self) {
                               return vehicle_column(self, [&self](const Vehicle& v) {
                                 return self.game->network().node_name(v.destination);
                               });
                             })
      .def_property_readonly(
          "fleets",
          [](const PyInstance& self) { return vehicle_column(self, [](const Vehicle& v) { return v.fleet; }); })
      .def_property_readonly("preferred",
                             [](const PyInstance& self) {
                               return array_of(vehicle_column(self, [](const Vehicle& v) { return v.preferred; }));
                             })
      .def_property_readonly("earliest",
                             [](const PyInstance& self) {
                               return array_of(vehicle_column(self, [](const Vehicle& v) { return v.earliest; }));
                             })
      .def_property_readonly("latest",
                             [](const PyInstance& self) {
                               return array_of(vehicle_column(self, [](const Vehicle& v) { return v.latest; }));
                             })
      .def_property_readonly("path_lengths",
                             [](const PyInstance& self) {
                               std::vector<double> out(static_cast<std::size_t>(self.game->vehicle_count()));
                               for (int i = 0; i < self.game->vehicle_count(); ++i) {
                                 out[static_cast<std::size_t>(i)] = self.game->path_length(i);
                               }
                               return array_of(out);
                             })
      .def_property_readonly("slots", [](const PyInstance& self) { return array_of(self.game->slots()); })
      .def_property_readonly("action_slots",
                             [](const PyInstance& self) {
                               const Game& g = *self.game;
                               py::array_t<int> out({g.vehicle_count(), 3});
                               auto view = out.mutable_unchecked<2>();
                               for (int i = 0; i < g.vehicle_count(); ++i) {
                                 view(i, 0) = g.first_slot(i);
                                 view(i, 1) = g.preferred_slot(i);
                                 view(i, 2) = g.last_slot(i);
                               }
                               return out;
                             })
      .def("subgames",
           [](const PyInstance& self) {
             py::list out;
             for (const std::vector<int>& group : independent_subgames(*self.game)) out.append(array_of(group));
             return out;
           })
      .def("_document",
           [](const PyInstance& self) { return json_to_python(Json::parse(instance_to_json(self.game->instance()))); });

  py::class_<PyResult>(m, "Result")
      .def_property_readonly("solver", [](const PyResult& r) { return r.solver->name; })
      .def_property_readonly("status", [](const PyResult& r) { return to_string(r.result.status); })
      .def_property_readonly("stop_reason",
                             [](const PyResult& r) -> py::object {
                               if (r.result.stop == StopReason::none) return py::none();
                               return py::cast(to_string(r.result.stop));
                             })
      .def_property_readonly("message", [](const PyResult& r) { return r.result.message; })
      .def_property_readonly("profile", [](const PyResult& r) { return array_of(r.result.profile); })
      .def_property_readonly("departures", [](const PyResult& r) { return departures_of(*r.game, r.result.profile); })
      .def_property_readonly("utilities", [](const PyResult& r) { return array_of(r.evaluation().utilities); })
      .def_property_readonly("welfare", [](const PyResult& r) { return r.evaluation().welfare; })
      .def_property_readonly("potential", [](const PyResult& r) { return r.evaluation().potential; })
      .def_property_readonly("fuel_saving", [](const PyResult& r) { return r.evaluation().fuel_saving; })
      .def_property_readonly("deviation_cost", [](const PyResult& r) { return r.evaluation().deviation_cost; })
      .def_property_readonly("non_platooning_share",
                             [](const PyResult& r) { return r.evaluation().non_platooning_share; })
      .def_property_readonly("bound", [](const PyResult& r) { return r.result.bound; })
      .def_property_readonly("stats",
                             [](const PyResult& r) {
                               py::dict out;
                               out["seconds"] = r.result.stats.seconds;
                               out["rounds"] = r.result.stats.rounds;
                               out["moves"] = r.result.stats.moves;
                               out["nodes"] = r.result.stats.nodes;
                               return out;
                             })
      .def_property_readonly("trace",
                             [](const PyResult& r) {
                               py::list out;
                               for (const Move& move : r.result.trace) {
                                 py::dict item;
                                 item["round"] = move.round;
                                 item["vehicle"] = move.vehicle;
                                 item["id"] = r.game->vehicle(move.vehicle).id;
                                 item["from"] = r.game->slot_time(move.from);
                                 item["to"] = r.game->slot_time(move.to);
                                 item["potential"] = move.potential;
                                 out.append(item);
                               }
                               return out;
                             })
      .def_property_readonly("platoons",
                             [](const PyResult& r) {
                               const Json figures = profile_to_json(*r.game, r.result.profile, r.evaluation());
                               return json_to_python(figures["platoons"]);
                             })
      .def_property_readonly("equilibria",
                             [](const PyResult& r) -> py::object {
                               const EquilibriumSummary* s = r.equilibria();
                               if (!s) return py::none();
                               const auto rows = static_cast<py::ssize_t>(s->equilibria.size());
                               py::array_t<double> out({rows, static_cast<py::ssize_t>(r.game->vehicle_count())});
                               auto view = out.mutable_unchecked<2>();
                               for (py::ssize_t k = 0; k < rows; ++k) {
                                 const Profile& p = s->equilibria[static_cast<std::size_t>(k)].profile;
                                 for (std::size_t i = 0; i < p.size(); ++i) {
                                   view(k, static_cast<py::ssize_t>(i)) = r.game->slot_time(p[i]);
                                 }
                               }
                               return out;
                             })
      .def_property_readonly("equilibrium_welfare",
                             [](const PyResult& r) -> py::object {
                               const EquilibriumSummary* s = r.equilibria();
                               if (!s) return py::none();
                               std::vector<double> out;
                               for (const Equilibrium& e : s->equilibria) out.push_back(e.welfare);
                               return array_of(out);
                             })
      .def_property_readonly("equilibria_listed", summary_member(&EquilibriumSummary::listed_all))
      .def_property_readonly("equilibrium_count",
                             [](const PyResult& r) -> py::object {
                               const EquilibriumSummary* s = r.equilibria();
                               return s ? exact_int(s->exact_count) : py::none();
                             })
      .def_property_readonly("equilibrium_count_exact", summary_member(&EquilibriumSummary::complete))
      .def_property_readonly("social_optimum", summary_member(&EquilibriumSummary::social_optimum))
      .def_property_readonly("poa", summary_member(&EquilibriumSummary::price_of_anarchy))
      .def_property_readonly("pos", summary_member(&EquilibriumSummary::price_of_stability))
      .def_property_readonly("poa_at_least", summary_member(&EquilibriumSummary::price_of_anarchy_at_least))
      .def_property_readonly("pos_at_most", summary_member(&EquilibriumSummary::price_of_stability_at_most))
      .def_property_readonly("report",
                             [](const PyResult& r) -> py::object {
                               Json own = Json::object();
                               if (r.result.report) r.result.report->write_json(*r.game, own);
                               return json_to_python(own);
                             })
      .def("to_json", [](const PyResult& r) { return r.solution().dump(2) + "\n"; })
      .def("to_dict", [](const PyResult& r) { return json_to_python(r.solution()); })
      .def("text", [](const PyResult& r) {
        std::ostringstream out;
        if (r.result.report) r.result.report->write_text(*r.game, out);
        return out.str();
      });

  m.def("_solve", &solve, py::arg("instance"), py::arg("solver"), py::arg("time_limit"), py::arg("node_limit"),
        py::arg("memory_limit"), py::arg("trace"), py::arg("options"));
  m.def("_solvers", &solver_table);

  m.def(
      "_generate",
      [](const std::string& network, int nodes, int vehicles, double alpha, double window, std::uint64_t seed,
         int fleets, const std::string& split, const std::vector<double>& shares) {
        GeneratorOptions o;
        o.network = network;
        o.nodes = nodes;
        o.vehicles = vehicles;
        o.alpha = alpha;
        o.window = window;
        o.seed = seed;
        o.fleets = fleets;
        o.fleet_split = split;
        o.fleet_shares = shares;
        return make_instance(generate_instance(o));
      },
      py::arg("network"), py::arg("nodes"), py::arg("vehicles"), py::arg("alpha"), py::arg("window"), py::arg("seed"),
      py::arg("fleets"), py::arg("fleet_split"), py::arg("fleet_shares"));

  m.def(
      "_evaluate",
      [](const PyInstance& instance, const std::string& solution_text) {
        const Profile profile = parse_solution_profile(*instance.game, solution_text);
        return json_to_python(evaluation_to_json(*instance.game, profile));
      },
      py::arg("instance"), py::arg("solution"));

  m.def(
      "_export_nfg",
      [](const PyInstance& instance, bool rational) {
        std::ostringstream text;
        write_nfg(*instance.game, text, kMaxNfgPayoffs, rational);
        return text.str();
      },
      py::arg("instance"), py::arg("rational"));

  m.def(
      "_analyze_dynamics",
      [](const PyInstance& instance, const std::string& start_solution, const std::string& rule,
         const std::vector<double>& betas, std::int64_t max_states, std::int64_t max_profiles,
         const std::string& method, double time_limit, double memory_limit, const std::string& output, bool plots) {
        cli::AnalyzeArgs args;
        args.rule = rule;
        args.betas = betas;
        args.max_states = max_states;
        args.max_profiles = max_profiles;
        args.method = method;
        args.time_seconds = time_limit;
        args.memory_mib = memory_limit;
        const Game& game = *instance.game;
        const Profile start =
            start_solution.empty() ? game.preferred_profile() : parse_solution_profile(game, start_solution);
        cli::DynamicsAnalysis analysis;
        try {
          analysis = run_interruptible(
              [&](const std::atomic<bool>* cancel) { return cli::analyze_dynamics(game, start, args, cancel); });
        } catch (const InvalidInput& e) {
          throw InvalidInput(keyword(e.path()), e.reason());
        }
        if (!output.empty()) {
          PythonStderr buffer;
          std::ostream err(&buffer);
          cli::write_dynamics_files(analysis, output, plots, err);
          err.flush();
        }
        py::dict out;
        out["report"] = json_to_python(analysis.report);
        out["text"] = analysis.text;
        out["stopped"] = analysis.stopped;
        return out;
      },
      py::arg("instance"), py::arg("start"), py::arg("rule"), py::arg("betas"), py::arg("max_states"),
      py::arg("max_profiles"), py::arg("method"), py::arg("time_limit"), py::arg("memory_limit"), py::arg("output"),
      py::arg("plots"));

  m.def(
      "_study",
      [](const std::string& config_text, const std::string& config_label, const std::string& instances,
         const std::string& output, int threads, bool plots, bool progress, bool skip_bad_files, bool fresh) {
        StudyConfig config;
        if (!config_text.empty()) {
          try {
            config = parse_study_config(config_text);
          } catch (const InvalidInput& e) {
            throw InvalidInput(config_label.empty() ? e.path() : config_label + ": " + e.path(), e.reason());
          }
        }
        if (!instances.empty()) {
          config.instances_dir = instances;
          if (config_text.empty()) config.name = std::filesystem::path(instances).filename().string();
        }
        if (skip_bad_files) config.skip_bad_files = true;
        if (threads < 0 || threads > 256) throw InvalidInput("threads", "must be in [0, 256]");
        if (fresh) (void)clear_study_directory(output);
        PythonStderr buffer;
        std::ostream err(&buffer);
        config.warnings = &err;
        StudyRun run;
        run.output_dir = output;
        run.threads = threads;
        run.progress = progress ? &err : nullptr;
        StudyOutcome outcome;
        try {
          outcome = run_interruptible([&](const std::atomic<bool>* cancel) {
            StudyRun cancellable = run;
            cancellable.cancel = cancel;
            return run_study(config, cancellable);
          });
        } catch (const py::error_already_set&) {
          err.flush();
          throw;
        }
        py::dict out = study_outcome(outcome, output);
        out["plotted"] = plots && !outcome.interrupted && draw_plots(output, err);
        err.flush();
        return out;
      },
      py::arg("config"), py::arg("config_label"), py::arg("instances"), py::arg("output"), py::arg("threads"),
      py::arg("plots"), py::arg("progress"), py::arg("skip_bad_files"), py::arg("fresh"));

  m.def(
      "_search_worst",
      [](const std::string& config_text, const std::string& config_label, const std::string& output, int threads,
         bool plots) {
        SearchConfig config;
        try {
          config = parse_search_config(config_text.empty() ? "{}" : config_text);
        } catch (const InvalidInput& e) {
          throw InvalidInput(config_label.empty() ? e.path() : config_label + ": " + e.path(), e.reason());
        }
        if (threads < 0 || threads > 256) throw InvalidInput("threads", "must be in [0, 256]");
        PythonStderr buffer;
        std::ostream err(&buffer);
        SearchRunOptions options;
        options.output_dir = output;
        options.threads = threads;
        options.log = &err;
        const SearchOutcome outcome = run_interruptible([&](const std::atomic<bool>* cancel) {
          SearchRunOptions cancellable = options;
          cancellable.cancel = cancel;
          return run_search(config, cancellable);
        });
        py::dict out;
        out["output"] = output;
        out["runs"] = outcome.runs.size();
        out["interrupted"] = outcome.interrupted;
        out["seconds"] = outcome.seconds;
        out["plotted"] =
            plots && !outcome.interrupted && draw_plots(output, err, "plot_search.py", "platoon search-worst");
        err.flush();
        return out;
      },
      py::arg("config"), py::arg("config_label"), py::arg("output"), py::arg("threads"), py::arg("plots"));

  // The network game (docs/explanation/network-game.md): a file or a document in, the
  // command's JSON out.
  m.def(
      "_network_solve",
      [](const std::string& source, bool is_text, const std::string& solver, double max_profiles) {
        const NetworkInstance instance =
            is_text ? parse_network_instance(source, "network") : load_network_instance(source);
        const NetworkGame game(instance);
        return json_to_python(cli::network_solution(game, solver, max_profiles, is_text ? "network" : source));
      },
      py::arg("source"), py::arg("is_text"), py::arg("solver"), py::arg("max_profiles"));
  m.def(
      "_network_generate",
      [](int hubs, int trucks, double window, double max_wait, double waiting_cost, std::uint64_t seed) {
        CorridorOptions o;
        o.hubs = hubs;
        o.trucks = trucks;
        o.window = window;
        o.max_wait = max_wait;
        o.waiting_cost = waiting_cost;
        o.seed = seed;
        return json_to_python(Json::parse(network_instance_to_json(generate_corridor(o))));
      },
      py::arg("hubs"), py::arg("trucks"), py::arg("window"), py::arg("max_wait"), py::arg("waiting_cost"),
      py::arg("seed"));

  m.def("_read_config_file", [](const std::string& path) { return read_text_file(path, std::size_t{16} << 20); });
  m.def("_program_version", &program_version);
  m.attr("_max_nfg_payoffs") = kMaxNfgPayoffs;
}
