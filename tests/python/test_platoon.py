# The Python module against the command: the same solves, files, messages and figures.
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import platoon
from conftest import BINARY, INSTANCES, SOURCE, without_seconds

PAPER5 = SOURCE / "instances" / "paper-5-vehicles.json"
PAPER10 = SOURCE / "instances" / "paper-n10-a600-s3.json"


# ---------------------------------------------------------------------------------------
# The registry


def test_solvers_are_the_registry(command):
    status, out, _ = command("solvers")
    assert status == 0
    listed = [line.split(":")[0] for line in out.splitlines() if line and not line.startswith(" ")
              and ":" in line and not line.startswith("Give")]
    table = platoon.solvers()
    assert [s["name"] for s in table] == listed
    for entry in table:
        # The command prints the same option table the module returns.
        assert entry["options_text"] in out
        for option in entry["options"]:
            assert option["keyword"] == option["name"].replace("-", "_")
            assert option["type"] in ("boolean", "integer", "real", "choice", "text")


def test_help_of_solve_lists_every_option_of_every_solver():
    doc = platoon.solve.__doc__
    for entry in platoon.solvers():
        assert f"{entry['name']}: {entry['description']}" in doc
        for option in entry["options"]:
            assert f"    {option['keyword']} (" in doc


# ---------------------------------------------------------------------------------------
# Every solver gives the command's solution


@pytest.mark.parametrize("path", INSTANCES, ids=lambda p: p.stem)
def test_every_solver_gives_the_commands_json(command, path):
    game = platoon.load(path)
    checked = 0
    for entry in platoon.solvers():
        name = entry["name"]
        if entry["fleet_players"] and not any(game.fleets):
            continue  # no owners: the fleet solvers' own test below
        expected = command.json("solve", path, "--solver", name)
        result = platoon.solve(game, name)
        got = json.loads(result.to_json())
        assert without_seconds(got) == without_seconds(expected), name
        # The typed figures are the JSON's.
        assert result.status == expected["status"]
        assert result.welfare == expected["welfare"]
        assert result.potential == expected["potential"]
        assert result.fuel_saving == expected["fuel_saving"]
        assert result.deviation_cost == expected["deviation_cost"]
        assert result.bound == expected.get("bound")
        assert list(result.departures) == [expected["departures"][i] for i in game.ids]
        assert list(result.utilities) == [expected["utilities"][i] for i in game.ids]
        if "equilibria" in expected:
            assert result.equilibrium_count == int(expected["equilibrium_count"])
            assert result.poa == expected["price_of_anarchy"]
            assert result.pos == expected["price_of_stability"]
            listed = np.array([[e["departures"][i] for i in game.ids] for e in expected["equilibria"]])
            assert result.equilibria.shape == (len(expected["equilibria"]), game.vehicle_count)
            if len(listed):
                assert (result.equilibria == listed).all()
        else:
            assert result.equilibria is None and result.equilibrium_count is None
        checked += 1
    assert checked >= len(platoon.solvers()) - 3  # the fleet solvers are the only ones left out


def test_fleet_solvers_on_a_game_with_owners(command, tmp_path):
    path = tmp_path / "fleets.json"
    platoon.generate(8, 900, seed=4, fleets=3).save(path)
    fleet_solvers = [s["name"] for s in platoon.solvers() if s["fleet_players"]]
    assert fleet_solvers
    for name in fleet_solvers:
        expected = command.json("solve", path, "--solver", name)
        assert without_seconds(json.loads(platoon.solve(path, name).to_json())) == without_seconds(expected)


def test_trace_and_options_reach_the_solver(command):
    expected = command.json("solve", PAPER5, "--trace", "--solver", "best-response")
    result = platoon.solve(PAPER5, trace=True)
    assert without_seconds(json.loads(result.to_json())) == without_seconds(expected)
    assert [m["id"] for m in result.trace] == [m["vehicle"] for m in expected["trace"]]
    assert len(result.trace) == result.stats["moves"] > 0
    listed = platoon.solve(PAPER10, "enumerate", max_listed=3)
    assert listed.equilibria.shape == (3, 10) and listed.equilibria_listed is False
    assert listed.equilibrium_count > 3
    assert without_seconds(json.loads(listed.to_json())) == without_seconds(
        command.json("solve", PAPER10, "--solver", "enumerate", "--max-listed", "3"))


def test_limits_give_a_result_not_an_exception(command):
    result = platoon.solve(PAPER10, "enumerate", node_limit=5)
    assert result.status == "limit-reached" and result.stop_reason == "node-limit"
    assert result.stats["nodes"] <= 5
    expected = command.json("solve", PAPER10, "--solver", "enumerate", "--node-limit", "5")
    assert without_seconds(json.loads(result.to_json())) == without_seconds(expected)


# ---------------------------------------------------------------------------------------
# Options and limits refused with the command's words


@pytest.mark.parametrize("solver,flag,keyword,value", [
    ("enumerate", "--max-listed", "max_listed", "-1"),
    ("enumerate", "--max-listed", "max_listed", "x"),
    ("best-response", "--max-listed", "max_listed", "3"),  # not this solver's option
    ("logit", "--max-lambda", "max_lambda", "-5"),
    ("logit", "--engine", "engine", "newton"),
])
def test_options_are_refused_as_the_command_refuses_them(command, solver, flag, keyword, value):
    message = command.error("solve", PAPER5, "--solver", solver, f"{flag}={value}")
    assert message.startswith(flag + ": ")
    reason = message[len(flag) + 2:]
    python_value = value
    for cast in (int, float):
        try:
            python_value = cast(value)
            break
        except ValueError:
            pass
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.solve(PAPER5, solver, **{keyword: python_value})
    assert error.value.path == keyword
    assert error.value.reason == reason
    assert isinstance(error.value, ValueError)


def test_an_unknown_solver_is_refused_as_the_command_refuses_it(command):
    message = command.error("solve", PAPER5, "--solver", "bset-response")
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.solve(PAPER5, "bset-response")
    assert error.value.path == "solver"
    assert message == "--solver: " + error.value.reason


@pytest.mark.parametrize("flag,keyword,value", [
    ("--time-limit", "time_limit", -1), ("--time-limit", "time_limit", float("nan")),
    ("--node-limit", "node_limit", -3), ("--node-limit", "node_limit", 2.5),
    ("--memory-limit", "memory_limit", 0), ("--memory-limit", "memory_limit", 1e8),
])
def test_limits_are_refused_as_the_command_refuses_them(command, flag, keyword, value):
    text = {float("nan"): "nan"}.get(value, str(value)) if value == value else "nan"
    message = command.error("solve", PAPER5, f"{flag}={text}")
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.solve(PAPER5, **{keyword: value})
    assert error.value.path == keyword
    # CLI11 prefixes the flag; the reason after it is the same rule's words.
    assert message.startswith(flag + ": ")
    assert error.value.reason.split(", got")[0] == message[len(flag) + 2:].split(", got")[0]


# ---------------------------------------------------------------------------------------
# Malformed files: the same path and reason as the command


GOOD = PAPER5.read_text()
MALFORMED = {
    "syntax": GOOD.replace('"name": "paper-5-vehicles",', '"name": "paper-5-vehicles"'),
    "trailing": GOOD + "x",
    "nan": GOOD.replace("5e-05", "NaN"),
    "duplicate": GOOD.replace('"kp": 5e-05', '"kp": 5e-05, "kp": 1'),
    "unknown": GOOD.replace('"kt": 0.015', '"kt": 0.015, "k": 2'),
    "type": GOOD.replace('"id": "1"', '"id": 1'),
    "destination": GOOD.replace('"destination": "v7"', '"destination": "v99"'),
    "negative rate": GOOD.replace('"kt": 0.015', '"kt": -1'),
    "format": GOOD.replace("platoon-instance/1", "platoon-instance/9"),
    "empty": "",
    "array": "[]",
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_raise_invalid_input_naming_the_same_path(command, tmp_path, case):
    path = tmp_path / f"{case}.json"
    path.write_text(MALFORMED[case])
    message = command.error("solve", path)
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.load(path)
    assert str(error.value) == message
    assert error.value.path and error.value.reason
    with pytest.raises(platoon.InvalidInput) as from_text:
        platoon.from_json(MALFORMED[case], name=case)
    assert from_text.value.reason == error.value.reason


def test_a_missing_file_is_invalid_input_naming_it(command, tmp_path):
    missing = tmp_path / "nowhere.json"
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.load(missing)
    assert str(error.value) == command.error("solve", missing)


# ---------------------------------------------------------------------------------------
# Instances from Python data, NumPy in and out


def test_from_data_equals_the_file():
    game = platoon.load(PAPER5)
    rebuilt = platoon.from_data(game.destinations, game.preferred, np.c_[game.earliest, game.latest],
                                ids=game.ids, network=game, name=game.name)
    assert rebuilt.to_json() == game.to_json()
    # Half-widths as a scalar, NumPy dtypes of every width.
    for dtype in (np.float64, np.float32, np.int64, np.int32):
        made = platoon.from_data(["v7", "v9"], np.array([100, 300], dtype=dtype), np.array([50, 60], dtype=dtype))
        assert made.preferred.dtype == np.float64 and made.preferred.shape == (2,)
        assert list(made.earliest) == [50.0, 240.0] and list(made.latest) == [150.0, 360.0]
    scalar = platoon.from_data(["v7", "v9"], [100.0, 300.0], 500)
    assert list(scalar.latest) == [600.0, 800.0]


@pytest.mark.parametrize("kwargs,path", [
    (dict(destination=["v7", "v9"], preferred=[1.0]), "preferred"),
    (dict(destination=["v7", "v9"], preferred=[[1.0, 2.0]]), "preferred"),
    (dict(destination=["v7", "v9"], preferred=[1.0, float("inf")]), "preferred[1]"),
    (dict(destination=["v7", "v9"], preferred=["a", "b"]), "preferred"),
    (dict(destination=["v7", "v9"], preferred=[1.0, 2.0], window=np.zeros((2, 3))), "window"),
    (dict(destination=["v7", "v99"], preferred=[1.0, 2.0]), "vehicles[1].destination"),
    (dict(destination=["v7", "v9"], preferred=[1.0, 2.0], window=[1.0, -1.0]), "vehicles[1].window"),
])
def test_from_data_names_what_is_wrong(kwargs, path):
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.from_data(**kwargs)
    assert error.value.path == path, str(error.value)


def test_instance_read_access():
    game = platoon.load(PAPER10)
    assert len(game) == game.vehicle_count == 10
    assert game.slots.dtype == np.float64 and (np.diff(game.slots) > 0).all()
    assert set(game.slots) == set(game.preferred)
    actions = game.action_slots
    assert actions.shape == (10, 3)
    for i in range(10):
        first, preferred, last = actions[i]
        assert game.slots[preferred] == game.preferred[i]
        assert game.slots[first] >= game.earliest[i] and game.slots[last] <= game.latest[i]
    groups = game.subgames()
    assert sorted(int(v) for g in groups for v in g) == list(range(10))
    assert game.network["origin"] == "v1" and len(game.network["edges"]) == 12
    assert game.vehicles[0]["id"] == game.ids[0]


def test_results_are_numpy_in_vehicle_order():
    result = platoon.solve(PAPER10, "enumerate")
    assert result.departures.dtype == np.float64 and result.departures.shape == (10,)
    assert result.utilities.dtype == np.float64 and result.utilities.shape == (10,)
    assert result.profile.dtype == np.int32
    game = platoon.load(PAPER10)
    assert (game.slots[result.profile] == result.departures).all()
    assert result.equilibria.dtype == np.float64 and result.equilibria.shape == (result.equilibrium_count, 10)
    assert abs(result.utilities.sum() - result.welfare) < 1e-9
    # Each listed NE is one by the command's evaluate.
    for row in result.equilibria[:5]:
        assert platoon.evaluate(game, row)["equilibrium"] is True


def test_generate_is_the_commands_draw(command):
    for args, kwargs in [
        (["--vehicles", 12, "--alpha", 900, "--seed", 5], dict(vehicles=12, alpha=900, seed=5)),
        (["--vehicles", 7, "--alpha", 300, "--network", "random", "--nodes", 9, "--window", 200],
         dict(vehicles=7, alpha=300, network="random", nodes=9, window=200)),
        (["--vehicles", 9, "--alpha", 600, "--fleets", 3], dict(vehicles=9, alpha=600, fleets=3)),
        (["--vehicles", 9, "--alpha", 600, "--fleets", 2, "--fleet-split", "destination"],
         dict(vehicles=9, alpha=600, fleets=2, fleet_split="destination")),
    ]:
        status, out, err = command("generate", *args)
        assert status == 0, err
        assert platoon.generate(**kwargs).to_json() == out
    owned = platoon.generate(30, 600, fleets=3)
    assert set(owned.fleets) <= {"F1", "F2", "F3"} and len(set(owned.fleets)) == 3
    by_destination = platoon.generate(30, 600, fleets=3, fleet_split="destination")
    owner = {}
    for d, f in zip(by_destination.destinations, by_destination.fleets):
        assert owner.setdefault(d, f) == f
    # Without owners the trucks are the same draw.
    assert list(owned.preferred) == list(platoon.generate(30, 600).preferred)
    assert command.error("generate", "--vehicles", 3, "--alpha", 5, "--fleet-split", "destination") \
        == "--fleet-split: applies with --fleets K only"
    with pytest.raises(platoon.InvalidInput):
        platoon.generate(0, 100)


def test_save_and_reload(tmp_path):
    game = platoon.generate(6, 300, seed=2)
    game.save(tmp_path / "g.json")
    assert platoon.load(tmp_path / "g.json").to_json() == game.to_json()
    with pytest.raises(platoon.InvalidInput):
        game.save(tmp_path / "no" / "such" / "dir" / "g.json")


# ---------------------------------------------------------------------------------------
# Counts past 2^64 are exact ints


def test_a_count_above_2_to_the_64_is_an_exact_int(command, tmp_path):
    # 70 pairs of trucks to v13, each pair 100 s apart and 10,000 s from the next: in each
    # pair leaving together at either time is an NE (the platoon saves more than 100 s of
    # waiting costs), leaving apart is not, so the count is 2^70.
    pairs = 70
    preferred = np.array([[10_000.0 * k, 10_000.0 * k + 100] for k in range(pairs)]).ravel()
    game = platoon.from_data(["v13"] * (2 * pairs), preferred, 500)
    result = platoon.solve(game, "enumerate", max_listed=0)
    assert type(result.equilibrium_count) is int
    assert result.equilibrium_count == 2 ** pairs > 2 ** 64
    assert result.equilibrium_count_exact
    game.save(tmp_path / "pairs.json")
    expected = command.json("solve", tmp_path / "pairs.json", "--solver", "enumerate", "--max-listed", "0")
    assert expected["equilibrium_count"] == str(2 ** pairs)
    assert without_seconds(json.loads(result.to_json())) == without_seconds(expected)


# ---------------------------------------------------------------------------------------
# evaluate, export_nfg, analyze_dynamics


def test_evaluate_is_the_commands(command, tmp_path):
    result = platoon.solve(PAPER10, "cooperative-local")
    (tmp_path / "s.json").write_text(result.to_json())
    expected = command.json("evaluate", PAPER10, tmp_path / "s.json")
    assert platoon.evaluate(PAPER10, result) == expected
    assert platoon.evaluate(PAPER10, result.departures) == expected
    assert platoon.evaluate(PAPER10, dict(zip(platoon.load(PAPER10).ids, result.departures))) == expected
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.evaluate(PAPER10, result.departures + 0.5)
    assert error.value.path.startswith("departures.")
    with pytest.raises(platoon.InvalidInput):
        platoon.evaluate(PAPER10, result.departures[:3])


@pytest.mark.parametrize("rational", [False, True])
def test_export_nfg_is_the_commands(command, rational):
    args = ["export-nfg", PAPER5] + (["--rational"] if rational else [])
    status, out, _ = command(*args)
    assert status == 0
    assert platoon.export_nfg(PAPER5, rational=rational) == out


@pytest.mark.parametrize("rule", ["best", "better", "logit"])
def test_analyze_dynamics_is_the_commands(command, rule, tmp_path):
    expected = command.json("analyze", "dynamics", PAPER5, "--rule", rule)
    got = platoon.analyze_dynamics(PAPER5, rule, output=tmp_path / "out", plots=False)
    assert without_seconds(got["report"]) == without_seconds(expected)
    assert not got["stopped"]
    assert json.loads((tmp_path / "out" / "dynamics.json").read_text())["format"] == "platoon-dynamics/1"
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.analyze_dynamics(PAPER5, "worst")
    assert error.value.path == "rule"


# ---------------------------------------------------------------------------------------
# Studies


def test_a_study_from_a_dict_gives_the_commands_rows(command, tmp_path):
    config = {"format": "platoon-study/1", "name": "small", "vehicles": [4, 6], "alphas": [300, 1500], "seeds": 3,
              "solvers": [{"solver": "best-response"}, {"solver": "enumerate"}]}
    result = platoon.study(config, output=tmp_path / "py", progress=False)
    assert len(result.rows) == 2 * 2 * 3 * 2
    (tmp_path / "config.json").write_text(json.dumps(config))
    status, _, err = command("study", tmp_path / "config.json", "--output", tmp_path / "cli", "--no-plots")
    assert status == 0, err
    cli = platoon.study(tmp_path / "config.json", output=tmp_path / "cli", progress=False)
    assert cli.info["resumed"] == 0 and cli.info["reprogrammed"] == len(cli.rows)  # another program wrote them
    varying = {"seconds", "program", "nodes_per_second"}
    strip = lambda rows: [{k: v for k, v in r.items() if k not in varying} for r in rows]
    assert strip(result.rows) == strip(cli.rows)
    assert "best-response" in result.summary
    again = platoon.study(config, output=tmp_path / "py", progress=False)
    assert again.info["resumed"] == len(result.rows)
    afresh = platoon.study(config, output=tmp_path / "py", progress=False, fresh=True)
    assert afresh.info["resumed"] == 0 and len(afresh.rows) == len(result.rows)
    frame = result.dataframe()
    assert len(frame) == len(result.rows) and "welfare" in frame.columns


def test_a_studys_comparisons_follow_from_its_rows(tmp_path):
    config = {"format": "platoon-study/1", "vehicles": [5], "alphas": [300, 1200], "seeds": 6,
              "solvers": ["best-response", "potential-max"], "reference": "optimum",
              "compare": [["best-response", "potential-max"]]}
    result = platoon.study(config, output=tmp_path / "c", progress=False)
    assert len(result.rows) == 2 * 6 * 3  # the reference was added
    by_instance = {}
    for row in result.rows:
        by_instance.setdefault(row["instance"], {})[row["solver"]] = row
    for rows in by_instance.values():
        w_star = rows["optimum"]["welfare"]
        for row in rows.values():
            assert row["w_star"] == pytest.approx(w_star, abs=1e-12)
            assert row["w_over_wstar"] <= 1 + 1e-12
    pooled = [c for c in result.comparisons if c["alpha"] == "all"]
    assert len(pooled) == 1 and pooled[0]["instances"] == 12
    differences = [rows["best-response"]["welfare"] - rows["potential-max"]["welfare"]
                   for rows in by_instance.values()]
    assert pooled[0]["mean_difference"] == pytest.approx(sum(differences) / len(differences), abs=1e-12)
    assert pooled[0]["better"] == sum(d > 1e-9 for d in differences) / 12
    groups = [g for g in result.groups if g["solver"] == "best-response"]
    assert len(groups) == 2 and all(0 <= g["w_over_wstar_low"] <= g["w_over_wstar_mean"] <= g["w_over_wstar_high"] <= 1
                                    for g in groups)
    assert "## Paired comparisons" in result.summary


def test_a_bad_study_config_names_the_key(tmp_path):
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.study({"format": "platoon-study/1", "vehicles": [4], "seeds": 1, "colour": 1},
                      output=tmp_path / "x")
    assert error.value.path == "colour"
    (tmp_path / "bad.json").write_text('{"format": "platoon-study/1", "seeds": -1}')
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.study(tmp_path / "bad.json", output=tmp_path / "y")
    assert error.value.path == f"{tmp_path / 'bad.json'}: seeds"


# ---------------------------------------------------------------------------------------
# Long work: Ctrl-C, threads, the GIL

CROWDED = dict(vehicles=20, alpha=100, seed=1)  # enumerate: ~27 s on the development machine


def test_ctrl_c_interrupts_a_long_solve_quickly(tmp_path):
    script = textwrap.dedent(f"""
        import sys, time, platoon
        game = platoon.generate(**{CROWDED!r})
        print("ready", flush=True)
        start = time.monotonic()
        try:
            platoon.solve(game, "enumerate", max_listed=0)
            print("finished", time.monotonic() - start)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    line = child.stdout.readline().split()
    child.wait(timeout=30)
    assert line and line[0] == "interrupted", line
    assert float(line[1]) - sent < 0.5  # "within a fraction of a second"
    assert child.returncode == 0


def test_the_gil_is_released_during_a_solve():
    game = platoon.generate(**CROWDED)
    done = threading.Event()
    worker = threading.Thread(target=lambda: (platoon.solve(game, "enumerate", max_listed=0, time_limit=1.0),
                                              done.set()))
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1  # held GIL: this loop would not run while the solve does
    worker.join()
    assert ticks > 100_000


def test_two_threads_solve_at_once_with_the_serial_answers():
    games = [platoon.load(p) for p in INSTANCES if p.stem.startswith("paper-n10")]
    serial = [without_seconds(json.loads(platoon.solve(g, "enumerate").to_json())) for g in games]
    with ThreadPoolExecutor(2) as pool:
        parallel = list(pool.map(lambda g: without_seconds(json.loads(platoon.solve(g, "enumerate").to_json())),
                                 games * 2))
    assert parallel == serial * 2


def test_a_time_limit_stops_the_crowded_solve():
    result = platoon.solve(platoon.generate(**CROWDED), "enumerate", max_listed=0, time_limit=0.5)
    assert result.status == "limit-reached" and result.stop_reason == "time-limit"
    assert result.equilibrium_count_exact is False


# ---------------------------------------------------------------------------------------
# The worst-case search, progress, the stubs, the install


def test_search_worst_is_the_commands(command, tmp_path):
    config = {"format": "platoon-search/1", "name": "tiny", "vehicles": [2, 3], "seed": 1,
              "objectives": ["stability-loss"], "algorithms": ["random"], "evaluations": 50}
    got = platoon.search_worst(config, output=tmp_path / "py")
    assert len(got["runs"]) == 2 and {r["N"] for r in got["runs"]} == {2, 3}
    (tmp_path / "c.json").write_text(json.dumps(config))
    status, _, err = command("search-worst", tmp_path / "c.json", "--output", tmp_path / "cli", "--no-plots")
    assert status == 0, err
    varying = {"seconds", "best_seconds"}
    strip = lambda rows: [{k: v for k, v in r.items() if k not in varying} for r in rows]
    assert strip(got["runs"]) == strip(platoon._read_rows(str(tmp_path / "cli" / "runs.csv")))
    assert strip(platoon._read_rows(str(tmp_path / "py" / "worst.csv"))) == \
        strip(platoon._read_rows(str(tmp_path / "cli" / "worst.csv")))
    with pytest.raises(platoon.InvalidInput) as error:
        platoon.search_worst({"format": "platoon-search/1", "evaluations": -3}, output=tmp_path / "bad")
    assert error.value.path == "evaluations"


def test_a_study_shows_its_progress_on_sys_stderr(tmp_path, capsys):
    platoon.study({"format": "platoon-study/1", "vehicles": [4], "alphas": [300], "seeds": 4,
                   "solvers": [{"solver": "best-response"}]}, output=tmp_path / "s", progress=True)
    err = capsys.readouterr().err
    assert "4/4" in err and "rows/s" in err
    platoon.study({"format": "platoon-study/1", "vehicles": [4], "alphas": [300], "seeds": 4,
                   "solvers": [{"solver": "best-response"}]}, output=tmp_path / "quiet", progress=False)
    assert "rows/s" not in capsys.readouterr().err


def _stub_names(path):
    import ast
    tree = ast.parse(Path(path).read_text())
    top = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    members = {n.name: {m.name for m in n.body if isinstance(m, ast.FunctionDef)}
               for n in tree.body if isinstance(n, ast.ClassDef)}
    return top, members


def test_the_type_stubs_name_what_the_module_has():
    package = Path(platoon.__file__).parent
    top, _ = _stub_names(package / "__init__.pyi")
    assert set(platoon.__all__) - {"InvalidInput", "Instance", "Result"} <= top
    native_top, native_members = _stub_names(package / "_platoon.pyi")
    for name in native_top:
        assert hasattr(platoon._platoon, name), name
    for cls in ("Instance", "Result"):
        public = {n for n in dir(getattr(platoon, cls)) if not n.startswith("__")}
        assert public <= native_members[cls] | {"__repr__"}, public - native_members[cls]
        for name in native_members[cls]:
            assert hasattr(getattr(platoon, cls), name), (cls, name)


def test_cmake_install_puts_the_module_where_python_finds_it(tmp_path):
    build = os.environ.get("PLATOON_BUILD_DIR")
    if not build:
        pytest.skip("PLATOON_BUILD_DIR is set by ctest")
    subprocess.run(["cmake", "--install", build, "--prefix", str(tmp_path)], check=True, capture_output=True)
    site = tmp_path / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "dist-packages"
    assert (tmp_path / "bin" / "platoon").exists()
    env = dict(os.environ, PYTHONPATH=str(site))
    check = textwrap.dedent("""
        import platoon, sys
        assert platoon.__file__.startswith(sys.argv[1]), platoon.__file__
        study = platoon.study({"format": "platoon-study/1", "vehicles": [4], "alphas": [300], "seeds": 2,
                               "solvers": [{"solver": "enumerate"}]}, output=sys.argv[2], plots=True,
                              progress=False)
        assert study.info["plotted"], "the plot scripts were not found beside the installed module"
        print(len(study.rows))
    """)
    done = subprocess.run([sys.executable, "-c", check, str(site), str(tmp_path / "study")], env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "2"


# ---------------------------------------------------------------------------------------
# The network game


CORRIDOR = SOURCE / "instances" / "network" / "corridor.json"


@pytest.mark.parametrize("solver", ["best-response", "enumerate"])
def test_network_solve_gives_the_commands_json(command, solver):
    ours = platoon.network_solve(CORRIDOR, solver)
    assert ours == command.json("network", "solve", CORRIDOR, "--solver", solver)
    # A document or its text gives the same, its name aside (a file's name is its stem).
    doc = json.loads(CORRIDOR.read_text())
    assert platoon.network_solve(doc, solver) == ours
    assert platoon.network_solve(CORRIDOR.read_text(), solver) == ours
    if solver == "enumerate":
        assert ours["equilibrium_count"] == len(ours["equilibria"]) == 6
        assert ours["price_of_anarchy"] >= ours["price_of_stability"] >= 1


def test_network_generate_is_the_commands_draw(command):
    day = platoon.network_generate(4, 50, seed=3)
    assert day == command.json("network", "generate", "--hubs", 4, "--trucks", 50, "--seed", 3)
    assert day != platoon.network_generate(4, 50, seed=4)
    solved = platoon.network_solve(day)
    assert solved["status"] == "equilibrium"
    assert abs(sum(t["utility"] for t in solved["trucks"]) - solved["welfare"]) < 1e-9


def test_network_refusals_name_where(command):
    with pytest.raises(platoon.InvalidInput) as bad:
        platoon.network_solve(CORRIDOR, "enumerate", max_profiles=10)
    assert "more than the 10 (max-profiles)" in str(bad.value)
    with pytest.raises(platoon.InvalidInput) as bad:
        platoon.network_solve({"format": "platoon-network/1"})
    assert bad.value.path == "network"
    with pytest.raises(platoon.InvalidInput) as bad:
        platoon.network_solve(CORRIDOR, "optimum")
    assert bad.value.path == "solver"
    with pytest.raises(platoon.InvalidInput) as bad:
        platoon.network_generate(hubs=1)
    assert bad.value.path == "hubs"
